//! Sweeps end to end: the CSV, plots and HTML report of a tiny sweep; `--task`,
//! `report` merging and `--resume` after an interruption; equal-time path tracing;
//! references with their noise estimate; `compare`.
mod browser;
mod common;
use common::repo;
use photonlab::sweep::html;
use std::path::{Path, PathBuf};
use std::process::Command;

fn photonlab(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_photonlab")).args(args).current_dir(repo()).output().unwrap()
}

fn ok(o: &std::process::Output) {
    assert!(o.status.success(), "stdout:\n{}\nstderr:\n{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("photonlab-sweep-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A 3-run sweep at 32x32: the path tracer, direct lighting and photon mapping, against
/// the shipped Cornell reference (which has a noise estimate in its _meta.json).
fn write_sweep(dir: &Path) -> PathBuf {
    let scene = repo().join("scenes/cornell_box_reflective_sphere.obj");
    let reference = repo().join("refs/cornell_box_reflective_sphere_ref.exr");
    let text = format!(
        r#"(
    name: "tiny",
    scene: {scene:?},
    reference: {reference:?},
    resolution: (32, 32),
    threads: 2,
    stages: (photons: standard(count: 3000, caustic_count: 1000)),
    sweep: (
        runs: [
            (name: "path", set: ["shade=path(spp: 2)"]),
            (name: "direct", set: ["shade=direct(spp: 2)"]),
            (set: ["shade=photon_direct_vis(spp: 1)", "gather=knn(k: 20)"]),
        ],
    ),
)"#
    );
    let f = dir.join("tiny.ron");
    std::fs::write(&f, text).unwrap();
    f
}

/// Parses RFC 4180 CSV (quoted fields may hold commas, quotes and line breaks).
fn parse_csv(text: &str) -> Vec<Vec<String>> {
    let (mut rows, mut row, mut field, mut quoted) = (Vec::new(), Vec::new(), String::new(), false);
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                field.push('"');
                chars.next();
            }
            (true, '"') => quoted = false,
            (true, c) => field.push(c),
            (false, '"') => quoted = true,
            (false, ',') => row.push(std::mem::take(&mut field)),
            (false, '\n') => {
                row.push(std::mem::take(&mut field));
                rows.push(std::mem::take(&mut row));
            }
            (false, c) => field.push(c),
        }
    }
    rows
}

/// The header and the rows of a CSV file; every row has the header's width.
fn csv_rows(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut rows = parse_csv(&std::fs::read_to_string(path).unwrap());
    let header = rows.remove(0);
    assert!(rows.iter().all(|r| r.len() == header.len()), "ragged CSV");
    (header, rows)
}

/// Every link of the page names a file that exists, relative to the sweep directory.
fn assert_links_exist(dir: &Path) -> Vec<String> {
    let page = std::fs::read_to_string(dir.join("report.html")).unwrap();
    let links = html::links(&page);
    assert!(!links.is_empty());
    for l in &links {
        assert!(!l.starts_with('/') && !l.contains("://") && !l.contains(".."), "link {l} is not relative to the sweep");
        assert!(dir.join(html::unhref(l)).is_file(), "report.html links to {l}, which does not exist");
    }
    links
}

#[test]
fn tiny_sweep_writes_csv_plots_and_a_report_that_links_only_to_existing_files() {
    let dir = tmp("tiny");
    let file = write_sweep(&dir);
    let out = dir.join("runs");
    // Not a terminal (stdout and stderr are pipes, as in a CI log): plain lines with the
    // runs done of the total, no progress bar and no escape code.
    let o = photonlab(&["run", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--name", "s"]);
    ok(&o);
    assert_plain_progress(&o, 3);
    let s = out.join("s");
    let names = ["000-path", "001-direct", "002-shade-photon_direct_vis-spp-1-_gather-knn-k-20-"];
    let names: Vec<String> = names.iter().map(|n| n.trim_end_matches('-').to_string()).collect();
    for n in &names {
        for f in ["image.exr", "image.png", "report.json", "trace.json", "error_map.png", "flip_map.png", "sweep_run.json"] {
            assert!(s.join(n).join(f).is_file(), "{n}/{f} missing");
        }
        // One Chrome trace per run, with that run's stages.
        let trace: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(s.join(n).join("trace.json")).unwrap()).unwrap();
        assert!(trace.as_array().unwrap().iter().any(|e| e["cat"] == "stage"), "{n}: no stage span");
    }
    let (header, rows) = csv_rows(&s.join("results.csv"));
    for col in [
        "index",
        "name",
        "overrides",
        "variant.shade",
        "variant.gather",
        "seconds.shade",
        "stage_seconds",
        "total_seconds",
        "counter.camera_rays",
        "memory_bytes",
        "rmse",
        "relmse",
        "flip",
        "ssim",
        "mean_abs_pct_r",
    ] {
        assert!(header.iter().any(|h| h == col), "results.csv lacks {col}: {header:?}");
    }
    assert_eq!(rows.len(), 3, "{rows:?}");
    let idx = |c: &str| header.iter().position(|h| h == c).unwrap();
    let cells = &rows;
    assert_eq!(cells.iter().map(|c| c[idx("name")].clone()).collect::<Vec<_>>(), names);
    assert_eq!(cells.iter().map(|c| c[idx("variant.shade")].as_str()).collect::<Vec<_>>(), ["path", "direct", "photon_direct_vis"]);
    assert_eq!(cells[2][idx("overrides")], "shade=photon_direct_vis(spp: 1); gather=knn(k: 20)");
    assert!(cells[0][idx("counter.camera_rays")].parse::<u64>().unwrap() >= 32 * 32 * 2);
    for c in cells {
        assert!(c[idx("rmse")].parse::<f64>().unwrap() > 0.0);
        // FLIP in (0, 1], SSIM below 1 (noisy renders), and each equals its run's report.
        let (flip, ssim) = (c[idx("flip")].parse::<f64>().unwrap(), c[idx("ssim")].parse::<f64>().unwrap());
        assert!(flip > 0.0 && flip <= 1.0 && ssim < 1.0 && ssim > -1.0, "{flip} {ssim}");
        let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(s.join(&c[idx("name")]).join("report.json")).unwrap()).unwrap();
        assert!((report["error"]["flip"].as_f64().unwrap() - flip).abs() < 1e-7);
        assert!((report["error"]["ssim"].as_f64().unwrap() - ssim).abs() < 1e-7);
    }
    for f in [
        "error_vs_time.png",
        "error_vs_time.svg",
        "stage_times.png",
        "stage_times.svg",
        "table.md",
        "report.html",
        "sweep.json",
        "error_colour_bar.png",
        "flip_colour_bar.png",
    ] {
        assert!(s.join(f).is_file() && std::fs::metadata(s.join(f)).unwrap().len() > 100, "{f} missing or empty");
    }
    let svg = std::fs::read_to_string(s.join("error_vs_time.svg")).unwrap();
    assert!(svg.contains("reference noise") && svg.contains("photon_direct_vis"), "one line per shading variant and the noise floor");
    let md = std::fs::read_to_string(s.join("table.md")).unwrap();
    assert_eq!(md.lines().filter(|l| l.starts_with("| 0")).count(), 3, "{md}");
    let links = assert_links_exist(&s);
    for n in &names {
        assert!(links.iter().any(|l| html::unhref(l) == format!("{n}/trace.json")), "no trace link for {n}");
        assert!(links.iter().any(|l| html::unhref(l) == format!("{n}/error_map.png")));
        assert!(links.iter().any(|l| html::unhref(l) == format!("{n}/flip_map.png")));
    }
    report_in_a_browser(&s, names.len());
}

/// A sweep's output on pipes: one `[i/n]` line per run, in order, an ETA while runs are
/// left, and not one escape byte on stdout or stderr.
fn assert_plain_progress(o: &std::process::Output, runs: usize) {
    for (what, bytes) in [("stdout", &o.stdout), ("stderr", &o.stderr)] {
        assert!(!bytes.contains(&0x1b), "an escape code on {what}: {:?}", String::from_utf8_lossy(bytes));
    }
    let text = String::from_utf8_lossy(&o.stdout);
    let lines: Vec<&str> = text.lines().filter(|l| l.starts_with('[')).collect();
    assert_eq!(lines.len(), runs, "{text}");
    for (i, l) in lines.iter().enumerate() {
        assert!(l.starts_with(&format!("[{}/{runs}] ", i + 1)), "{l}");
        assert_eq!(l.contains("(eta "), i + 1 < runs, "an ETA while runs are left: {l}");
    }
}

/// Opens report.html in headless Chromium as a reader would and checks what they see:
/// a page that is not blank, every picture loaded (no broken image), the results table
/// with a row per run, sorting by a column header working, and no script error or console
/// output from the page's own JavaScript. Where Chromium is missing it says so loudly (and
/// fails on CI, whose .ci/run installs it).
fn report_in_a_browser(dir: &Path, runs: usize) {
    let Some(chromium) = browser::chromium() else { return };
    let t0 = std::time::Instant::now();
    let scratch = tmp("browser");
    // Click the RMSE header (sorts ascending) and write the run names in table order.
    let sort = "var th=Array.prototype.find.call(document.querySelectorAll('#results th'),function(t){return t.textContent==='RMSE';});th.click();\
        var names=Array.prototype.map.call(document.querySelectorAll('#results tbody tr'),function(r){return r.cells[1].textContent;});\
        document.body.setAttribute('data-sorted-by-rmse',names.join('|'));";
    let page = browser::render(&chromium, &dir.join("report.html"), (1200, 1600), &scratch, sort);
    eprintln!("report.html rendered and probed in {:.1} s", t0.elapsed().as_secs_f64());

    // Not blank: the plots' and renders' colours, and a good part of the page inked.
    let img = &page.screenshot;
    assert_eq!(img.dimensions(), (1200, 1600));
    let distinct: std::collections::HashSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    assert!(distinct.len() > 50, "screenshot has only {} colours", distinct.len());
    let inked = img.pixels().filter(|p| p.0.iter().any(|&c| c < 200)).count() as f64 / (1200.0 * 1600.0);
    assert!(inked > 0.03, "only {:.1} % of the screenshot is not white", 100.0 * inked);

    // Loaded: every <img> of the page, each with a picture (a broken one has width 0).
    let dom = &page.dom;
    assert_eq!(browser::attr_values(dom, "data-probe"), ["loaded"], "the page never finished loading");
    let source = std::fs::read_to_string(dir.join("report.html")).unwrap();
    let widths = browser::attr_values(dom, "data-natural-width");
    assert_eq!(widths.len(), source.matches("<img ").count(), "images in the DOM vs the page");
    assert!(widths.len() >= 2 + 2 * runs, "plots and each run's render and error map: {} images", widths.len());
    assert!(widths.iter().all(|w| w.parse::<u32>().unwrap() > 0), "a broken image (natural width 0): {widths:?}");

    // The table a reader reads: a row per run, sortable by its header.
    let results = browser::table(dom, "results");
    let body = &results[results.find("<tbody>").unwrap()..];
    assert_eq!(body.matches("<tr>").count(), runs, "one results row per run");
    let sorted = browser::attr_values(dom, "data-sorted-by-rmse");
    let (header, rows) = csv_rows(&dir.join("results.csv"));
    let (name, rmse) = (header.iter().position(|h| h == "name").unwrap(), header.iter().position(|h| h == "rmse").unwrap());
    let mut by_rmse: Vec<(f64, String)> = rows.iter().map(|r| (r[rmse].parse().unwrap(), r[name].clone())).collect();
    by_rmse.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert_eq!(sorted, [by_rmse.iter().map(|r| r.1.as_str()).collect::<Vec<_>>().join("|")], "clicking RMSE sorts the rows by RMSE");

    // The page's own JavaScript raised nothing and printed nothing.
    assert!(browser::attr_values(dom, "data-js-errors").is_empty(), "script errors: {:?}", browser::attr_values(dom, "data-js-errors"));
    assert!(page.console.is_empty(), "the page wrote to the console: {:#?}", page.console);
    std::fs::remove_dir_all(&scratch).ok();
}

#[test]
fn tasks_merge_and_an_interrupted_sweep_resumes() {
    let dir = tmp("resume");
    let file = write_sweep(&dir);
    let out = dir.join("shared");
    let f = file.to_str().unwrap();
    // Two "nodes" run tasks 0 and 2 into the shared directory.
    for t in ["0", "2"] {
        let o = photonlab(&["run", f, "--task", t, "--out", out.to_str().unwrap(), "--quiet", "--no-trace"]);
        ok(&o);
        // --quiet: no per-run lines, and no escape code either.
        assert!(!o.stdout.contains(&0x1b) && !o.stderr.contains(&0x1b) && !String::from_utf8_lossy(&o.stdout).contains("[1/1]"));
    }
    let s = out.join("tiny");
    ok(&photonlab(&["report", s.to_str().unwrap()]));
    let (_, rows) = csv_rows(&s.join("results.csv"));
    assert_eq!(rows.len(), 2, "report merges the tasks' runs");
    let page = std::fs::read_to_string(s.join("report.html")).unwrap();
    assert!(page.contains("1 not finished") && page.contains("001-direct"), "the report names the missing run");
    assert_links_exist(&s);
    // A task that is already finished is skipped, not redone.
    let before = std::fs::read(s.join("000-path/report.json")).unwrap();
    ok(&photonlab(&["run", f, "--task", "0", "--out", out.to_str().unwrap(), "--quiet"]));
    assert_eq!(std::fs::read(s.join("000-path/report.json")).unwrap(), before);
    assert!(!photonlab(&["run", f, "--task", "3", "--out", out.to_str().unwrap()]).status.success(), "task 3 of 3 runs is refused");

    // Interrupted half way through run 1: its directory exists without report.json.
    std::fs::create_dir_all(s.join("001-direct")).unwrap();
    std::fs::write(s.join("001-direct/sweep_run.json"), "{}").unwrap();
    std::fs::write(s.join("001-direct/image.exr.partial"), "half").unwrap();
    ok(&photonlab(&["run", f, "--resume", s.to_str().unwrap(), "--quiet", "--no-trace"]));
    assert_eq!(std::fs::read(s.join("000-path/report.json")).unwrap(), before, "finished runs are kept");
    assert!(s.join("001-direct/report.json").is_file() && !s.join("001-direct/image.exr.partial").exists());
    let (_, rows) = csv_rows(&s.join("results.csv"));
    assert_eq!(rows.len(), 3);
    assert!(!std::fs::read_to_string(s.join("report.html")).unwrap().contains("not finished"));
    assert_links_exist(&s);
    // Without --resume a finished sweep directory is never overwritten.
    assert!(!photonlab(&["run", f, "--out", out.to_str().unwrap(), "--name", "tiny", "--quiet"]).status.success());
    // A finished run made with other settings is not passed off as this sweep's: after
    // the base experiment changes, or with other flags, --resume and --task refuse it.
    let text = std::fs::read_to_string(&file).unwrap();
    std::fs::write(&file, text.replace("resolution: (32, 32)", "resolution: (24, 24)")).unwrap();
    for args in [vec!["run", f, "--resume", s.to_str().unwrap()], vec!["run", f, "--task", "0", "--out", out.to_str().unwrap()]] {
        let o = photonlab(&[&args[..], &["--quiet", "--no-trace"]].concat());
        assert!(!o.status.success(), "{args:?} kept a run made at another resolution");
        assert!(String::from_utf8_lossy(&o.stderr).contains("other settings"), "{}", String::from_utf8_lossy(&o.stderr));
    }
    std::fs::write(&file, &text).unwrap();
    let o = photonlab(&["run", f, "--task", "1", "--out", out.to_str().unwrap(), "--seed", "9", "--quiet"]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("other settings"), "another --seed");
    ok(&photonlab(&["run", f, "--resume", s.to_str().unwrap(), "--quiet"]));
    assert_eq!(std::fs::read(s.join("000-path/report.json")).unwrap(), before, "the same settings keep the runs");
}

#[test]
fn slurm_script_runs_every_task() {
    let dir = tmp("slurm");
    let file = write_sweep(&dir);
    let out = dir.join("shared");
    ok(&photonlab(&["slurm", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--size", "16", "16"]));
    let script = std::fs::read_to_string(out.join("tiny.sbatch")).unwrap();
    assert!(script.contains("#SBATCH --array=0-2\n") && script.contains("#SBATCH --cpus-per-task=2\n"), "{script}");
    assert!(script.contains("--task \"$SLURM_ARRAY_TASK_ID\"") && script.contains("--size 16 16"), "{script}");
    assert!(out.join("tiny").is_dir(), "the log directory exists before the array starts");
    // Run the script as Slurm would: once per array index, then the merge job.
    let sbatch = out.join("tiny.sbatch");
    let no_id = Command::new("bash").arg(&sbatch).env_remove("SLURM_ARRAY_TASK_ID").output().unwrap();
    assert_eq!(no_id.status.code(), Some(2), "outside a job array the script refuses to run");
    for t in 0..3 {
        let o = Command::new("bash").arg(&sbatch).env("SLURM_ARRAY_TASK_ID", t.to_string()).output().unwrap();
        assert!(o.status.success(), "task {t}: {}", String::from_utf8_lossy(&o.stderr));
    }
    // The merge job the script's header gives (`--wrap '...'`), run as written.
    let wrap = script.lines().find_map(|l| l.split_once("--wrap ").map(|(_, w)| w.to_string())).expect("the header names the merge job");
    let o = Command::new("bash").arg("-c").arg(format!("eval {wrap}")).output().unwrap();
    assert!(o.status.success(), "{wrap}: {}", String::from_utf8_lossy(&o.stderr));
    let (_, rows) = csv_rows(&out.join("tiny/results.csv"));
    assert_eq!(rows.len(), 3, "every task's run is in the merged table");
    for r in &rows {
        assert!(r.iter().any(|c| c == "16"), "the forwarded --size 16 16 reached the task: {r:?}");
    }
}

#[test]
fn equal_time_path_tracing_matches_the_same_spp_bit_for_bit() {
    let scene = common::seed_scene("cornell_box_reflective_sphere.obj");
    let timed = common::experiment(&scene, 16, 16, "shade: path(seconds: 0.05)", "");
    let a = common::render(&timed);
    let n = a.report.counters["spp_reached"];
    assert!(n >= 1);
    assert!(a.report.notes.iter().any(|s| s.contains("equal-time")), "{:?}", a.report.notes);
    let fixed = common::experiment(&scene, 16, 16, &format!("shade: path(spp: {n})"), "");
    let b = common::render(&fixed);
    assert_eq!(a.film, b.film, "{n} passes of 1 spp == spp {n}");
    assert_eq!(a.report.counters["camera_rays"], b.report.counters["camera_rays"]);
}

#[test]
fn reference_noise_estimate_predicts_its_real_error_and_is_cached() {
    let dir = tmp("reference");
    let scene = common::seed_scene("cornell_box_reflective_sphere.obj");
    let exp = common::experiment(&scene, 16, 16, "shade: path()", "");
    let budget = photonlab::sweep::reference::Budget::Spp(8);
    let r = photonlab::sweep::reference::make_reference(&exp, budget, &dir, None).unwrap();
    assert!(!r.cached && r.path.is_file() && photonlab::sweep::reference::meta_path(&r.path).is_file());
    assert_eq!(r.meta.spp, 8);
    // The true error of the 8-spp average, against a 512-spp render (its own noise is
    // 1/8 of it): the two-halves estimate must be close.
    let truth = common::render(&common::experiment(&scene, 16, 16, "shade: path(spp: 512)", "")).film;
    let img = photonlab::film::read_exr(&r.path).unwrap();
    let real = photonlab::metrics::compare(&img, &truth).unwrap().rmse;
    let est = r.meta.est_ref_rmse;
    assert!(est > 0.6 * real && est < 1.5 * real, "estimated {est}, real {real}");
    // The noise floor of sweeps reads the same meta.
    assert_eq!(photonlab::sweep::records::reference_noise(&r.path), Some(est));
    let again = photonlab::sweep::reference::make_reference(&exp, budget, &dir, None).unwrap();
    assert!(again.cached && again.path == r.path);
    // Other settings, other cache entry.
    let other = photonlab::sweep::reference::make_reference(&exp, photonlab::sweep::reference::Budget::Spp(4), &dir, None).unwrap();
    assert!(!other.cached && other.path != r.path);
    // A time budget (`photonlab reference --seconds`): two halves of equal-time path
    // tracing, at least one pass each, with the samples they reached in the meta.
    let timed = photonlab::sweep::reference::make_reference(&exp, photonlab::sweep::reference::Budget::Seconds(0.1), &dir, None).unwrap();
    assert!(!timed.cached && timed.path.is_file() && timed.path != r.path);
    assert!(timed.meta.spp >= 2 && timed.meta.est_ref_rmse > 0.0, "{:?}", timed.meta);
    assert!(photonlab::sweep::reference::make_reference(&exp, photonlab::sweep::reference::Budget::Seconds(0.1), &dir, None).unwrap().cached);
    assert!(photonlab::sweep::reference::make_reference(&exp, photonlab::sweep::reference::Budget::Seconds(0.0), &dir, None).is_err());
}

#[test]
fn reference_and_compare_commands() {
    let dir = tmp("compare");
    let scene = repo().join("scenes/cornell_box_reflective_sphere.obj");
    let refs = dir.join("refs");
    let o = photonlab(&["reference", scene.to_str().unwrap(), "--spp", "4", "--size", "16", "16", "--out", refs.to_str().unwrap(), "--name", "c_ref"]);
    ok(&o);
    assert!(refs.join("c_ref.exr").is_file() && refs.join("c_ref_meta.json").is_file());
    let o = photonlab(&["reference", scene.to_str().unwrap(), "--spp", "4", "--size", "16", "16", "--out", refs.to_str().unwrap(), "--name", "c_ref"]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("cached"));
    assert!(
        !photonlab(&["reference", scene.to_str().unwrap(), "--size", "16", "16", "--out", refs.to_str().unwrap()]).status.success(),
        "a budget is required"
    );
    let runs = dir.join("runs");
    ok(&photonlab(&[
        "render",
        scene.to_str().unwrap(),
        "--size",
        "16",
        "16",
        "--shade",
        "direct",
        "--spp",
        "1",
        "--out",
        runs.to_str().unwrap(),
        "--name",
        "a",
        "-q",
    ]));
    let o =
        photonlab(&["compare", runs.join("a").to_str().unwrap(), refs.join("c_ref.exr").to_str().unwrap(), "--out", dir.to_str().unwrap(), "--name", "cmp"]);
    ok(&o);
    let side = image::open(dir.join("cmp/side_by_side.png")).unwrap();
    assert_eq!((side.width(), side.height()), (4 * 16 + 12, 16), "A | B | error map | FLIP map");
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("cmp/metrics.json")).unwrap()).unwrap();
    assert!(m["metrics"]["rmse"].as_f64().unwrap() > 0.0);
    assert!(m["flip"].as_f64().unwrap() > 0.0 && m["ssim"].as_f64().unwrap() < 1.0, "{m}");
    let printed = String::from_utf8_lossy(&o.stdout);
    assert!(printed.contains(&format!("FLIP {:.6}", m["flip"].as_f64().unwrap())) && printed.contains("SSIM"), "{printed}");
    assert!(dir.join("cmp/error_map.png").is_file() && dir.join("cmp/flip_map.png").is_file());
    // An image against itself: zero error.
    let o =
        photonlab(&["compare", runs.join("a").to_str().unwrap(), runs.join("a/image.exr").to_str().unwrap(), "--out", dir.to_str().unwrap(), "--name", "self"]);
    ok(&o);
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("self/metrics.json")).unwrap()).unwrap();
    assert_eq!(m["metrics"]["rmse"].as_f64().unwrap(), 0.0);
    assert_eq!(m["flip"].as_f64().unwrap(), 0.0);
    assert_eq!(m["ssim"].as_f64().unwrap(), 1.0);
}
