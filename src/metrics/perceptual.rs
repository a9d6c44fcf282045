//! The metrics of the image as it is seen: mean FLIP ([`super::flip`]) and SSIM
//! ([`super::ssim`]), both on the image and the reference tone-mapped to sRGB 8-bit as
//! `image.png` is (same exposure), so both judge what a reader of the PNGs sees.
use super::error_map::reference_at_size;
use super::flip::{FlipError, flip_srgb8};
use crate::film::Film;
use crate::run::RunOutcome;
use anyhow::Result;

/// FLIP (with its map) and SSIM of one image against its reference.
#[derive(Clone, Debug)]
pub struct Perceptual {
    pub flip: FlipError,
    /// `None` when the image is smaller than SSIM's 11×11 window.
    pub ssim: Option<f64>,
}

/// Measures `img` against `reference` (box-filtered down to the image's size when
/// larger, as for RMSE), both shown at `exposure` stops. FLIP (one thread: the reference
/// code is serial) runs beside SSIM (parallel by rows) on the caller's rayon pool.
pub fn measure(img: &Film, reference: &Film, exposure: f32) -> Result<Perceptual> {
    let reference = reference_at_size(img, reference)?;
    let (test8, ref8) = rayon::join(|| crate::film::io::to_srgb8(img, exposure), || crate::film::io::to_srgb8(&reference, exposure));
    let (flip, ssim) = rayon::join(
        || tracing::info_span!("flip").in_scope(|| flip_srgb8(&test8, &ref8)),
        || {
            let _s = tracing::info_span!("ssim").entered();
            super::ssim::ssim(&super::ssim::luma(&test8), &super::ssim::luma(&ref8), img.width as usize, img.height as usize)
        },
    );
    Ok(Perceptual { flip: flip?, ssim })
}

/// Puts `p` into the outcome: `report.error.flip` and `.ssim`, and the FLIP map.
pub fn apply(outcome: &mut RunOutcome, p: Perceptual) {
    if let Some(e) = &mut outcome.report.error {
        e.flip = Some(p.flip.mean);
        e.ssim = p.ssim;
    }
    outcome.flip = Some(p.flip);
}

/// Measures FLIP and SSIM of a run kept in memory (one with a reference; a run written
/// to a directory has them from `write_outputs`), at the PNG's `exposure`.
pub fn add(outcome: &mut RunOutcome, exposure: f32) -> Result<()> {
    let Some(reference) = &outcome.reference else { return Ok(()) };
    let p = measure(&outcome.film, reference, exposure)?;
    apply(outcome, p);
    Ok(())
}
