//! (Re)building a sweep's summary from whatever finished runs its directory holds:
//! `results.csv`, `table.md`, `error_vs_time.png/.svg` (by the metric asked for:
//! RMSE, relMSE, FLIP or SSIM), `stage_times.png/.svg`, `error_colour_bar.png`,
//! `flip_colour_bar.png` and `report.html`. Runs are found by their `report.json`, so a
//! directory that several job-array tasks wrote into is merged the same way.
use super::records::{Metric, load_manifest, load_runs, reference_noise};
use super::{csv, html, plots, table};
use anyhow::{Result, bail};
use std::path::{Path, PathBuf};

/// What the report found and wrote.
#[derive(Debug)]
pub struct ReportSummary {
    pub runs: usize,
    /// Runs the manifest lists that are not finished.
    pub missing: Vec<String>,
    pub files: Vec<PathBuf>,
    pub noise_floor: Option<f64>,
}

/// Writes every summary file into `dir`, error against time by RMSE.
pub fn build_report(dir: &Path) -> Result<ReportSummary> {
    build_report_by(dir, Metric::Rmse)
}

/// Writes every summary file into `dir`, error against time by `metric`.
pub fn build_report_by(dir: &Path, metric: Metric) -> Result<ReportSummary> {
    let runs = load_runs(dir)?;
    if runs.is_empty() {
        bail!("no finished runs (sub-directories with a report.json) in {}", dir.display());
    }
    let manifest = load_manifest(dir);
    let title = manifest.as_ref().map_or_else(|| dir.file_name().map_or("sweep".into(), |n| n.to_string_lossy().into_owned()), |m| m.experiment.clone());
    let missing: Vec<String> =
        manifest.as_ref().map_or_else(Vec::new, |m| m.runs.iter().filter(|r| !runs.iter().any(|x| x.dir_name == r.name)).map(|r| r.name.clone()).collect());
    // The noise floor of every reference that has a noise estimate, in order of first use.
    let mut noise_floors: Vec<(String, f64)> = Vec::new();
    for e in runs.iter().filter_map(|r| r.report.error.as_ref()) {
        let name = Path::new(&e.reference).file_stem().map_or_else(|| e.reference.clone(), |s| s.to_string_lossy().into_owned());
        if !noise_floors.iter().any(|(n, _)| *n == name)
            && let Some(f) = reference_noise(Path::new(&e.reference))
        {
            noise_floors.push((name, f));
        }
    }
    let noise_floor = noise_floors.first().map(|f| f.1);
    // The references' noise estimates are RMSEs: no floor is drawn (or named) for another
    // metric.
    let floors_drawn = if metric == Metric::Rmse { noise_floors.clone() } else { Vec::new() };
    let mut files = Vec::new();
    let write = |files: &mut Vec<PathBuf>, name: &str, text: String| -> Result<()> {
        let p = dir.join(name);
        crate::film::io::write_atomically(&p, |tmp| Ok(std::fs::write(tmp, &text)?))?;
        files.push(p);
        Ok(())
    };
    write(&mut files, "results.csv", csv::to_csv(&runs))?;
    write(&mut files, "table.md", table::to_markdown(&title, &runs))?;
    let mut plot_list = Vec::new();
    let series = plots::error_series(&runs, metric);
    if !series.is_empty() {
        let (png, svg) = (dir.join("error_vs_time.png"), dir.join("error_vs_time.svg"));
        plots::error_vs_time(&series, &floors_drawn, &format!("{title}: error against time"), metric, &png, &svg)?;
        let caption = format!("{} against time (log-log); error_vs_time.png is the same as PNG", metric.label());
        plot_list.push(("error_vs_time.svg".to_string(), caption));
        files.extend([dir.join("error_vs_time.png"), dir.join("error_vs_time.svg")]);
    }
    plots::stage_times(&runs, &dir.join("stage_times.png"), &dir.join("stage_times.svg"))?;
    plot_list.push(("stage_times.svg".to_string(), "seconds per stage of each run".to_string()));
    files.extend([dir.join("stage_times.png"), dir.join("stage_times.svg")]);
    let any_map = runs.iter().any(|r| r.has_file("error_map.png"));
    let colour_bar = if any_map {
        crate::metrics::error_map::write_colour_bar(&dir.join("error_colour_bar.png"), 256, 12)?;
        files.push(dir.join("error_colour_bar.png"));
        Some("error_colour_bar.png".to_string())
    } else {
        None
    };
    let flip_bar = if runs.iter().any(|r| r.has_file("flip_map.png")) {
        crate::metrics::flip::write_colour_bar(&dir.join("flip_colour_bar.png"), 256, 12)?;
        files.push(dir.join("flip_colour_bar.png"));
        Some("flip_colour_bar.png".to_string())
    } else {
        None
    };
    let mut extra_links = vec![("results.csv".to_string(), "results.csv".to_string()), ("table.md".to_string(), "table.md".to_string())];
    for f in ["error_vs_time.png", "stage_times.png", "sweep.ron", "sweep.json"] {
        if dir.join(f).exists() {
            extra_links.push((f.to_string(), f.to_string()));
        }
    }
    let page = html::Page { title: &title, plots: plot_list, colour_bar, flip_bar, noise_floors: floors_drawn, missing: missing.clone(), extra_links };
    write(&mut files, "report.html", html::render(&page, &runs))?;
    Ok(ReportSummary { runs: runs.len(), missing, files, noise_floor })
}
