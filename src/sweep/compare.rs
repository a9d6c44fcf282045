//! `photonlab compare A B`: two renders side by side with the error map and the FLIP map
//! of A against B, and the metrics (RMSE, relMSE, mean FLIP, SSIM). A and B are run
//! directories (their `image.exr`) or EXR files; B is the one measured against (a larger
//! B is box-filtered down to A's size, as for references).
use crate::film;
use crate::metrics::{ErrorMetrics, compare, error_map, perceptual};
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The EXR of a run directory, or the path itself.
pub fn image_path(p: &Path) -> PathBuf {
    if p.is_dir() { p.join("image.exr") } else { p.to_path_buf() }
}

#[derive(Debug, Serialize)]
pub struct Comparison {
    pub a: String,
    pub b: String,
    pub metrics: ErrorMetrics,
    /// Mean LDR-FLIP of A against B, both shown at the comparison's exposure.
    pub flip: f64,
    /// SSIM of the same images' luma (`None` below 11×11 pixels).
    pub ssim: Option<f64>,
}

/// Writes `side_by_side.png` (A | B | error map | FLIP map), `error_map.png`,
/// `flip_map.png` and `metrics.json` into `out_dir` (which exists).
pub fn compare_images(a: &Path, b: &Path, out_dir: &Path, exposure: f32) -> Result<Comparison> {
    let (pa, pb) = (image_path(a), image_path(b));
    let fa = film::read_exr(&pa).with_context(|| format!("reading A ({})", pa.display()))?;
    let fb = film::read_exr(&pb).with_context(|| format!("reading B ({})", pb.display()))?;
    let metrics = compare(&fa, &fb).with_context(|| format!("comparing {} with {}", pa.display(), pb.display()))?;
    let fb_small = error_map::reference_at_size(&fa, &fb)?.into_owned();
    let errors = error_map::relative_error(&fa, &fb_small)?;
    let map = error_map::false_colour(&errors, fa.width, fa.height)?;
    crate::film::io::write_atomically(&out_dir.join("error_map.png"), |tmp| Ok(map.save_with_format(tmp, image::ImageFormat::Png)?))?;
    let seen = perceptual::measure(&fa, &fb_small, exposure)?;
    seen.flip.write_picture(&out_dir.join("flip_map.png"))?;
    // Side by side, separated by 4 white columns.
    let (w, h, gap) = (fa.width, fa.height, 4u32);
    let mut side = image::RgbImage::from_pixel(4 * w + 3 * gap, h, image::Rgb([255, 255, 255]));
    for (k, f) in [&fa, &fb_small].into_iter().enumerate() {
        let tile = film::io::to_srgb8(f, exposure);
        image::imageops::replace(&mut side, &tile, (k as u32 * (w + gap)) as i64, 0);
    }
    image::imageops::replace(&mut side, &map, (2 * (w + gap)) as i64, 0);
    image::imageops::replace(&mut side, &seen.flip.picture()?, (3 * (w + gap)) as i64, 0);
    crate::film::io::write_atomically(&out_dir.join("side_by_side.png"), |tmp| Ok(side.save_with_format(tmp, image::ImageFormat::Png)?))?;
    let c = Comparison { a: pa.display().to_string(), b: pb.display().to_string(), metrics, flip: seen.flip.mean, ssim: seen.ssim };
    let json = serde_json::to_string_pretty(&c)?;
    crate::film::io::write_atomically(&out_dir.join("metrics.json"), |p| Ok(std::fs::write(p, json)?))?;
    Ok(c)
}
