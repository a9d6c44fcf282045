//! Uniform sampling of the solid angle a triangle subtends (Arvo 1995, "Stratified
//! Sampling of Spherical Triangles", SIGGRAPH '95; the formulation of pbrt-v4 §6.5.4,
//! `SampleSphericalTriangle`).
//!
//! Why: sampling a light triangle by area gives each sample the weight
//! Le·cos θs·cos θl / (r²·pdf_A), whose 1/r² and cos θl vary wildly over a light that is
//! large or close as seen from the shading point (the Cornell box's light is its whole
//! front wall, 2 m wide, lighting walls that touch it). Sampling the spherical triangle
//! uniformly makes the weight Le·cos θs·Ω: only the receiver's cosine varies. Far or small
//! triangles gain nothing and the spherical formulas lose precision there, so callers
//! keep area sampling for them (below [`MIN_SOLID_ANGLE`] at least); beyond
//! [`MAX_SOLID_ANGLE`] (a point nearly on a huge triangle) the same (pbrt-v4's bound).
//!
//! Computed in f32 (as pbrt-v4), so only above [`MIN_SOLID_ANGLE`]: thin spherical
//! triangles (a big triangle seen at a grazing angle) lose the interior angles'
//! precision, and below ~0.01 sr samples were seen to miss the triangle (the tests
//! check grazing views down to 0.07 sr). Degenerate cases return `None`.
use glam::{Vec2, Vec3};

/// Below this solid angle (sr) the spherical formulas lose precision in f32 and callers
/// must sample by area (pbrt-v4 uses 3·10⁻⁴ with more careful arithmetic).
pub const MIN_SOLID_ANGLE: f32 = 0.05;
/// Above this solid angle (sr) callers sample by area too (pbrt-v4: `MaxSphericalSampleArea`).
pub const MAX_SOLID_ANGLE: f32 = 6.22;

/// A triangle as seen from a point: the unit vectors towards its vertices and its solid
/// angle.
#[derive(Clone, Copy, Debug)]
pub struct SphericalTriangle {
    a: Vec3,
    b: Vec3,
    c: Vec3,
    /// Solid angle (sr) by Van Oosterom & Strackee (1983):
    /// tan(Ω/2) = |a·(b×c)| / (1 + a·b + b·c + c·a).
    pub solid_angle: f32,
}

impl SphericalTriangle {
    /// Triangle `v` seen from `p`; `None` if `p` is on a vertex.
    pub fn new(p: Vec3, v: [Vec3; 3]) -> Option<SphericalTriangle> {
        let a = (v[0] - p).try_normalize()?;
        let b = (v[1] - p).try_normalize()?;
        let c = (v[2] - p).try_normalize()?;
        let num = a.dot(b.cross(c)).abs();
        let den = 1.0 + a.dot(b) + b.dot(c) + c.dot(a);
        let o = 2.0 * num.atan2(den);
        Some(SphericalTriangle { a, b, c, solid_angle: if o.is_finite() { o } else { 0.0 } })
    }

    /// A direction uniformly distributed over the solid angle, from `u` ∈ [0,1)²
    /// (stratification carries over: Arvo's map is continuous and area-preserving). `None`
    /// for a degenerate spherical triangle. The density is 1 / `solid_angle`.
    pub fn sample(&self, u: Vec2) -> Option<Vec3> {
        let (a, b, c) = (self.a, self.b, self.c);
        // The interior angle α at A is the angle between the great circles AB and AC,
        // i.e. between their normals; only its sine and cosine are needed. The area
        // α + β + γ − π is the solid angle already known (no arccosines).
        let n_ab = a.cross(b).try_normalize()?;
        let n_ca = c.cross(a).try_normalize()?;
        let cos_a = (-n_ab.dot(n_ca)).clamp(-1.0, 1.0);
        let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
        if !(self.solid_angle > 0.0) || sin_a == 0.0 {
            return None;
        }
        // The sub-triangle A B Ĉ of area u0·Ω: with A' = π + u0·Ω (its angle sum), Ĉ on
        // the arc AC follows from sin/cos of A' − α (Arvo 1995, §2).
        let (sin_x, cos_x) = (u.x * self.solid_angle).sin_cos();
        let (sin_ap, cos_ap) = (-sin_x, -cos_x); // sin(π + x), cos(π + x)
        let sin_phi = sin_ap * cos_a - cos_ap * sin_a;
        let cos_phi = cos_ap * cos_a + sin_ap * sin_a;
        let k1 = cos_phi + cos_a;
        let k2 = sin_phi - sin_a * a.dot(b);
        let den = (k2 * sin_phi + k1 * cos_phi) * sin_a;
        let cos_bp = if den != 0.0 { ((k2 + (k2 * cos_phi - k1 * sin_phi) * cos_a) / den).clamp(-1.0, 1.0) } else { 1.0 };
        let sin_bp = (1.0 - cos_bp * cos_bp).max(0.0).sqrt();
        let c_perp = (c - a * c.dot(a)).try_normalize()?;
        let c_hat = a * cos_bp + c_perp * sin_bp;
        // Then a point on the arc from B to Ĉ, uniform in the remaining measure.
        let cos_t = 1.0 - u.y * (1.0 - c_hat.dot(b));
        let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
        let w = match (c_hat - b * c_hat.dot(b)).try_normalize() {
            Some(perp) => b * cos_t + perp * sin_t,
            None => b, // Ĉ = B: the arc is a point
        };
        let w = w.normalize_or_zero();
        (w != Vec3::ZERO).then_some(w)
    }
}

/// Solid angle of triangle `v` seen from `p`; 0 for a degenerate view (p in the
/// triangle's plane, or on a vertex).
pub fn solid_angle(p: Vec3, v: [Vec3; 3]) -> f32 {
    SphericalTriangle::new(p, v).map_or(0.0, |s| s.solid_angle)
}

/// A direction from `p` uniformly distributed over the solid angle of triangle `v`
/// ([`SphericalTriangle::sample`]).
pub fn sample(p: Vec3, v: [Vec3; 3], u: Vec2) -> Option<Vec3> {
    SphericalTriangle::new(p, v)?.sample(u)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::{Rng, StreamKey};

    /// Does the ray `p + t·w`, t > 0, meet triangle `v` (with a relative tolerance)?
    fn meets(p: Vec3, w: Vec3, v: [Vec3; 3]) -> Option<Vec3> {
        let (p, w) = (p.as_dvec3(), w.as_dvec3());
        let [a, b, c] = v.map(|x| x.as_dvec3());
        let n = (b - a).cross(c - a);
        let t = (a - p).dot(n) / w.dot(n);
        if !(t > 0.0) {
            return None;
        }
        let x = p + w * t;
        let area = n.length();
        let l0 = (b - x).cross(c - x).dot(n) / (area * area);
        let l1 = (c - x).cross(a - x).dot(n) / (area * area);
        let l2 = 1.0 - l0 - l1;
        let tol = -1e-4;
        (l0 >= tol && l1 >= tol && l2 >= tol).then_some(Vec3::new(l0 as f32, l1 as f32, l2 as f32))
    }

    /// The solid angle of the four faces of a regular tetrahedron from its centre is π
    /// each; an octant triangle (unit axes seen from the origin) is 4π/8.
    #[test]
    fn solid_angle_of_known_triangles() {
        let oct = solid_angle(Vec3::ZERO, [Vec3::X, Vec3::Y, Vec3::Z]);
        assert!((oct - std::f32::consts::FRAC_PI_2).abs() < 1e-5, "{oct}");
        let t = [Vec3::new(1.0, 1.0, 1.0), Vec3::new(1.0, -1.0, -1.0), Vec3::new(-1.0, 1.0, -1.0), Vec3::new(-1.0, -1.0, 1.0)];
        for f in [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]] {
            let o = solid_angle(Vec3::ZERO, f.map(|i| t[i]));
            assert!((o - std::f32::consts::PI).abs() < 1e-5, "{o}");
        }
        assert_eq!(solid_angle(Vec3::ZERO, [Vec3::X, Vec3::X * 2.0, Vec3::Y]), 0.0, "p in the plane");
        assert_eq!(solid_angle(Vec3::X, [Vec3::X, Vec3::Y, Vec3::Z]), 0.0, "p on a vertex");
    }

    /// Samples land on the triangle, and uniformly in solid angle: each of the four
    /// midpoint sub-triangles receives its share Ω_i/Ω of the samples within 4σ, for
    /// triangles seen up close (Ω ≈ 2.5 sr), at a distance and at a grazing angle.
    #[test]
    fn samples_are_uniform_in_solid_angle() {
        let tri = [Vec3::new(-1.0, 1.0, -1.0), Vec3::new(1.0, 1.0, -1.0), Vec3::new(1.0, 1.0, 1.0)];
        let views = [
            Vec3::new(0.3, 0.9, 0.1),
            Vec3::new(0.2, -3.0, 0.4),
            Vec3::new(2.0, 0.8, -1.2),
            Vec3::new(1.6, 0.9, -1.1),
            Vec3::new(1.2, 0.97, 0.9),
            Vec3::new(0.0, 0.0, 0.0),
        ];
        let mid = |i: usize, j: usize| (tri[i] + tri[j]) * 0.5;
        let subs = [[tri[0], mid(0, 1), mid(0, 2)], [tri[1], mid(1, 2), mid(0, 1)], [tri[2], mid(0, 2), mid(1, 2)], [mid(0, 1), mid(1, 2), mid(0, 2)]];
        for p in views {
            let omega = solid_angle(p, tri);
            assert!(omega > MIN_SOLID_ANGLE, "{p}: {omega}");
            let parts: Vec<f32> = subs.iter().map(|s| solid_angle(p, *s)).collect();
            assert!((parts.iter().sum::<f32>() - omega).abs() < 1e-4 * omega.max(1.0), "sub-triangles add up");
            let n = 40_000usize;
            let mut counts = [0usize; 4];
            let mut rng = Rng::new(7, StreamKey::Pixel { index: 0, sample: 0 });
            for _ in 0..n {
                let w = sample(p, tri, rng.vec2()).unwrap_or_else(|| panic!("{p}: no sample"));
                assert!((w.length() - 1.0).abs() < 1e-5);
                let Some(_) = meets(p, w, tri) else { panic!("{p}: {w} misses the triangle") };
                let k = subs.iter().position(|s| meets(p, w, *s).is_some()).unwrap_or_else(|| panic!("in no sub-triangle"));
                counts[k] += 1;
            }
            for (k, &c) in counts.iter().enumerate() {
                let q = (parts[k] / omega) as f64;
                let sigma = (n as f64 * q * (1.0 - q)).sqrt();
                assert!((c as f64 - n as f64 * q).abs() < 4.0 * sigma, "{p}: part {k} got {c} of {n}, expected {:.0}", n as f64 * q);
            }
        }
    }

    /// Degenerate triangles and views give no sample and no solid angle, never NaN.
    #[test]
    fn degenerate_views_give_nothing() {
        let line = [Vec3::ZERO, Vec3::X, Vec3::X * 2.0];
        assert_eq!(solid_angle(Vec3::Y, line), 0.0);
        assert!(sample(Vec3::Y, line, Vec2::new(0.3, 0.6)).is_none());
        let tri = [Vec3::ZERO, Vec3::X, Vec3::Y];
        assert!(sample(Vec3::new(0.2, 0.2, 0.0), tri, Vec2::new(0.5, 0.5)).is_none_or(|w| w.is_finite()), "p inside the triangle's plane");
        assert!(sample(Vec3::ZERO, tri, Vec2::new(0.5, 0.5)).is_none(), "p on a vertex");
    }
}
