//! SSIM, the structural similarity index of Wang, Bovik, Sheikh and Simoncelli 2004
//! ("Image quality assessment: from error visibility to structural similarity", IEEE TIP
//! 13(4)), as in their reference code: local means, variances and covariance under an
//! 11×11 Gaussian window of σ = 1.5 (normalised), C1 = (0.01 L)², C2 = (0.03 L)², the
//! index averaged over every window that lies inside the image (MATLAB's `filter2(...,
//! 'valid')`; scikit-image's `structural_similarity(gaussian_weights=True, sigma=1.5,
//! use_sample_covariance=False)` crops the same border).
//!
//! On luma, Rec. 709 weights on the sRGB 8-bit values scaled to [0, 1] (L = 1): the
//! tone-mapped image a reader sees, as FLIP is (`metrics::flip`). A crate was not used:
//! `image-compare` 0.5 averages SSIM over non-overlapping 8×8 box windows, which is not
//! the index papers report. 1 is identical; lower is worse.
use rayon::prelude::*;

/// Window side, pixels.
pub const WINDOW: usize = 11;
/// Gaussian σ of the window, pixels.
pub const SIGMA: f64 = 1.5;
pub const K1: f64 = 0.01;
pub const K2: f64 = 0.03;

/// Rec. 709 luma of an sRGB 8-bit image, in [0, 1].
pub fn luma(img: &image::RgbImage) -> Vec<f64> {
    img.pixels().map(|p| (0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64) / 255.0).collect()
}

/// The normalised 1-D Gaussian of the window.
fn kernel() -> [f64; WINDOW] {
    let r = (WINDOW / 2) as f64;
    let mut k = [0.0; WINDOW];
    for (i, v) in k.iter_mut().enumerate() {
        let d = i as f64 - r;
        *v = (-d * d / (2.0 * SIGMA * SIGMA)).exp();
    }
    let s: f64 = k.iter().sum();
    k.map(|v| v / s)
}

/// Mean SSIM of `x` against `y` (row-major `width`×`height` values in [0, 1]); `None` for
/// an image smaller than the window, where no window fits. Rows are summed in parallel
/// and added in row order, so the figure does not depend on the thread count.
pub fn ssim(x: &[f64], y: &[f64], width: usize, height: usize) -> Option<f64> {
    if width < WINDOW || height < WINDOW || x.len() != width * height || y.len() != width * height {
        return None;
    }
    let k = kernel();
    let (ow, oh) = (width - WINDOW + 1, height - WINDOW + 1);
    // Horizontal pass: for every row, the windowed sums of x, y, x², y², xy.
    let rows: Vec<[Vec<f64>; 5]> = (0..height)
        .into_par_iter()
        .map(|r| {
            let (xr, yr) = (&x[r * width..(r + 1) * width], &y[r * width..(r + 1) * width]);
            let mut out: [Vec<f64>; 5] = std::array::from_fn(|_| vec![0.0; ow]);
            for c in 0..ow {
                let mut s = [0.0f64; 5];
                for (j, &g) in k.iter().enumerate() {
                    let (a, b) = (xr[c + j], yr[c + j]);
                    s[0] += g * a;
                    s[1] += g * b;
                    s[2] += g * a * a;
                    s[3] += g * b * b;
                    s[4] += g * a * b;
                }
                for q in 0..5 {
                    out[q][c] = s[q];
                }
            }
            out
        })
        .collect();
    let (c1, c2) = (K1 * K1, K2 * K2);
    // Vertical pass and the index, one output row per task.
    let sums: Vec<f64> = (0..oh)
        .into_par_iter()
        .map(|r| {
            let mut total = 0.0;
            for c in 0..ow {
                let mut s = [0.0f64; 5];
                for (j, &g) in k.iter().enumerate() {
                    for q in 0..5 {
                        s[q] += g * rows[r + j][q][c];
                    }
                }
                let (mx, my) = (s[0], s[1]);
                let (vx, vy, cxy) = (s[2] - mx * mx, s[3] - my * my, s[4] - mx * my);
                total += ((2.0 * mx * my + c1) * (2.0 * cxy + c2)) / ((mx * mx + my * my + c1) * (vx + vy + c2));
            }
            total
        })
        .collect();
    Some(sums.iter().sum::<f64>() / (ow * oh) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_is_one_and_the_window_is_wang_et_al_s() {
        let k = kernel();
        assert!((k.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!((k[5] / k[4] - (1.0f64 / (2.0 * 2.25)).exp()).abs() < 1e-12, "σ = 1.5");
        let x: Vec<f64> = (0..20 * 16).map(|i| ((i * 37) % 101) as f64 / 100.0).collect();
        assert!((ssim(&x, &x, 20, 16).unwrap() - 1.0).abs() < 1e-12);
        assert_eq!(ssim(&x[..10 * 16], &x[..10 * 16], 10, 16), None, "no window fits");
        // Constant images: only the luminance term is left, (2 a b + C1) / (a² + b² + C1).
        let (a, b) = (vec![0.5; 144], vec![0.25; 144]);
        let want = (2.0 * 0.5 * 0.25 + K1 * K1) / (0.25 + 0.0625 + K1 * K1);
        assert!((ssim(&a, &b, 12, 12).unwrap() - want).abs() < 1e-12);
    }
}
