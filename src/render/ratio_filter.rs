//! Denoising the ratio estimator's visible fraction over neighbouring pixels (Heitz, Hill
//! & McGuire 2018, "Combining Analytic Direct Illumination and Stochastic Shadows", §5).
//!
//! The ratio estimator ([`super::direct_light_ratio`]) writes direct light as an exact
//! closed form `pen` times a noisy visible fraction `Σ w·V / Σ w` over a few shadow
//! rays. Heitz et al. filter the numerator and the denominator images with the same
//! weights and only then divide: where the shadow is smooth (a large light's penumbra,
//! the Cornell box's whole front wall) the fraction borrows its neighbours' rays, and
//! the closed form keeps the shading's own detail (cosines, distance to the light),
//! which a filter of the final image would blur. Texture and normals are untouched: they
//! are in `pen`, not in the fraction.
//!
//! The filter is a separable cross-bilateral tent of radius `R` pixels: a horizontal
//! then a vertical pass, each tap kept only where the neighbour's first diffuse vertex
//! lies on a like surface (normals within ~25°, path length within 5 %), so a shadow
//! does not bleed across an object's silhouette. Like any such filter it trades a little
//! bias (a shadow edge sharper than `R` pixels is softened) for much less noise; with
//! `R = 0` nothing is filtered and the image is the plain ratio estimate.
use super::direct_light_ratio::RatioParts;
use glam::Vec3;
use rayon::prelude::*;

/// What one pixel keeps for the filter: the mean over its samples of the penumbra
/// lights' closed form (with the path throughput), the summed shadow-ray weights, and
/// where its first diffuse vertex lies (path length, quantised normal).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PixelSplit {
    pub pen: Vec3,
    pub num: f32,
    pub den: f32,
    /// Path length from the camera to the first diffuse vertex; 0 = none yet.
    pub depth: f32,
    pub normal: [i8; 3],
}

/// Normals of neighbours that may share shadow rays: cos ≥ 0.9 (~25°).
const MIN_COS: f32 = 0.9;
/// Path lengths of neighbours that may share shadow rays: within 5 %.
const MAX_REL_DEPTH: f32 = 0.05;

impl PixelSplit {
    /// Adds one sample's parts at a first diffuse vertex `depth` along its path with
    /// normal `n`, through throughput `beta`, for a pixel of `spp` samples.
    pub fn add(&mut self, parts: &RatioParts, beta: Vec3, spp: u32, depth: f32, n: Vec3) {
        self.pen += beta * parts.pen / spp.max(1) as f32;
        self.num += parts.num;
        self.den += parts.den;
        if self.depth == 0.0 && depth > 0.0 && depth.is_finite() {
            self.depth = depth;
            self.normal = n.to_array().map(|c| (c.clamp(-1.0, 1.0) * 127.0).round() as i8);
        }
    }

    /// May `other`'s shadow rays stand in for this pixel's? (Normals compared in the
    /// quantised integers: 127² · cos, less ~2 % for the rounding.)
    #[inline]
    fn alike(&self, other: &PixelSplit) -> bool {
        const MIN_DOT: i32 = ((MIN_COS - 0.02) * 127.0 * 127.0) as i32;
        let (a, b) = (self.normal, other.normal);
        let dot = a[0] as i32 * b[0] as i32 + a[1] as i32 * b[1] as i32 + a[2] as i32 * b[2] as i32;
        other.depth > 0.0 && (self.depth - other.depth).abs() <= MAX_REL_DEPTH * self.depth && dot >= MIN_DOT
    }

    /// The fraction from this pixel's own rays.
    fn own_ratio(&self) -> f32 {
        if self.den > 0.0 { (self.num / self.den).clamp(0.0, 1.0) } else { 0.0 }
    }
}

/// The direct light each pixel's penumbra lights add, `pen · ratio`, with the ratio's
/// numerator and denominator filtered over a `(2·radius + 1)²` separable neighbourhood
/// (`radius = 0`: each pixel's own rays). `splits` is the film's pixels, row-major,
/// `width` per row.
pub fn resolve(splits: &[PixelSplit], width: usize, radius: usize) -> Vec<Vec3> {
    let mut out = vec![Vec3::ZERO; splits.len()];
    resolve_into(&mut splits.to_vec(), width, radius, out.par_chunks_mut(width.max(1)), |o, v| *o = v);
    out
}

/// [`resolve`], handing pixel `i`'s value to `apply` with the `i`-th item of `rows`
/// (the film's rows, e.g. the pixels' own `Radiance` column split by row), so that no
/// image-sized output is allocated. `rows` must have `width` items per row. The
/// horizontal pass's sums overwrite `splits`' `num` and `den` (no image-sized buffer of
/// their own either: on this VM fresh memory costs ~1 ms per MB).
pub fn resolve_into<'a, T: Send + 'a>(
    splits: &mut [PixelSplit],
    width: usize,
    radius: usize,
    rows: impl IndexedParallelIterator<Item = &'a mut [T]>,
    apply: impl Fn(&mut T, Vec3) + Sync,
) {
    let height = if width == 0 { 0 } else { splits.len() / width };
    let radius = if height * width == splits.len() { radius } else { 0 };
    let tent = |k: usize| (radius + 1 - k) as f32;
    // Horizontal pass, in place: each row's (num, den) become their filtered sums, read
    // from a copy of the row (nothing to do at radius 0).
    if radius > 0 {
        splits.par_chunks_mut(width).with_max_len(4).for_each_init(Vec::new, |copy: &mut Vec<PixelSplit>, row| {
            copy.clear();
            copy.extend_from_slice(row);
            for (x, (o, c)) in row.iter_mut().zip(copy.iter()).enumerate() {
                let (mut n, mut d) = (tent(0) * c.num, tent(0) * c.den);
                if c.depth > 0.0 {
                    // The taps x − radius ..= x + radius that exist, the centre done.
                    let (lo, hi) = (x.saturating_sub(radius), (x + radius).min(width - 1));
                    for (j, nb) in copy[lo..=hi].iter().enumerate() {
                        let k = (lo + j).abs_diff(x);
                        if k != 0 && c.alike(nb) {
                            n += tent(k) * nb.num;
                            d += tent(k) * nb.den;
                        }
                    }
                }
                (o.num, o.den) = (n, d);
            }
        });
    }
    let splits: &[PixelSplit] = splits;
    // Vertical pass over the horizontal sums, with the same likeness test.
    rows.zip(splits.par_chunks(width.max(1))).enumerate().with_max_len(4).for_each(|(y, (out, row))| {
        for (x, (o, c)) in out.iter_mut().zip(row).enumerate() {
            if c.pen == Vec3::ZERO {
                continue;
            }
            let ratio = if radius == 0 {
                c.own_ratio()
            } else {
                // `num`, `den` now hold the horizontal sums.
                let (mut n, mut d) = (tent(0) * c.num, tent(0) * c.den);
                if c.depth > 0.0 {
                    for r in y.saturating_sub(radius)..=(y + radius).min(height - 1) {
                        let (k, nb) = (r.abs_diff(y), &splits[r * width + x]);
                        if k != 0 && c.alike(nb) {
                            n += tent(k) * nb.num;
                            d += tent(k) * nb.den;
                        }
                    }
                }
                if d > 0.0 { (n / d).clamp(0.0, 1.0) } else { 0.0 }
            };
            apply(o, c.pen * ratio);
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn px(num: f32, den: f32, depth: f32, n: Vec3) -> PixelSplit {
        let mut s = PixelSplit::default();
        s.add(&RatioParts { lit: Vec3::ZERO, pen: Vec3::ONE, num, den }, Vec3::ONE, 1, depth, n);
        s
    }

    /// Radius 0 is the plain estimate; a noisy half-visible wall (each pixel's two rays
    /// saw 0, 1 or 2 of the light) is filtered to its mean, and a fully lit or fully
    /// shadowed wall stays exact.
    #[test]
    fn noisy_fraction_is_averaged_and_constant_ones_kept() {
        let (w, h) = (16usize, 16usize);
        let noisy: Vec<PixelSplit> = (0..w * h).map(|i| px([0.0, 1.0, 1.0, 2.0][(i * 7 + i / w) % 4], 2.0, 3.0, Vec3::Z)).collect();
        let raw = resolve(&noisy, w, 0);
        assert!(raw.iter().zip(&noisy).all(|(r, s)| (r.x - s.num / 2.0).abs() < 1e-6));
        let out = resolve(&noisy, w, 3);
        let centre: Vec<f32> = (4..12).flat_map(|y| (4..12).map(move |x| y * w + x)).map(|i| out[i].x).collect();
        let worst = centre.iter().map(|v| (v - 0.5).abs()).fold(0.0f32, f32::max);
        assert!(worst < 0.08, "filtered fraction off 0.5 by {worst}");
        let mean = out.iter().map(|v| v.x).sum::<f32>() / out.len() as f32;
        assert!((mean - 0.5).abs() < 0.02, "mean {mean}");
        for v in [0.0f32, 2.0] {
            let flat: Vec<PixelSplit> = (0..w * h).map(|_| px(v, 2.0, 3.0, Vec3::Z)).collect();
            assert!(resolve(&flat, w, 3).iter().all(|r| (r.x - v / 2.0).abs() < 1e-6));
        }
    }

    /// Rays do not cross a silhouette: a lit wall beside a shadowed one at another depth,
    /// or with another normal, keeps its own fraction right up to the edge.
    #[test]
    fn no_bleeding_across_depth_or_normal_edges() {
        let (w, h) = (12usize, 6usize);
        for (depth_b, n_b) in [(6.0f32, Vec3::Z), (3.0, Vec3::X)] {
            let s: Vec<PixelSplit> = (0..w * h).map(|i| if i % w < w / 2 { px(2.0, 2.0, 3.0, Vec3::Z) } else { px(0.0, 2.0, depth_b, n_b) }).collect();
            let out = resolve(&s, w, 3);
            for (i, o) in out.iter().enumerate() {
                let want = if i % w < w / 2 { 1.0 } else { 0.0 };
                assert!((o.x - want).abs() < 1e-6, "pixel {i}: {} want {want}", o.x);
            }
        }
    }

    /// A pixel whose own rays all missed (den 0) takes its neighbours' fraction; pixels
    /// with no diffuse vertex add nothing.
    #[test]
    fn a_pixel_without_rays_borrows_and_an_empty_one_adds_nothing() {
        let w = 5usize;
        let mut s: Vec<PixelSplit> = (0..w * 3).map(|_| px(2.0, 2.0, 3.0, Vec3::Z)).collect();
        s[7] = px(0.0, 0.0, 3.0, Vec3::Z);
        s[3] = PixelSplit::default();
        let out = resolve(&s, w, 2);
        assert!((out[7].x - 1.0).abs() < 1e-6, "{}", out[7].x);
        assert_eq!(out[3], Vec3::ZERO);
        assert_eq!(resolve(&s, w, 0)[7], Vec3::ZERO);
    }
}
