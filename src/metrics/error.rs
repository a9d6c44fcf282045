//! Image error metrics. relMSE follows Rousselle et al. 2011 (as used by most denoising
//! and sampling papers): mean over pixels and channels of (x − r)² / (r² + ε) with ε = 0.01.
use crate::film::Film;
use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ErrorMetrics {
    pub rmse: f64,
    pub relmse: f64,
    /// Mean absolute relative difference of the image means, per channel (in %).
    pub mean_abs_pct: [f64; 3],
}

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
    let (mut se, mut rel) = (0.0f64, 0.0f64);
    for (a, r) in img.pixels.iter().zip(&reference.pixels) {
        for c in 0..3 {
            let (x, y) = (a[c] as f64, r[c] as f64);
            let d = x - y;
            se += d * d;
            rel += d * d / (y * y + 0.01);
        }
    }
    let (mi, mr) = (img.mean(), reference.mean());
    let pct = |c: usize| if mr[c].abs() > 0.0 { 100.0 * ((mi[c] - mr[c]) / mr[c]).abs() as f64 } else { 0.0 };
    Ok(ErrorMetrics { rmse: (se / n).sqrt(), relmse: rel / n, mean_abs_pct: [pct(0), pct(1), pct(2)] })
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
