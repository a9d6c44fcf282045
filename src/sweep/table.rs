//! `table.md`: the sweep's results as a Markdown table in the shape of the seed paper's
//! tables ("Trace Time", "Render Time"), with the error columns the paper lacked.
//!
//! Columns: run, overrides, threads, photon trace (the `photons` and `shadow_photons`
//! stages), tree build (`photon_tree`), render (`camera_hits` + `shade`, what the seed
//! timed as rendering), total (every stage), RMSE, relMSE, mean FLIP and SSIM against the
//! reference.
use super::records::RunRecord;
use std::fmt::Write;

fn secs(v: f64) -> String {
    if v == 0.0 { "–".into() } else { format!("{v:.3}") }
}

/// The Markdown text.
pub fn to_markdown(title: &str, runs: &[RunRecord]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# {title}\n");
    s.push_str("| run | overrides | threads | photon trace (s) | tree build (s) | render (s) | total (s) | RMSE | relMSE | FLIP | SSIM |\n");
    s.push_str("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for r in runs {
        let trace = r.seconds_of("photons") + r.seconds_of("shadow_photons");
        let render = r.seconds_of("camera_hits") + r.seconds_of("shade");
        let e = r.report.error.as_ref();
        let fixed = |v: Option<f64>, p: usize| v.map_or("–".to_string(), |v| format!("{v:.p$}"));
        let (rmse, relmse) = (fixed(e.map(|e| e.rmse), 5), fixed(e.map(|e| e.relmse), 5));
        let (flip, ssim) = (fixed(e.and_then(|e| e.flip), 4), fixed(e.and_then(|e| e.ssim), 4));
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {rmse} | {relmse} | {flip} | {ssim} |",
            r.dir_name,
            r.set.join(", ").replace('|', "\\|"),
            r.report.threads,
            secs(trace),
            secs(r.seconds_of("photon_tree")),
            secs(render),
            secs(r.stage_seconds()),
        );
    }
    s.push_str("\nTimes are wall-clock seconds of each stage (scene loading excluded), from each run's report.json.\n");
    s
}
