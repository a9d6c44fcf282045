//! `report.json`: what a run did, how long each stage took, what it counted and how far
//! the image is from the reference. Scripts read it: the keys named in the README are
//! stable.
use crate::ecs::pipeline::{Skipped, StageTiming};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ImageStats {
    pub mean_rgb: [f64; 3],
    pub nan_pixels: usize,
    pub inf_pixels: usize,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ErrorReport {
    pub reference: String,
    pub rmse: f64,
    pub relmse: f64,
    /// Mean over pixels of 100·|x − r| / (|r| + 0.01), per channel.
    pub mean_abs_pct: [f64; 3],
    /// Signed difference of the image means, % of the reference's (reports written before
    /// this field existed read as 0).
    #[serde(default)]
    pub mean_bias_pct: [f64; 3],
    /// Mean LDR-FLIP of `image.png` against the reference tone-mapped alike (Andersson et
    /// al. 2020; 0 = no visible difference, 1 = the largest; `metrics::flip`). `None` in
    /// reports written before it existed.
    #[serde(default)]
    pub flip: Option<f64>,
    /// SSIM (Wang et al. 2004) of the same two images' luma (1 = identical;
    /// `metrics::ssim`); `None` for images under 11×11 pixels and in older reports.
    #[serde(default)]
    pub ssim: Option<f64>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PlannedSlot {
    pub slot: String,
    pub stage: String,
    pub variant: String,
    pub params: String,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct StageRow {
    pub stage: String,
    pub system: String,
    pub seconds: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SkipRow {
    pub stage: String,
    pub system: String,
    pub reason: String,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Report {
    pub experiment: String,
    pub scene: String,
    pub seed: u64,
    pub threads: usize,
    pub resolution: [u32; 2],
    /// Scene loading and BVH build, before the stages.
    pub load_seconds: f64,
    pub stages: Vec<StageRow>,
    pub skipped: Vec<SkipRow>,
    pub plan: Vec<PlannedSlot>,
    pub counters: BTreeMap<String, u64>,
    pub memory_bytes: BTreeMap<String, u64>,
    /// Growth of the process's peak resident set during the stages, per photon stored
    /// (all maps); `None` without procfs or photons. See `metrics::process_memory`.
    #[serde(default)]
    pub peak_bytes_per_photon: Option<f64>,
    /// Load + every stage (excluding writing the output files).
    pub total_seconds: f64,
    pub image: ImageStats,
    pub error: Option<ErrorReport>,
    pub warnings: Vec<String>,
    pub notes: Vec<String>,
    /// Error against the reference at the intermediate images of a progressive method
    /// (`sppm`: passes 1, 2, 4, 8, … and the last); empty otherwise.
    #[serde(default)]
    pub error_curve: Vec<ErrorCurvePoint>,
}

/// One point of an error-against-time curve.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ErrorCurvePoint {
    /// Passes done when the image was taken.
    pub pass: u32,
    /// Photons emitted so far.
    pub photons: u64,
    /// Seconds since the shading stage started.
    pub seconds: f64,
    pub rmse: f64,
    pub relmse: f64,
}

/// An intermediate image a progressive shading variant left in `DebugImages` under
/// `image`, for the run to measure against the reference into [`Report::error_curve`].
#[derive(Clone, Debug)]
pub struct Snapshot {
    pub image: String,
    pub pass: u32,
    pub photons: u64,
    pub seconds: f64,
}

/// The snapshots of a run, in the order they were taken.
#[derive(bevy_ecs::prelude::Resource, Clone, Debug, Default)]
pub struct Snapshots(pub Vec<Snapshot>);

impl Report {
    pub fn stage_rows(timings: &[StageTiming]) -> Vec<StageRow> {
        timings.iter().map(|t| StageRow { stage: t.stage.to_string(), system: t.system.clone(), seconds: t.seconds }).collect()
    }
    pub fn skip_rows(skipped: &[Skipped]) -> Vec<SkipRow> {
        skipped.iter().map(|s| SkipRow { stage: s.stage.clone(), system: s.system.clone(), reason: s.reason.clone() }).collect()
    }

    /// A short table for the terminal.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        s.push_str(&format!("{:<16} {:<24} {:>10}\n", "stage", "system", "seconds"));
        s.push_str(&format!("{:<16} {:<24} {:>10.3}\n", "load", "scene+bvh", self.load_seconds));
        for r in &self.stages {
            s.push_str(&format!("{:<16} {:<24} {:>10.3}\n", r.stage, r.system, r.seconds));
        }
        s.push_str(&format!("{:<16} {:<24} {:>10.3}\n", "total", "", self.total_seconds));
        for k in &self.skipped {
            s.push_str(&format!("skipped {} ({}): {}\n", k.stage, k.system, k.reason));
        }
        if let Some(e) = &self.error {
            s.push_str(&format!("error vs {}: RMSE {:.5}  relMSE {:.5}{}\n", e.reference, e.rmse, e.relmse, perceptual_text(e)));
        }
        let m = self.image.mean_rgb;
        s.push_str(&format!(
            "image mean ({:.4}, {:.4}, {:.4}), NaN pixels {}, Inf pixels {}\n",
            m[0], m[1], m[2], self.image.nan_pixels, self.image.inf_pixels
        ));
        if let (Some(peak), Some(start)) = (self.memory_bytes.get("process_peak_rss"), self.memory_bytes.get("process_rss_at_start")) {
            let per_photon = self.peak_bytes_per_photon.map_or(String::new(), |b| format!(", {b:.0} B per stored photon"));
            s.push_str(&format!("peak memory {:.1} MiB ({:.1} MiB at start{per_photon})\n", *peak as f64 / 1048576.0, *start as f64 / 1048576.0));
        }
        s
    }
}

/// `  FLIP 0.1234  SSIM 0.9876` for the terminal (empty parts left out).
pub fn perceptual_text(e: &ErrorReport) -> String {
    let mut s = String::new();
    if let Some(f) = e.flip {
        s.push_str(&format!("  FLIP {f:.4}"));
    }
    if let Some(v) = e.ssim {
        s.push_str(&format!("  SSIM {v:.4}"));
    }
    s
}
