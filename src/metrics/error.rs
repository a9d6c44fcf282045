//! Image error metrics. relMSE follows Rousselle et al. 2011 (as used by most denoising
//! and sampling papers): mean over pixels and channels of (x − r)² / (r² + ε) with ε = 0.01.
use crate::film::Film;
use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ErrorMetrics {
    pub rmse: f64,
    pub relmse: f64,
    /// Mean absolute relative difference of the image means, per channel (in %).
    pub mean_abs_pct: [f64; 3],
}

/// Compares `img` with `reference`. A reference larger by an integer factor is box-
/// downsampled first (tests render small and compare with the 500×500 references).
pub fn compare(img: &Film, reference: &Film) -> Result<ErrorMetrics> {
    let reference = if (reference.width, reference.height) == (img.width, img.height) {
        std::borrow::Cow::Borrowed(reference)
    } else if img.width > 0 && reference.width % img.width == 0 && reference.width / img.width == reference.height / img.height.max(1) && reference.height % img.height.max(1) == 0 {
        std::borrow::Cow::Owned(reference.downsample(reference.width / img.width))
    } else {
        bail!("reference is {}x{}, the image {}x{}: sizes must match or differ by an integer factor", reference.width, reference.height, img.width, img.height);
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
        assert!(compare(&Film::new(3, 3), &big).is_err());
    }
}
