//! `report.html`: one static page per sweep that opens from disk — the plots, the results
//! table (click a header to sort; a few lines of inline JavaScript), per-stage times, and
//! each run's render, error map, FLIP map and debug pictures side by side with links to
//! its Chrome trace and report. Every link is relative to the sweep directory and points at
//! a file that exists when the page is written.
use super::records::RunRecord;
use std::fmt::Write;

/// Escapes text for HTML.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Escapes a relative path for an attribute (percent-encoding what a URL cannot hold).
pub fn href(path: &str) -> String {
    let mut out = String::new();
    for b in path.bytes() {
        if b.is_ascii_alphanumeric() || b"-_.~/".contains(&b) {
            out.push(b as char);
        } else {
            let _ = write!(out, "%{b:02X}");
        }
    }
    out
}

/// What the page shows besides the runs.
pub struct Page<'a> {
    pub title: &'a str,
    /// (file, caption) of each plot present, e.g. `("error_vs_time.svg", ...)`.
    pub plots: Vec<(String, String)>,
    /// The error maps' colour bar, if written.
    pub colour_bar: Option<String>,
    /// The FLIP maps' colour bar, if written.
    pub flip_bar: Option<String>,
    /// `(reference, RMSE)` of each reference's own noise estimate.
    pub noise_floors: Vec<(String, f64)>,
    /// Runs the manifest lists that have not finished (names).
    pub missing: Vec<String>,
    pub extra_links: Vec<(String, String)>,
}

const STYLE: &str = "body{font-family:sans-serif;margin:1.5em;color:#222}table{border-collapse:collapse;font-size:13px}th,td{border:1px solid #ccc;padding:3px 6px;text-align:right}th{background:#eee;cursor:pointer;position:sticky;top:0}td.t{text-align:left}.runs{display:flex;flex-wrap:wrap;gap:14px}figure{margin:0;border:1px solid #ddd;padding:6px}figure img{width:192px;image-rendering:pixelated;margin-right:4px}figcaption{font-size:12px;max-width:600px}figure img.plot{width:auto;max-width:100%;image-rendering:auto}";

/// Sorts a table by the clicked column: numbers numerically, text alphabetically,
/// clicking again reverses.
const SCRIPT: &str = "document.querySelectorAll('table.sortable th').forEach(function(th,i){th.addEventListener('click',function(){var tb=th.closest('table').tBodies[0];var rows=Array.from(tb.rows);var asc=th.dataset.asc!=='1';th.dataset.asc=asc?'1':'0';rows.sort(function(a,b){var x=a.cells[i].textContent,y=b.cells[i].textContent;var nx=parseFloat(x),ny=parseFloat(y);var c=(!isNaN(nx)&&!isNaN(ny))?nx-ny:x.localeCompare(y);return asc?c:-c;});rows.forEach(function(r){tb.appendChild(r);});});});";

/// The page's HTML.
pub fn render(page: &Page, runs: &[RunRecord]) -> String {
    let mut h = String::new();
    let _ =
        write!(h, "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title><style>{STYLE}</style></head><body>\n", esc(page.title));
    let _ = writeln!(h, "<h1>{}</h1>", esc(page.title));
    let _ = write!(h, "<p>{} finished run(s)", runs.len());
    if !page.missing.is_empty() {
        let _ = write!(h, "; <b>{} not finished</b>: {}", page.missing.len(), esc(&page.missing.join(", ")));
    }
    h.push_str(". Time is the sum of the stages (scene loading excluded).");
    match page.noise_floors.as_slice() {
        [] => {}
        [(_, n)] => {
            let _ = write!(h, " The reference's own noise is RMSE {n:.5} (dashed): differences below it are not measurable.");
        }
        floors => {
            let list: Vec<String> = floors.iter().map(|(name, n)| format!("{} {n:.5}", esc(name))).collect();
            let _ = write!(h, " The references' own noise, RMSE (dashed): {}; differences below them are not measurable.", list.join(", "));
        }
    }
    h.push_str("</p>\n<p>");
    for (file, label) in &page.extra_links {
        let _ = write!(h, "<a href=\"{}\">{}</a> · ", href(file), esc(label));
    }
    h.push_str("</p>\n");
    for (file, caption) in &page.plots {
        let _ = writeln!(h, "<figure><img class=\"plot\" src=\"{}\" alt=\"{}\"><figcaption>{}</figcaption></figure>", href(file), esc(caption), esc(caption));
    }
    results_table(&mut h, runs);
    stage_table(&mut h, runs);
    images(&mut h, page, runs);
    let _ = write!(h, "<script>{SCRIPT}</script>\n</body></html>\n");
    h
}

fn results_table(h: &mut String, runs: &[RunRecord]) {
    h.push_str("<h2>Results</h2>\n<table class=\"sortable\" id=\"results\"><thead><tr>");
    for c in ["#", "run", "overrides", "shade", "gather", "photon_tree", "seconds", "total s", "RMSE", "relMSE", "FLIP", "SSIM", "mean abs %", "trace"] {
        let _ = write!(h, "<th>{}</th>", esc(c));
    }
    h.push_str("</tr></thead><tbody>\n");
    for r in runs {
        let e = r.report.error.as_ref();
        let num = |v: Option<f64>, p: usize| v.map_or(String::new(), |v| if v.abs() < 1e-3 && v != 0.0 { format!("{v:.3e}") } else { format!("{v:.p$}") });
        let pct = e.map(|e| e.mean_abs_pct.iter().sum::<f64>() / 3.0);
        let trace = if r.has_file("trace.json") { format!("<a href=\"{}\">trace</a>", href(&format!("{}/trace.json", r.dir_name))) } else { String::new() };
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td class=\"t\"><a href=\"{}\">{}</a></td><td class=\"t\">{}</td><td class=\"t\">{}</td><td class=\"t\">{}</td><td class=\"t\">{}</td><td>{:.3}</td><td>{:.3}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"t\">{trace}</td></tr>",
            r.index.map_or(String::new(), |i| i.to_string()),
            href(&format!("{}/report.json", r.dir_name)),
            esc(&r.dir_name),
            esc(&r.set.join("; ")),
            esc(r.variant("shade").unwrap_or("")),
            esc(r.variant("gather").unwrap_or("")),
            esc(r.variant("photon_tree").unwrap_or("")),
            r.stage_seconds(),
            r.report.total_seconds,
            num(e.map(|e| e.rmse), 5),
            num(e.map(|e| e.relmse), 5),
            num(e.and_then(|e| e.flip), 4),
            num(e.and_then(|e| e.ssim), 4),
            num(pct, 2),
        );
    }
    h.push_str("</tbody></table>\n<p>All columns, counters and memory are in <a href=\"results.csv\">results.csv</a>.</p>\n");
}

fn stage_table(h: &mut String, runs: &[RunRecord]) {
    let mut stages: Vec<&str> = Vec::new();
    for r in runs {
        for s in &r.report.stages {
            if !stages.contains(&s.stage.as_str()) {
                stages.push(&s.stage);
            }
        }
    }
    h.push_str("<h2>Seconds per stage</h2>\n<table class=\"sortable\" id=\"stages\"><thead><tr><th>run</th><th>load</th>");
    for s in &stages {
        let _ = write!(h, "<th>{}</th>", esc(s));
    }
    h.push_str("</tr></thead><tbody>\n");
    for r in runs {
        let _ = write!(h, "<tr><td class=\"t\">{}</td><td>{:.3}</td>", esc(&r.dir_name), r.report.load_seconds);
        for s in &stages {
            let sys = r.report.stages.iter().find(|x| x.stage == *s).map(|x| x.system.as_str());
            match sys {
                Some(sys) => {
                    let _ = write!(h, "<td title=\"{}\">{:.3}</td>", esc(sys), r.seconds_of(s));
                }
                None => h.push_str("<td></td>"),
            }
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</tbody></table>\n");
}

fn images(h: &mut String, page: &Page, runs: &[RunRecord]) {
    h.push_str("<h2>Images</h2>\n");
    if let Some(bar) = &page.colour_bar {
        let _ = writeln!(
            h,
            "<p>Error maps: per-pixel relative RMS error, log scale: <img src=\"{}\" alt=\"colour scale\" style=\"height:12px;width:200px;vertical-align:middle\"> 0.1 % (dark) to 100 % (yellow).</p>",
            href(bar)
        );
    }
    if let Some(bar) = &page.flip_bar {
        let _ = writeln!(
            h,
            "<p>FLIP maps (LDR-FLIP of image.png against the reference, Andersson et al. 2020): <img src=\"{}\" alt=\"FLIP scale\" style=\"height:12px;width:200px;vertical-align:middle\"> 0 (black, no visible difference) to 1.</p>",
            href(bar)
        );
    }
    h.push_str("<div class=\"runs\">\n");
    for r in runs {
        const MAIN: [&str; 3] = ["image.png", "error_map.png", "flip_map.png"];
        let mut pics: Vec<String> = MAIN.iter().filter(|f| r.has_file(f)).map(|f| f.to_string()).collect();
        let mut debug: Vec<String> = std::fs::read_dir(&r.dir)
            .map(|d| {
                d.flatten()
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .filter(|n| n.ends_with(".png") && !MAIN.contains(&n.as_str()) && !n.ends_with(".partial"))
                    .collect()
            })
            .unwrap_or_default();
        debug.sort();
        pics.extend(debug);
        h.push_str("<figure>");
        for p in &pics {
            let _ = write!(h, "<a href=\"{0}\"><img src=\"{0}\" alt=\"{1}\" title=\"{1}\"></a>", href(&format!("{}/{p}", r.dir_name)), esc(p));
        }
        let err = r.report.error.as_ref().map_or(String::new(), |e| {
            let flip = e.flip.map_or(String::new(), |f| format!(" · FLIP {f:.4}"));
            format!(" · RMSE {:.5}{flip}", e.rmse)
        });
        let _ = write!(h, "<figcaption><b>{}</b> · {:.3} s{err} · {}", esc(&r.dir_name), r.stage_seconds(), esc(&pics.join(", ")));
        if r.has_file("trace.json") {
            let _ = write!(h, " · <a href=\"{}\">trace</a>", href(&format!("{}/trace.json", r.dir_name)));
        }
        let _ = writeln!(h, "</figcaption></figure>");
    }
    h.push_str("</div>\n");
}

/// Every `src="..."` and `href="..."` value of `html` (for checking the links).
pub fn links(html: &str) -> Vec<String> {
    let mut out = Vec::new();
    for attr in ["src=\"", "href=\""] {
        let mut rest = html;
        while let Some(i) = rest.find(attr) {
            rest = &rest[i + attr.len()..];
            if let Some(j) = rest.find('"') {
                out.push(rest[..j].to_string());
                rest = &rest[j..];
            }
        }
    }
    out
}

/// Decodes `%XX` escapes of a link back into a path.
pub fn unhref(link: &str) -> String {
    let b = link.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            if let Ok(v) = u8::from_str_radix(&link[i + 1..i + 3], 16) {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_and_links_round_trip() {
        assert_eq!(esc("<a & \"b\">"), "&lt;a &amp; &quot;b&quot;&gt;");
        let l = href("000-gather-knn k(50)/image.png");
        assert_eq!(l, "000-gather-knn%20k%2850%29/image.png");
        assert_eq!(unhref(&l), "000-gather-knn k(50)/image.png");
        let html = format!("<img src=\"{l}\"><a href=\"results.csv\">x</a>");
        assert_eq!(links(&html), vec![l, "results.csv".to_string()]);
    }
}
