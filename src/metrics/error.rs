//! Image error metrics. relMSE follows Rousselle et al. 2011 (as used by most denoising
//! and sampling papers): mean over pixels and channels of (x − r)² / (r² + ε) with ε = 0.01.
use crate::film::Film;
use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ErrorMetrics {
    pub rmse: f64,
    pub relmse: f64,
    /// Mean absolute percentage error per channel: the mean over pixels of
    /// 100·|x − r| / (|r| + 0.01) (the 0.01 keeps black reference pixels from dominating,
    /// as relMSE's ε does).
    pub mean_abs_pct: [f64; 3],
    /// Signed difference of the image means per channel, relative to the reference's mean
    /// (in %): the bias left when per-pixel errors cancel (0 where the reference mean is 0).
    pub mean_bias_pct: [f64; 3],
}

/// Regulariser of the relative metrics.
const EPS_REL: f64 = 0.01;

/// Pixels per partial sum of [`compare`].
const SUM_CHUNK: usize = 16384;

/// Compares `img` with `reference`. A larger reference is box-filtered down to the
/// image's size first (tests render small and compare with the 500×500 references).
pub fn compare(img: &Film, reference: &Film) -> Result<ErrorMetrics> {
    let reference = if (reference.width, reference.height) == (img.width, img.height) {
        std::borrow::Cow::Borrowed(reference)
    } else if img.width > 0 && img.height > 0 && img.width <= reference.width && img.height <= reference.height {
        std::borrow::Cow::Owned(reference.resample(img.width, img.height))
    } else {
        bail!(
            "reference is {}x{}, the image {}x{}: the reference must be at least as large (it is box-filtered down)",
            reference.width,
            reference.height,
            img.width,
            img.height
        );
    };
    let n = (img.pixels.len() * 3).max(1) as f64;
    // Partial sums over fixed chunks in parallel, added in chunk order: the same figures
    // for any thread count (a run's report must not depend on it).
    use rayon::prelude::*;
    let partial: Vec<(f64, f64, [f64; 3])> = img
        .pixels
        .par_chunks(SUM_CHUNK)
        .zip(reference.pixels.par_chunks(SUM_CHUNK))
        .map(|(a, r)| {
            let (mut se, mut rel, mut ape) = (0.0f64, 0.0f64, [0.0f64; 3]);
            for (a, r) in a.iter().zip(r) {
                for c in 0..3 {
                    let (x, y) = (a[c] as f64, r[c] as f64);
                    let d = x - y;
                    se += d * d;
                    rel += d * d / (y * y + EPS_REL);
                    ape[c] += d.abs() / (y.abs() + EPS_REL);
                }
            }
            (se, rel, ape)
        })
        .collect();
    let (mut se, mut rel, mut ape) = (0.0f64, 0.0f64, [0.0f64; 3]);
    for (s, r, a) in partial {
        se += s;
        rel += r;
        for c in 0..3 {
            ape[c] += a[c];
        }
    }
    let per_channel = (img.pixels.len()).max(1) as f64;
    let (mi, mr) = (img.mean(), reference.mean());
    let bias = |c: usize| if mr[c].abs() > 0.0 { 100.0 * ((mi[c] - mr[c]) / mr[c]) as f64 } else { 0.0 };
    Ok(ErrorMetrics { rmse: (se / n).sqrt(), relmse: rel / n, mean_abs_pct: ape.map(|s| 100.0 * s / per_channel), mean_bias_pct: [bias(0), bias(1), bias(2)] })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn known_answers() {
        let mut a = Film::new(2, 1);
        let mut b = Film::new(2, 1);
        a.pixels = vec![Vec3::splat(1.0), Vec3::splat(0.0)];
        b.pixels = vec![Vec3::splat(0.0), Vec3::splat(0.0)];
        let m = compare(&a, &b).unwrap();
        // Half the samples differ by 1: MSE 0.5.
        assert!((m.rmse - 0.5f64.sqrt()).abs() < 1e-12);
        assert!((m.relmse - 0.5 / 0.01).abs() < 1e-9);
        assert_eq!(compare(&a, &a).unwrap().rmse, 0.0);
        // Per-pixel errors that cancel in the mean: +50 % and −50 % give a mean absolute
        // percentage of 50 and no bias.
        let mut r = Film::new(2, 1);
        r.pixels = vec![Vec3::splat(1.0), Vec3::splat(2.0)];
        let mut x = Film::new(2, 1);
        x.pixels = vec![Vec3::splat(1.5), Vec3::splat(1.0)];
        let m = compare(&x, &r).unwrap();
        let want = 100.0 * (0.5 / 1.01 + 1.0 / 2.01) / 2.0;
        assert!(m.mean_abs_pct.iter().all(|&p| (p - want).abs() < 1e-9), "{:?} vs {want}", m.mean_abs_pct);
        assert!(m.mean_bias_pct.iter().all(|&p| (p - 100.0 * (1.25 - 1.5) / 1.5).abs() < 1e-4), "{:?}", m.mean_bias_pct);
    }

    #[test]
    fn downsampled_reference() {
        let mut big = Film::new(4, 4);
        for (i, p) in big.pixels.iter_mut().enumerate() {
            *p = Vec3::splat(i as f32);
        }
        let small = big.downsample(2);
        assert_eq!(small.get(0, 0), Vec3::splat((0.0 + 1.0 + 4.0 + 5.0) / 4.0));
        assert_eq!(compare(&small, &big).unwrap().rmse, 0.0);
        assert!(compare(&Film::new(8, 8), &big).is_err());
        // Non-integer ratio: a constant image stays constant, the mean is kept.
        let r = big.resample(3, 3);
        let m: f32 = r.pixels.iter().map(|p| p.x).sum::<f32>() / 9.0;
        assert!((m - big.mean().x).abs() < 1e-4, "{m}");
        let mut flat = Film::new(5, 5);
        flat.pixels.iter_mut().for_each(|p| *p = Vec3::splat(2.0));
        assert!(flat.resample(2, 3).pixels.iter().all(|p| (p.x - 2.0).abs() < 1e-6));
    }
}
