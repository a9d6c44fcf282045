//! A page opened as a reader opens it: headless Chromium (Debian's `chromium`, which
//! `.ci/run` installs) renders it from disk, takes a screenshot, and dumps the DOM after
//! the load event with what a reader would notice written into it: each image's
//! natural width (0 = a broken image), the page's own script errors, and whatever the
//! console printed.
use std::path::{Path, PathBuf};
use std::process::Command;

/// Where Debian (and most distributions) put the browser.
const CANDIDATES: [&str; 3] = ["/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome"];

/// Flags of a headless, offline, reproducible browser.
const FLAGS: [&str; 10] = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
    "--enable-logging=stderr",
];

/// Registered before anything else runs: every uncaught error of the page's scripts is
/// written into the DOM.
const PROBE_EARLY: &str = "<script>window.addEventListener('error',function(e){var d=document.documentElement;\
d.setAttribute('data-js-errors',(d.getAttribute('data-js-errors')||'')+String(e.message)+';');});</script>";

/// After the load event (every image fetched or failed): each image's natural width, and
/// a console line that proves the console is being read.
const PROBE_LATE: &str = "<script>window.addEventListener('load',function(){Array.prototype.forEach.call(document.images,\
function(i){i.setAttribute('data-natural-width',String(i.naturalWidth));});document.body.setAttribute('data-probe','loaded');\
console.log('photonlab-probe-loaded');});</script>";

/// The browser, or `None` (after saying so loudly) where it is not installed. On CI
/// (`CI=true`), where `.ci/run` installs it, a missing browser is a failure.
pub fn chromium() -> Option<PathBuf> {
    if let Some(p) = CANDIDATES.iter().map(PathBuf::from).find(|p| p.is_file()) {
        return Some(p);
    }
    let msg = format!("no Chromium at {}: report.html was NOT checked in a browser (apt-get install chromium)", CANDIDATES.join(", "));
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!("{msg}; .ci/run installs it");
    }
    eprintln!("\n==== SKIPPED ====\n{msg}\n=================\n");
    None
}

/// What the browser showed.
pub struct Rendered {
    pub screenshot: image::RgbImage,
    /// The DOM after load, probed.
    pub dom: String,
    /// Console lines (`:CONSOLE` log lines) other than the probe's own: what the page's
    /// own scripts printed or raised.
    pub console: Vec<String>,
}

fn run(browser: &Path, profile: &Path, args: &[String]) -> std::process::Output {
    Command::new(browser)
        .args(FLAGS)
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(args)
        .env_remove("DISPLAY")
        .output()
        .unwrap_or_else(|e| panic!("starting {}: {e}", browser.display()))
}

/// Renders `page` (an HTML file) at `size`: a screenshot of the page itself, then the
/// DOM of a probed copy of it, written beside it (same directory, so its relative links
/// resolve alike). Each run has a fresh profile and a virtual-time budget, so it ends
/// when the page has loaded, not after a guessed sleep.
/// `after_load` is JavaScript run after the probe, on load (e.g. clicking a control and
/// writing what changed into an attribute).
pub fn render(browser: &Path, page: &Path, size: (u32, u32), scratch: &Path, after_load: &str) -> Rendered {
    let shot = scratch.join("screenshot.png");
    let url = |p: &Path| format!("file://{}", std::path::absolute(p).unwrap().display());
    let o = run(
        browser,
        &scratch.join("profile-shot"),
        &[format!("--window-size={},{}", size.0, size.1), "--virtual-time-budget=10000".into(), format!("--screenshot={}", shot.display()), url(page)],
    );
    assert!(shot.is_file(), "chromium wrote no screenshot: {}", String::from_utf8_lossy(&o.stderr));
    let screenshot = image::open(&shot).unwrap().to_rgb8();

    let html = std::fs::read_to_string(page).unwrap();
    let extra = format!("<script>window.addEventListener('load',function(){{{after_load}}});</script>");
    let probed = html.replacen("<head>", &format!("<head>{PROBE_EARLY}"), 1).replacen("</body>", &format!("{PROBE_LATE}{extra}</body>"), 1);
    assert!(probed.contains(PROBE_EARLY) && probed.contains(PROBE_LATE), "the page has no <head> or </body>");
    let copy = page.with_file_name(".probe.html");
    std::fs::write(&copy, probed).unwrap();
    let o = run(browser, &scratch.join("profile-dom"), &["--virtual-time-budget=10000".into(), "--dump-dom".into(), url(&copy)]);
    std::fs::remove_file(&copy).ok();
    let dom = String::from_utf8_lossy(&o.stdout).into_owned();
    let log = String::from_utf8_lossy(&o.stderr);
    let console: Vec<String> = log.lines().filter(|l| l.contains(":CONSOLE")).map(str::to_string).collect();
    assert!(console.iter().any(|l| l.contains("photonlab-probe-loaded")), "the console log was not read (no probe line):\n{log}");
    let console = console.into_iter().filter(|l| !l.contains("photonlab-probe-loaded")).collect();
    Rendered { screenshot, dom, console }
}

/// The values of `attr="..."` in `dom`, in order.
pub fn attr_values(dom: &str, attr: &str) -> Vec<String> {
    let key = format!("{attr}=\"");
    dom.match_indices(&key).filter_map(|(i, _)| dom[i + key.len()..].split('"').next().map(str::to_string)).collect()
}

/// The part of `dom` from the element with `id` to the end of its table.
pub fn table<'a>(dom: &'a str, id: &str) -> &'a str {
    let start = dom.find(&format!("id=\"{id}\"")).unwrap_or_else(|| panic!("no element #{id}"));
    let end = dom[start..].find("</table>").map_or(dom.len(), |e| start + e);
    &dom[start..end]
}
