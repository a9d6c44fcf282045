//! The finished runs found in a sweep directory: every immediate sub-directory holding a
//! `report.json`, whoever wrote it (this process, or tasks of a job array on other
//! nodes writing into a shared directory).
use super::plan::PlannedRun;
use super::runner::Manifest;
use crate::metrics::report::{ErrorCurvePoint, ErrorReport, Report};
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// The error measure a sweep's error-against-time plot shows (`--metric`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Metric {
    /// Root mean squared error of the linear image.
    #[default]
    Rmse,
    /// Relative MSE (Rousselle et al. 2011).
    Relmse,
    /// Mean LDR-FLIP of the PNG (Andersson et al. 2020).
    Flip,
    /// SSIM of the PNG's luma (Wang et al. 2004), plotted as 1 − SSIM so lower is better.
    Ssim,
}

impl Metric {
    /// The value plotted for a run's final image: lower is better (1 − SSIM for SSIM).
    pub fn of(self, e: &ErrorReport) -> Option<f64> {
        match self {
            Metric::Rmse => Some(e.rmse),
            Metric::Relmse => Some(e.relmse),
            Metric::Flip => e.flip,
            Metric::Ssim => e.ssim.map(|s| 1.0 - s),
        }
    }
    /// The value at an intermediate image of a progressive run (measured for RMSE and
    /// relMSE only).
    pub fn of_pass(self, p: &ErrorCurvePoint) -> Option<f64> {
        match self {
            Metric::Rmse => Some(p.rmse),
            Metric::Relmse => Some(p.relmse),
            Metric::Flip | Metric::Ssim => None,
        }
    }
    /// The axis label.
    pub fn label(self) -> &'static str {
        match self {
            Metric::Rmse => "RMSE",
            Metric::Relmse => "relMSE",
            Metric::Flip => "mean FLIP",
            Metric::Ssim => "1 − SSIM",
        }
    }
}

/// One finished run.
#[derive(Clone, Debug)]
pub struct RunRecord {
    /// The sub-directory name (relative links in the report use it).
    pub dir_name: String,
    pub dir: PathBuf,
    /// From `sweep_run.json` (None for a run directory copied in from elsewhere).
    pub index: Option<usize>,
    pub set: Vec<String>,
    pub report: Report,
}

impl RunRecord {
    /// Seconds of every stage (without scene loading): the "time" of error-against-time.
    pub fn stage_seconds(&self) -> f64 {
        self.report.stages.iter().map(|s| s.seconds).sum()
    }
    /// Seconds of the stage named `stage` (0 when it did not run).
    pub fn seconds_of(&self, stage: &str) -> f64 {
        self.report.stages.iter().filter(|s| s.stage == stage).map(|s| s.seconds).sum()
    }
    /// The variant of a slot, from the plan.
    pub fn variant(&self, slot: &str) -> Option<&str> {
        self.report.plan.iter().find(|p| p.slot == slot).map(|p| p.variant.as_str())
    }
    /// The value this run's overrides give `path` (the last one wins).
    pub fn override_value(&self, path: &str) -> Option<&str> {
        self.set.iter().rev().filter_map(|s| s.split_once('=')).find(|(k, _)| k.trim() == path).map(|(_, v)| v.trim())
    }
    pub fn has_file(&self, name: &str) -> bool {
        self.dir.join(name).is_file()
    }
}

/// Every finished run under `dir`, in sweep order (then by name).
pub fn load_runs(dir: &Path) -> Result<Vec<RunRecord>> {
    let mut out = Vec::new();
    let entries = std::fs::read_dir(dir).with_context(|| format!("reading the sweep directory {}", dir.display()))?;
    for entry in entries.flatten() {
        let path = entry.path();
        let report_path = path.join("report.json");
        if !path.is_dir() || !report_path.is_file() {
            continue;
        }
        let text = std::fs::read_to_string(&report_path).with_context(|| format!("reading {}", report_path.display()))?;
        let report: Report = serde_json::from_str(&text).with_context(|| format!("parsing {}", report_path.display()))?;
        let planned: Option<PlannedRun> = std::fs::read_to_string(path.join("sweep_run.json")).ok().and_then(|t| serde_json::from_str(&t).ok());
        out.push(RunRecord {
            dir_name: entry.file_name().to_string_lossy().into_owned(),
            dir: path,
            index: planned.as_ref().map(|p| p.index),
            set: planned.map(|p| p.set).unwrap_or_default(),
            report,
        });
    }
    out.sort_by(|a, b| (a.index.unwrap_or(usize::MAX), &a.dir_name).cmp(&(b.index.unwrap_or(usize::MAX), &b.dir_name)));
    Ok(out)
}

/// The sweep's manifest, if the directory has one.
pub fn load_manifest(dir: &Path) -> Option<Manifest> {
    std::fs::read_to_string(dir.join("sweep.json")).ok().and_then(|t| serde_json::from_str(&t).ok())
}

/// The reference's own noise (its estimated RMSE), read from the `_meta.json` beside
/// it (`X.exr` → `X_meta.json`, as `photonlab reference` and the shipped references
/// write it), key `est_ref_rmse`.
pub fn reference_noise(reference: &Path) -> Option<f64> {
    let stem = reference.file_stem()?.to_string_lossy().into_owned();
    let meta = reference.with_file_name(format!("{stem}_meta.json"));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(meta).ok()?).ok()?;
    v.get("est_ref_rmse")?.as_f64()
}
