//! Piecewise-constant distributions on [0, 1) and [0, 1)² (pbrt-v4 §A.5.1–A.5.2,
//! `PiecewiseConstant1D` / `PiecewiseConstant2D`), sampled by inverting their CDFs.
//!
//! A 1D distribution over `n` equal cells has density `f(x) = w_i / ∫f` on cell
//! `i = ⌊x n⌋`, with `∫f = Σ w_i / n`. The 2D one is a marginal over rows (v) and one
//! conditional per row (u), so `p(u, v) = w_ij / ∫∫f` (pbrt-v4 eq. A.14 onwards).
//!
//! Numerics: weights and densities are f32, the CDF and the sums behind it f64, so a texel
//! 1e6 times brighter than its neighbours does not swallow them. Sampling picks the cell
//! `i` with `cdf[i] ≤ u < cdf[i+1]`; with `u` clamped below 1 that interval always has
//! positive width, so a sample never lands in a zero-weight cell, its index is always in
//! range and its pdf is never 0 (`u = 1.0` is read as the largest f32 below 1).
//!
//! Weights must be finite and ≥ 0: callers refuse others with their range checks
//! (`LightDesc::check` for environment maps); any that get here count as 0 rather than
//! poisoning the CDF. If every weight is 0 the distribution is **uniform** (pbrt-v4's
//! choice) and [`PiecewiseConstant1D::integral`] is 0, so a caller can tell it apart. An
//! empty weight list is read as one zero weight.
use glam::Vec2;

/// The largest f32 below 1: where a sample `u = 1.0` is moved to.
pub const ONE_MINUS_EPSILON: f32 = 1.0 - f32::EPSILON / 2.0;

/// A piecewise-constant density on [0, 1) over equal cells.
#[derive(Clone, Debug, PartialEq)]
pub struct PiecewiseConstant1D {
    /// The weights as given (negative or non-finite ones replaced by 0).
    func: Vec<f32>,
    /// `n + 1` entries, `cdf[0] = 0`, `cdf[n] = 1`.
    cdf: Vec<f64>,
    /// `Σ w_i / n`, the integral of the (unnormalised) function over [0, 1].
    integral: f64,
}

impl PiecewiseConstant1D {
    /// The distribution with cell `i` in proportion to `weights[i]`.
    pub fn new(weights: &[f32]) -> PiecewiseConstant1D {
        let mut func: Vec<f32> = weights.iter().map(|&w| if w.is_finite() && w > 0.0 { w } else { 0.0 }).collect();
        if func.is_empty() {
            func.push(0.0);
        }
        let n = func.len();
        let mut cdf = Vec::with_capacity(n + 1);
        let mut sum = 0.0f64;
        cdf.push(0.0);
        for &w in &func {
            sum += w as f64;
            cdf.push(sum);
        }
        if sum > 0.0 {
            for c in &mut cdf[1..] {
                *c /= sum;
            }
        } else {
            for (i, c) in cdf.iter_mut().enumerate() {
                *c = i as f64 / n as f64;
            }
        }
        // Exactly 1 at the end, whatever the rounding of the division.
        cdf[n] = 1.0;
        PiecewiseConstant1D { func, cdf, integral: sum / n as f64 }
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.func.len()
    }

    /// Always false: there is at least one cell.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// `Σ w_i / n`; 0 when every weight is 0 (the distribution is then uniform).
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// The cell `u` falls in and the position inside it in [0, 1).
    fn find(&self, u: f32) -> (usize, f64) {
        let u = if u.is_nan() { 0.0 } else { u.clamp(0.0, ONE_MINUS_EPSILON) } as f64;
        let n = self.func.len();
        // The last i with cdf[i] <= u: past any run of zero-width cells.
        let i = (self.cdf.partition_point(|&c| c <= u).max(1) - 1).min(n - 1);
        let width = self.cdf[i + 1] - self.cdf[i];
        let offset = if width > 0.0 { ((u - self.cdf[i]) / width).clamp(0.0, 1.0 - f64::EPSILON) } else { 0.5 };
        (i, offset)
    }

    /// The density on [0, 1) of cell `i` (out of range: 0).
    fn density(&self, i: usize) -> f64 {
        match self.func.get(i) {
            Some(_) if self.integral == 0.0 => 1.0,
            Some(&w) => w as f64 / self.integral,
            None => 0.0,
        }
    }

    /// Continuous sample: `(x, pdf, index)` with `x` in [0, 1), `pdf` its density (> 0)
    /// and `index` the cell `x` lies in.
    pub fn sample(&self, u: f32) -> (f32, f32, usize) {
        let (i, offset) = self.find(u);
        let n = self.func.len() as f64;
        let x = (((i as f64 + offset) / n) as f32).min(ONE_MINUS_EPSILON);
        (x, self.density(i) as f32, i)
    }

    /// Discrete sample: `(index, probability, u_remapped)`, the last a fresh uniform
    /// number in [0, 1) made from where `u` fell inside the chosen cell (pbrt-v4's
    /// `uRemapped`).
    pub fn sample_discrete(&self, u: f32) -> (usize, f32, f32) {
        let (i, offset) = self.find(u);
        (i, self.pmf(i), (offset as f32).min(ONE_MINUS_EPSILON))
    }

    /// The density at `x` (0 outside [0, 1] or for NaN).
    pub fn pdf(&self, x: f32) -> f32 {
        if !(0.0..=1.0).contains(&x) {
            return 0.0;
        }
        let i = ((x as f64 * self.func.len() as f64) as usize).min(self.func.len() - 1);
        self.density(i) as f32
    }

    /// The probability of cell `i` (out of range: 0).
    pub fn pmf(&self, i: usize) -> f32 {
        if i < self.func.len() { (self.cdf[i + 1] - self.cdf[i]) as f32 } else { 0.0 }
    }
}

/// A piecewise-constant density on [0, 1)² over `nu × nv` equal cells: rows of constant
/// v, `weights[iv * nu + iu]`.
#[derive(Clone, Debug, PartialEq)]
pub struct PiecewiseConstant2D {
    nu: usize,
    nv: usize,
    /// One distribution in u per row.
    conditional: Vec<PiecewiseConstant1D>,
    /// The rows, in proportion to their integrals.
    marginal: PiecewiseConstant1D,
}

impl PiecewiseConstant2D {
    /// From row-major weights (`nu`, `nv` ≥ 1; missing weights count as 0).
    pub fn new(weights: &[f32], nu: usize, nv: usize) -> PiecewiseConstant2D {
        let (nu, nv) = (nu.max(1), nv.max(1));
        let conditional: Vec<PiecewiseConstant1D> = (0..nv)
            .map(|v| {
                let row: Vec<f32> = (0..nu).map(|u| weights.get(v * nu + u).copied().unwrap_or(0.0)).collect();
                PiecewiseConstant1D::new(&row)
            })
            .collect();
        // Row integrals can exceed f32 only if the weights nearly do; saturate then.
        let rows: Vec<f32> = conditional.iter().map(|c| (c.integral() as f32).min(f32::MAX)).collect();
        PiecewiseConstant2D { nu, nv, conditional, marginal: PiecewiseConstant1D::new(&rows) }
    }

    /// `(nu, nv)`.
    pub fn resolution(&self) -> (usize, usize) {
        (self.nu, self.nv)
    }

    /// `∫∫ f du dv = Σ w / (nu nv)`; 0 when every weight is 0 (then uniform).
    pub fn integral(&self) -> f64 {
        self.marginal.integral()
    }

    /// `(x, pdf, [iu, iv])`: a point in [0, 1)², its density (> 0) and its cell.
    pub fn sample(&self, u: Vec2) -> (Vec2, f32, [usize; 2]) {
        let (y, pdf_v, iv) = self.marginal.sample(u.y);
        let (x, pdf_u, iu) = self.conditional[iv].sample(u.x);
        (Vec2::new(x, y), pdf_v * pdf_u, [iu, iv])
    }

    /// The density at `p` (0 outside [0, 1]²).
    pub fn pdf(&self, p: Vec2) -> f32 {
        if !((0.0..=1.0).contains(&p.x) && (0.0..=1.0).contains(&p.y)) {
            return 0.0;
        }
        let iu = ((p.x as f64 * self.nu as f64) as usize).min(self.nu - 1);
        let iv = ((p.y as f64 * self.nv as f64) as usize).min(self.nv - 1);
        self.cell_pdf(iu, iv)
    }

    /// The density on cell `(iu, iv)` (out of range: 0).
    pub fn cell_pdf(&self, iu: usize, iv: usize) -> f32 {
        match self.conditional.get(iv) {
            Some(c) if iu < self.nu => (self.marginal.density(iv) * c.density(iu)) as f32,
            _ => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Uniform numbers in [0, 1) from a fixed-seed LCG (no dependence on the renderer's
    /// streams), plus the awkward ends 0, the largest f32 below 1, and 1 itself.
    fn us(n: usize) -> Vec<f32> {
        let mut s = 0x2545_f491_4f6c_dd1du64;
        let mut v: Vec<f32> = (0..n)
            .map(|_| {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (s >> 40) as f32 / (1u64 << 24) as f32
            })
            .collect();
        v.extend([0.0, ONE_MINUS_EPSILON, 1.0]);
        v
    }

    #[test]
    fn sampling_1d_inverts_the_cdf_and_never_picks_a_zero_cell() {
        // Leading, inner and trailing zeros, and a 1e6 cell beside a 1e-3 one.
        let w = [0.0, 0.0, 1.0, 0.0, 1e6, 1e-3, 3.0, 0.0, 0.0];
        let d = PiecewiseConstant1D::new(&w);
        let total: f64 = w.iter().map(|&x| x as f64).sum();
        assert!((d.integral() - total / 9.0).abs() < 1e-9 * total);
        let mut last = (0.0f32, 0usize);
        let mut sorted = us(20_000);
        sorted.sort_by(f32::total_cmp);
        for u in sorted {
            let (x, pdf, i) = d.sample(u);
            assert!(i < w.len() && w[i] > 0.0, "u = {u}: cell {i} has weight {}", w[i]);
            assert!((0.0..1.0).contains(&x) && pdf > 0.0 && pdf.is_finite(), "u = {u}: x = {x}, pdf = {pdf}");
            assert!((i as f32) / 9.0 <= x && x <= (i as f32 + 1.0) / 9.0, "x = {x} outside cell {i}");
            assert!((pdf as f64 - w[i] as f64 / d.integral()).abs() <= 1e-6 * pdf as f64);
            // The inverse CDF is monotone in u.
            assert!(x >= last.0 && i >= last.1, "u = {u}: x = {x} after {last:?}");
            last = (x, i);
        }
        // The 1e-3 cell still gets its share: P = 1e-3 / total.
        assert!((d.pmf(5) as f64 / (1e-3 / total) - 1.0).abs() < 1e-5);
        assert_eq!(d.pmf(0), 0.0);
        assert_eq!(d.pmf(99), 0.0);
        assert_eq!(d.pdf(0.05), 0.0);
        assert_eq!(d.pdf(-0.1), 0.0);
        assert_eq!(d.pdf(f32::NAN), 0.0);
        assert!(d.pdf(1.0) == 0.0, "x = 1 reads the last cell, which is 0 here");
    }

    #[test]
    fn discrete_sampling_frequencies_match_the_pmf() {
        let w = [1.0, 0.0, 2.0, 5.0];
        let d = PiecewiseConstant1D::new(&w);
        let n = 80_000;
        let mut counts = [0usize; 4];
        for u in us(n) {
            let (i, p, r) = d.sample_discrete(u);
            assert!(p > 0.0 && (0.0..1.0).contains(&r));
            counts[i] += 1;
        }
        for i in 0..4 {
            let expect = w[i] / 8.0;
            assert!((d.pmf(i) - expect).abs() < 1e-7);
            let f = counts[i] as f32 / (n + 3) as f32;
            assert!((f - expect).abs() < 0.01, "cell {i}: frequency {f}, pmf {expect}");
        }
        // The remapped number is uniform again: its mean is 1/2.
        let m: f32 = us(n).iter().map(|&u| d.sample_discrete(u).2).sum::<f32>() / (n + 3) as f32;
        assert!((m - 0.5).abs() < 0.01, "mean of u_remapped {m}");
    }

    #[test]
    fn all_zero_or_empty_weights_are_uniform_with_integral_zero() {
        for w in [&[0.0f32, 0.0, 0.0][..], &[][..], &[f32::NAN, -1.0, f32::INFINITY][..]] {
            let d = PiecewiseConstant1D::new(w);
            assert_eq!(d.integral(), 0.0);
            for u in us(100) {
                let (x, pdf, i) = d.sample(u);
                assert!(i < d.len() && pdf == 1.0 && (x - u.min(ONE_MINUS_EPSILON)).abs() < 1e-6, "u {u}: x {x} pdf {pdf}");
            }
            assert_eq!(d.pdf(0.3), 1.0);
        }
        let d2 = PiecewiseConstant2D::new(&[0.0; 6], 3, 2);
        assert_eq!(d2.integral(), 0.0);
        assert_eq!(d2.pdf(Vec2::new(0.2, 0.7)), 1.0);
        assert_eq!(d2.sample(Vec2::new(0.5, 0.5)).1, 1.0);
    }

    #[test]
    fn pdf_2d_integrates_to_one_and_matches_its_samples() {
        let (nu, nv) = (7, 5);
        let w: Vec<f32> = (0..nu * nv)
            .map(|k| {
                if k == 18 {
                    1e6
                } else if k % 4 == 1 {
                    0.0
                } else {
                    (k % 5) as f32 + 0.5
                }
            })
            .collect();
        let d = PiecewiseConstant2D::new(&w, nu, nv);
        assert_eq!(d.resolution(), (7, 5));
        // Midpoint rule on a grid finer than the cells (and aligned with them): exact.
        let m = 70;
        let mut s = 0.0f64;
        for j in 0..m {
            for i in 0..m {
                s += d.pdf(Vec2::new((i as f32 + 0.5) / m as f32, (j as f32 + 0.5) / m as f32)) as f64;
            }
        }
        assert!((s / (m * m) as f64 - 1.0).abs() < 1e-5, "∫∫p = {}", s / (m * m) as f64);
        let mut hits = vec![0usize; nu * nv];
        let uv = us(40_000);
        for k in 0..uv.len() - 1 {
            let (x, pdf, [iu, iv]) = d.sample(Vec2::new(uv[k], uv[k + 1]));
            assert!(iu < nu && iv < nv && w[iv * nu + iu] > 0.0);
            assert!(pdf > 0.0 && ((d.cell_pdf(iu, iv) - pdf) / pdf).abs() < 1e-5);
            assert!((0.0..1.0).contains(&x.x) && (0.0..1.0).contains(&x.y));
            hits[iv * nu + iu] += 1;
        }
        // The 1e6 cell takes nearly everything, in proportion.
        let total: f64 = w.iter().map(|&x| x as f64).sum();
        let f = hits[18] as f64 / (uv.len() - 1) as f64;
        assert!((f - 1e6 / total).abs() < 1e-3, "bright cell frequency {f}");
        assert_eq!(d.pdf(Vec2::new(1.5, 0.5)), 0.0);
        assert_eq!(d.cell_pdf(7, 0), 0.0);
    }

    #[test]
    fn one_cell_and_one_row() {
        let d = PiecewiseConstant2D::new(&[2.0], 1, 1);
        assert_eq!(d.sample(Vec2::new(0.3, 0.9)), (Vec2::new(0.3, 0.9), 1.0, [0, 0]));
        let d = PiecewiseConstant2D::new(&[1.0, 3.0], 2, 1);
        assert_eq!(d.sample(Vec2::new(0.1, 1.0)).2, [0, 0]);
        assert_eq!(d.sample(Vec2::new(0.3, 1.0)).2, [1, 0]);
        assert!((d.pdf(Vec2::new(0.75, 0.0)) - 1.5).abs() < 1e-6);
    }
}
