//! Per-pixel error maps: where an image differs from its reference, as a false-colour PNG.
//!
//! The value shown is each pixel's *relative* RMS error over its three channels,
//! `e = sqrt(mean_c (x_c − r_c)² / (r_c² + ε))` with ε = 0.01 — the per-pixel term of
//! relMSE (Rousselle et al. 2011), so the mean of `e²` over the image is exactly the
//! run's relMSE. It is drawn on one fixed logarithmic scale for every run, 0.1 % (dark
//! violet) to 100 % (yellow) with matplotlib's viridis map (Smith & van der Walt 2015,
//! perceptually uniform and readable with colour-vision deficiencies), so maps of different
//! runs of a sweep can be compared side by side.
use crate::film::Film;
use anyhow::{Context, Result, bail};
use plotters::style::colors::colormaps::ViridisRGB;
use std::path::Path;

/// ε of relMSE: keeps dark reference pixels from dominating.
pub const REL_EPSILON: f64 = 0.01;
/// The error map's scale: log10 of the relative error at the bottom and top colour.
pub const LOG10_RANGE: (f64, f64) = (-3.0, 0.0);

/// The reference at the image's size (box-filtered down when larger, as in `compare`).
pub fn reference_at_size<'a>(img: &Film, reference: &'a Film) -> Result<std::borrow::Cow<'a, Film>> {
    if (reference.width, reference.height) == (img.width, img.height) {
        Ok(std::borrow::Cow::Borrowed(reference))
    } else if img.width > 0 && img.height > 0 && img.width <= reference.width && img.height <= reference.height {
        Ok(std::borrow::Cow::Owned(reference.resample(img.width, img.height)))
    } else {
        bail!("reference is {}x{}, the image {}x{}: the reference must be at least as large", reference.width, reference.height, img.width, img.height)
    }
}

/// Each pixel's relative RMS error against `reference` (row-major, as the film), in
/// parallel (on the caller's rayon pool).
pub fn relative_error(img: &Film, reference: &Film) -> Result<Vec<f64>> {
    use rayon::prelude::*;
    let reference = reference_at_size(img, reference)?;
    Ok(img
        .pixels
        .par_iter()
        .zip(&reference.pixels[..])
        .map(|(a, r)| {
            let s: f64 = (0..3)
                .map(|c| {
                    let (x, y) = (a[c] as f64, r[c] as f64);
                    (x - y) * (x - y) / (y * y + REL_EPSILON)
                })
                .sum();
            (s / 3.0).sqrt()
        })
        .collect())
}

/// Where `e` sits on the fixed log scale, in [0, 1]; NaN (a NaN pixel) maps to the top.
pub fn scale_position(e: f64) -> f64 {
    if e.is_nan() {
        return 1.0;
    }
    let (lo, hi) = LOG10_RANGE;
    if e <= 0.0 {
        return 0.0;
    }
    ((e.log10() - lo) / (hi - lo)).clamp(0.0, 1.0)
}

/// Entries of the colour table [`colour`] reads (the map is 8-bit per channel, so 4096
/// steps are finer than any colour step of the map).
const COLOUR_STEPS: usize = 4096;

/// The viridis colour of a position in [0, 1], from a table built once (plotters'
/// `get_color` interpolates per call: ~1.5 % of a one-pass ring render's CPU went to the
/// error map's 250k calls).
pub fn colour(t: f64) -> [u8; 3] {
    static TABLE: std::sync::OnceLock<Vec<[u8; 3]>> = std::sync::OnceLock::new();
    let table = TABLE.get_or_init(|| {
        (0..COLOUR_STEPS)
            .map(|i| {
                let c = ViridisRGB::get_color(i as f32 / (COLOUR_STEPS - 1) as f32);
                [c.0, c.1, c.2]
            })
            .collect()
    });
    let t = if t.is_nan() { 1.0 } else { t.clamp(0.0, 1.0) };
    table[(t * (COLOUR_STEPS - 1) as f64).round() as usize]
}

/// The colour of error `e`: `colour(scale_position(e))` with the logarithm taken in f32
/// (a few times cheaper than f64's, ~40 % of an error map's time; the colour can differ
/// by one of the table's 4096 steps where `e` lies within f32 rounding of a step's edge).
#[inline]
pub fn colour_of_error(e: f64) -> [u8; 3] {
    colour(error_step(e) as f64 / (COLOUR_STEPS - 1) as f64)
}

/// The colour table step of error `e`, by the f32 logarithm (see [`colour_of_error`]).
#[inline]
fn error_step(e: f64) -> usize {
    if e.is_nan() {
        return COLOUR_STEPS - 1;
    }
    let (lo, hi) = (LOG10_RANGE.0 as f32, LOG10_RANGE.1 as f32);
    let e = e as f32;
    let t = if e > 0.0 { ((e.log10() - lo) / (hi - lo)).clamp(0.0, 1.0) } else { 0.0 };
    (t * (COLOUR_STEPS - 1) as f32).round() as usize
}

/// False-colour image of per-pixel errors.
pub fn false_colour(errors: &[f64], width: u32, height: u32) -> Result<image::RgbImage> {
    if errors.len() != width as usize * height as usize {
        bail!("{} error values for a {width}x{height} image", errors.len());
    }
    use rayon::prelude::*;
    // Pixels in parallel (on the caller's rayon pool: the output jobs' own).
    let mut bytes = vec![0u8; errors.len() * 3];
    bytes.par_chunks_mut(3).zip(errors.par_iter()).with_min_len(4096).for_each(|(o, &e)| o.copy_from_slice(&colour_of_error(e)));
    image::RgbImage::from_raw(width, height, bytes).context("error map buffer")
}

/// Writes `path` (PNG): the error map of `img` against `reference`.
pub fn write_error_map(img: &Film, reference: &Film, path: &Path) -> Result<()> {
    let errors = relative_error(img, reference)?;
    let map = false_colour(&errors, img.width, img.height)?;
    crate::film::io::write_atomically(path, |tmp| Ok(map.save_with_format(tmp, image::ImageFormat::Png)?))
}

/// A horizontal colour bar of the scale (`width`×`height`), for reports.
pub fn write_colour_bar(path: &Path, width: u32, height: u32) -> Result<()> {
    let bar = image::RgbImage::from_fn(width, height, |x, _| image::Rgb(colour(x as f64 / (width.max(2) - 1) as f64)));
    crate::film::io::write_atomically(path, |tmp| Ok(bar.save_with_format(tmp, image::ImageFormat::Png)?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn per_pixel_error_has_known_values_and_averages_to_relmse() {
        let mut a = Film::new(3, 1);
        let mut r = Film::new(3, 1);
        a.pixels = vec![Vec3::splat(1.0), Vec3::splat(1.1), Vec3::new(0.0, 0.5, 2.0)];
        r.pixels = vec![Vec3::splat(1.0), Vec3::splat(1.0), Vec3::new(0.1, 0.5, 1.0)];
        let e = relative_error(&a, &r).unwrap();
        assert_eq!(e[0], 0.0);
        // 0.1 off a reference of 1: sqrt(0.01 / 1.01).
        assert!((e[1] - (0.01f64 / 1.01).sqrt()).abs() < 1e-6, "{}", e[1]);
        let m = crate::metrics::compare(&a, &r).unwrap();
        let mean_sq = e.iter().map(|v| v * v).sum::<f64>() / 3.0;
        assert!((mean_sq - m.relmse).abs() < 1e-9 * m.relmse.max(1.0), "{mean_sq} vs {}", m.relmse);
    }

    #[test]
    fn scale_is_logarithmic_and_clamped() {
        assert_eq!(scale_position(0.0), 0.0);
        assert_eq!(scale_position(1e-6), 0.0);
        assert!((scale_position(0.01) - 1.0 / 3.0).abs() < 1e-12);
        assert!((scale_position(0.1) - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(scale_position(5.0), 1.0);
        assert_eq!(scale_position(f64::NAN), 1.0);
        // The ends are viridis' ends: dark violet and yellow.
        assert_eq!(colour(0.0), [68, 1, 84]);
        assert_eq!(colour(1.0), [254, 232, 37]);
        // The f32 path takes the f64 path's step, or a neighbour at a step's edge.
        let mut same = 0;
        for k in 0..20_000 {
            let e = 10f64.powf(-4.0 + 5.0 * k as f64 / 20_000.0);
            let exact = (scale_position(e) * (COLOUR_STEPS - 1) as f64).round() as i64;
            let fast = error_step(e) as i64;
            assert!((fast - exact).abs() <= 1, "e {e}: step {fast} vs {exact}");
            same += (fast == exact) as u32;
        }
        assert!(same > 19_000, "{same} of 20000 equal");
        assert_eq!(colour_of_error(f64::NAN), colour(1.0));
        assert_eq!(colour_of_error(0.0), colour(0.0));
        assert_eq!(colour_of_error(-1.0), colour(0.0));
    }

    #[test]
    fn map_image_shows_the_error_where_it_is() {
        let r = Film { width: 2, height: 2, pixels: vec![Vec3::splat(0.5); 4] };
        let mut a = r.clone();
        a.pixels[3] = Vec3::splat(5.0);
        let e = relative_error(&a, &r).unwrap();
        let img = false_colour(&e, 2, 2).unwrap();
        assert_eq!(img.get_pixel(0, 0).0, colour(0.0));
        assert_eq!(img.get_pixel(1, 1).0, colour(1.0));
        assert!(false_colour(&e, 3, 2).is_err());
        // A larger reference is box-filtered down first.
        let big = Film { width: 4, height: 4, pixels: vec![Vec3::splat(0.5); 16] };
        assert_eq!(relative_error(&r, &big).unwrap(), vec![0.0; 4]);
        assert!(relative_error(&big, &r).is_err());
    }
}
