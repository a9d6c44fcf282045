//! Unshadowed irradiance from a uniformly emitting triangle, in closed form: Lambert's
//! polygon formula (Lambert 1760; Arvo 1995, "Applications of Irradiance Tensors to the
//! Simulation of Non-Lambertian Phenomena", eq. 2; Baum, Rushmeier & Winget 1989 for the
//! clipping to the receiver's horizon).
//!
//! For a polygon with vertices `v_i` (relative to the receiver, above its tangent plane),
//! the projected solid angle is
//!
//! ```text
//! ∫_P cos θ dω = ½ · Σ_i Θ_i · (n · (v_i × v_{i+1}) / |v_i × v_{i+1}|),
//! ```
//!
//! where `Θ_i` is the angle between `v_i` and `v_{i+1}`. A Lambertian receiver with
//! albedo `kd` under an emitter of radiance `Le` reflects `kd/π · Le · ∫cos θ dω`.
//!
//! Why: next-event estimation's noise comes from two sources — where on the light a
//! sample lands (the 1/r² and cosine terms) and whether it is blocked. This formula
//! removes the first exactly; the ratio estimator in
//! [`super::direct_light`] keeps only the second (Heitz, Hill & McGuire 2018,
//! "Combining Analytic Direct Illumination and Stochastic Shadows").
use crate::material::light::LightTriangle;
use glam::Vec3;

/// `∫ cos θ dω` over the part of triangle `tri` above the plane through `p` with unit
/// normal `n`, for a one-sided emitter: 0 when `p` is behind the emitting side. In
/// `[0, π]`, finite for every input (a receiver on the triangle's edge or plane
/// gets the limit's value or 0, never NaN).
pub fn projected_solid_angle(tri: &LightTriangle, p: Vec3, n: Vec3) -> f32 {
    projected_solid_angle_polygon(&[tri.p0, tri.p0 + tri.e1, tri.p0 + tri.e2], tri.n, p, n)
}

/// [`projected_solid_angle`] of a planar convex polygon of 3 or 4 `vertices` (in order
/// around its boundary, either winding) whose emitting side faces `facing`, as
/// [`crate::material::light_polygon`] merges a split quad light back into. A split quad's
/// diagonal adds two opposite terms to the triangles' sum, so the quad's own four edges
/// give the same value (to rounding) for two thirds of the work.
pub fn projected_solid_angle_polygon(vertices: &[Vec3], facing: Vec3, p: Vec3, n: Vec3) -> f32 {
    let Some(&v0) = vertices.first() else { return 0.0 };
    // One-sided: only points in front of the emitting face receive light.
    if vertices.len() > 4 || (p - v0).dot(facing) <= 0.0 {
        return 0.0;
    }
    let mut v = [Vec3::ZERO; 4];
    for (o, x) in v.iter_mut().zip(vertices) {
        *o = *x - p;
    }
    let mut poly = [Vec3::ZERO; 5];
    let k = clip_to_horizon(&v[..vertices.len()], n, &mut poly);
    if k < 3 {
        return 0.0;
    }
    let mut unit = [Vec3::ZERO; 5];
    for i in 0..k {
        let len = poly[i].length();
        if !(len > 0.0) || !len.is_finite() {
            // The receiver sits on a vertex: the solid angle there is a limit that
            // depends on the approach; the point has measure zero.
            return 0.0;
        }
        unit[i] = poly[i] / len;
    }
    let mut sum = 0.0f32;
    for i in 0..k {
        let (a, b) = (unit[i], unit[(i + 1) % k]);
        let c = a.cross(b);
        let s = c.length();
        if !(s > 1e-12) {
            // Collinear with the receiver: the edge spans angle 0 (no contribution) or π
            // (the receiver on the edge's line; measure zero), and its plane is undefined.
            continue;
        }
        // atan2 keeps the angle accurate near 0 and π, where acos(a·b) loses digits.
        let theta = edge_angle(s, a.dot(b));
        sum += theta * n.dot(c) / s;
    }
    // The vertices' winding as seen from p decides the sign; the clipped polygon lies
    // above the tangent plane, so the integral itself is non-negative.
    let e = 0.5 * sum.abs();
    if e.is_finite() { e.min(std::f32::consts::PI) } else { 0.0 }
}

/// The angle atan2(s, c) ∈ [0, π] between two unit vectors with |a × b| = s ≥ 0 and
/// a · b = c, by a degree-11 odd minimax polynomial for atan on [0, 1] (absolute error
/// < 2·10⁻⁶ rad, the unit test checks it against `f32::atan2`) and the usual octant
/// folds. Why not `atan2`: three to four of these per light triangle at every shading
/// point made libm's atan ~10 % of the shading time; the error is far below f32 noise
/// in the irradiance sum.
#[inline]
fn edge_angle(s: f32, c: f32) -> f32 {
    let (ay, ax) = (s.abs(), c.abs());
    let (lo, hi) = if ay <= ax { (ay, ax) } else { (ax, ay) };
    if !(hi > 0.0) {
        return 0.0;
    }
    let t = lo / hi;
    let t2 = t * t;
    let mut r = t
        * (0.999_999_3
            + t2 * (-0.333_298_6
                + t2 * (0.199_465_4 + t2 * (-0.139_085_3 + t2 * (0.096_420_03 + t2 * (-0.055_909_89 + t2 * (0.021_861_23 - 0.004_054_058 * t2)))))));
    if ay > ax {
        r = std::f32::consts::FRAC_PI_2 - r;
    }
    if c < 0.0 { std::f32::consts::PI - r } else { r }
}

/// Sutherland–Hodgman clip of a convex polygon (3 or 4 vertices) against the half-space
/// `n · x ≥ 0`: writes the ≤ 5 vertices of what is left into `out` and returns their
/// count.
fn clip_to_horizon(v: &[Vec3], n: Vec3, out: &mut [Vec3; 5]) -> usize {
    let mut d = [0.0f32; 4];
    for (d, x) in d.iter_mut().zip(v) {
        *d = n.dot(*x);
    }
    let m = v.len().min(4);
    let mut k = 0;
    for i in 0..m {
        let j = (i + 1) % m;
        let (a, b, da, db) = (v[i], v[j], d[i], d[j]);
        if da >= 0.0 && k < 5 {
            out[k] = a;
            k += 1;
        }
        // The edge crosses the plane: keep the crossing point.
        if (da >= 0.0) != (db >= 0.0) && k < 5 {
            let t = da / (da - db);
            out[k] = a + (b - a) * t.clamp(0.0, 1.0);
            k += 1;
        }
    }
    k
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Rng;
    use std::f32::consts::PI;

    fn tri(p0: Vec3, p1: Vec3, p2: Vec3) -> LightTriangle {
        let e1 = p1 - p0;
        let e2 = p2 - p0;
        let c = e1.cross(e2);
        let area = 0.5 * c.length();
        let centroid = (p0 + p1 + p2) / 3.0;
        LightTriangle { p0, e1, e2, n: c.normalize(), area, centroid, radius: 1.0, le: Vec3::ONE, prim: 0, light_id: 0 }
    }

    /// `t` wound so that its emitting side faces `p` (the emitters are one-sided).
    fn facing(t: LightTriangle, p: Vec3) -> LightTriangle {
        if (p - t.p0).dot(t.n) > 0.0 { t } else { tri(t.p0, t.p0 + t.e2, t.p0 + t.e1) }
    }

    /// Monte Carlo `∫ cos θ dω` by sampling the triangle's area: Σ cos θs cos θl / r² · A.
    fn mc(t: &LightTriangle, p: Vec3, n: Vec3, samples: u32) -> f64 {
        let mut rng = Rng::new(7, crate::sampling::rng::StreamKey::Other { purpose: 90, index: 0 });
        let mut acc = 0.0f64;
        for _ in 0..samples {
            let (mut a, mut b) = (rng.f32(), rng.f32());
            if a + b > 1.0 {
                (a, b) = (1.0 - a, 1.0 - b);
            }
            let x = t.p0 + t.e1 * a + t.e2 * b;
            let d = x - p;
            let r2 = d.length_squared();
            let w = d / r2.sqrt();
            let (cs, cl) = (n.dot(w), -t.n.dot(w));
            if cs > 0.0 && cl > 0.0 {
                acc += (cs * cl / r2 * t.area) as f64;
            }
        }
        acc / samples as f64
    }

    #[test]
    fn edge_angle_matches_atan2() {
        let mut worst = 0.0f32;
        for i in 0..=20_000 {
            let phi = std::f32::consts::PI * i as f32 / 20_000.0;
            let (s, c) = (phi.sin().abs(), phi.cos());
            for scale in [1.0f32, 1e-3, 7.5] {
                worst = worst.max((edge_angle(s * scale, c * scale) - (s * scale).atan2(c * scale)).abs());
            }
        }
        assert!(worst < 2e-6, "worst error {worst} rad");
        assert_eq!(edge_angle(0.0, 0.0), 0.0);
        assert!((edge_angle(0.0, -1.0) - PI).abs() < 1e-6);
    }

    #[test]
    fn small_far_triangle_is_its_point_form_factor() {
        // A 0.01-wide triangle 10 units straight above, facing down: ≈ A / r².
        let t = facing(tri(Vec3::new(0.0, 10.0, 0.0), Vec3::new(0.0, 10.0, 0.01), Vec3::new(0.01, 10.0, 0.0)), Vec3::ZERO);
        let e = projected_solid_angle(&t, Vec3::ZERO, Vec3::Y);
        let expect = t.area / 100.0;
        assert!((e - expect).abs() < 1e-3 * expect, "{e} vs {expect}");
    }

    #[test]
    fn a_huge_light_overhead_gives_pi() {
        // Two triangles of a 2000-wide square 1 above: the whole hemisphere, ∫cos = π.
        let a = facing(tri(Vec3::new(-1e3, 1.0, -1e3), Vec3::new(-1e3, 1.0, 1e3), Vec3::new(1e3, 1.0, 1e3)), Vec3::ZERO);
        let b = facing(tri(Vec3::new(-1e3, 1.0, -1e3), Vec3::new(1e3, 1.0, 1e3), Vec3::new(1e3, 1.0, -1e3)), Vec3::ZERO);
        let e = projected_solid_angle(&a, Vec3::ZERO, Vec3::Y) + projected_solid_angle(&b, Vec3::ZERO, Vec3::Y);
        assert!((e - PI).abs() < 2e-3, "{e}");
    }

    #[test]
    fn matches_monte_carlo_including_the_horizon_clip() {
        // Triangles that are: overhead, tilted, straddling the receiver's horizon, and
        // touching the receiver's plane along an edge (a Cornell box wall meeting its light).
        let cases = [
            (tri(Vec3::new(-1.0, 1.0, -1.0), Vec3::new(-1.0, 1.0, 1.0), Vec3::new(1.0, 1.0, 0.0)), Vec3::ZERO, Vec3::Y),
            (tri(Vec3::new(1.0, 0.5, -1.0), Vec3::new(0.3, 2.0, 1.0), Vec3::new(1.5, 0.2, 1.0)), Vec3::ZERO, Vec3::new(0.3, 1.0, 0.1).normalize()),
            (
                tri(Vec3::new(-1.0, -1.0, 1.0), Vec3::new(1.0, 1.0, 1.0), Vec3::new(-1.0, 1.0, 1.0)),
                Vec3::new(0.0, -0.5, 0.0),
                Vec3::new(0.0, 1.0, 0.3).normalize(),
            ),
            (tri(Vec3::new(-1.0, -1.0, 1.0), Vec3::new(-1.0, 1.0, 1.0), Vec3::new(1.0, 1.0, 1.0)), Vec3::new(-1.0, 0.2, 0.9), Vec3::X),
        ];
        for (i, (t, p, n)) in cases.iter().enumerate() {
            // Face the receiver: the emitter is one-sided.
            let t = facing(*t, *p);
            let e = projected_solid_angle(&t, *p, *n) as f64;
            let m = mc(&t, *p, *n, 400_000);
            assert!((e - m).abs() < 0.01 * m.max(1e-3) + 2e-3, "case {i}: closed form {e} vs Monte Carlo {m}");
        }
    }

    #[test]
    fn one_sided_and_below_the_horizon_give_zero() {
        let t = tri(Vec3::new(-1.0, 1.0, -1.0), Vec3::new(1.0, 1.0, 0.0), Vec3::new(-1.0, 1.0, 1.0));
        let up = projected_solid_angle(&t, Vec3::ZERO, Vec3::Y);
        let flipped = tri(t.p0, t.p0 + t.e2, t.p0 + t.e1);
        assert!(up > 0.0 || projected_solid_angle(&flipped, Vec3::ZERO, Vec3::Y) > 0.0);
        // Whichever side faces the origin, a receiver looking away sees nothing.
        assert_eq!(projected_solid_angle(&t, Vec3::ZERO, -Vec3::Y), 0.0);
        assert_eq!(projected_solid_angle(&flipped, Vec3::ZERO, -Vec3::Y), 0.0);
    }

    #[test]
    fn degenerate_receivers_stay_finite() {
        let t = tri(Vec3::new(0.0, 1.0, 0.0), Vec3::new(1.0, 1.0, 0.0), Vec3::new(0.0, 1.0, 1.0));
        let t = if t.n.y < 0.0 { t } else { tri(t.p0, t.p0 + t.e2, t.p0 + t.e1) };
        for p in [Vec3::new(0.0, 1.0 - 1e-7, 0.0), Vec3::new(0.5, 1.0 - 1e-9, 0.0), Vec3::new(0.2, 1.0 - 1e-6, 0.2), Vec3::new(0.0, 1.0, 0.0)] {
            for n in [Vec3::Y, Vec3::X, Vec3::new(0.0, 1.0, 1.0).normalize()] {
                let e = projected_solid_angle(&t, p, n);
                assert!(e.is_finite() && (0.0..=PI).contains(&e), "{p} {n}: {e}");
            }
        }
        // A micron below the light's interior, facing it: the light fills the hemisphere.
        let e = projected_solid_angle(&t, Vec3::new(0.2, 1.0 - 1e-6, 0.2), Vec3::Y);
        assert!((e - PI).abs() < 1e-2, "{e}");
    }

    /// A split quad's polygon gives its two triangles' sum: receivers all around it,
    /// with the quad above, straddling and touching their horizons, facing it or not.
    #[test]
    fn a_quad_equals_its_two_triangles() {
        use crate::material::light_polygon::merge_into_polygons;
        // The Cornell box's light wall (z = 1, emitting toward −z), split as the loader
        // splits an `f` quad.
        let c = [Vec3::new(-1.0, -1.0, 1.0), Vec3::new(-1.0, 1.0, 1.0), Vec3::new(1.0, 1.0, 1.0), Vec3::new(1.0, -1.0, 1.0)];
        let tris = [tri(c[0], c[1], c[2]), tri(c[0], c[2], c[3])];
        assert!(tris[0].n.z < 0.0 && tris[1].n.z < 0.0);
        let polys = merge_into_polygons(&tris);
        assert_eq!(polys.len(), 1);
        let q = &polys[0];
        let mut rng = Rng::new(11, crate::sampling::rng::StreamKey::Other { purpose: 91, index: 0 });
        let mut clipped = 0;
        for _ in 0..4000 {
            let p = Vec3::new(2.4 * rng.f32() - 1.2, 2.4 * rng.f32() - 1.2, 3.0 * rng.f32() - 2.0);
            let n = crate::sampling::uniform_sphere(rng.vec2());
            let two = projected_solid_angle(&tris[0], p, n) + projected_solid_angle(&tris[1], p, n);
            let one = projected_solid_angle_polygon(q.vertices(), q.n, p, n);
            assert!((one - two).abs() <= 2e-5 * two.max(1.0), "{p} {n}: quad {one} vs triangles {two}");
            clipped += c.iter().any(|v| (*v - p).dot(n) < 0.0) as usize * (two > 0.0) as usize;
        }
        assert!(clipped > 500, "only {clipped} receivers had the quad across their horizon");
        // On the floor (y = −1, normal +y) the light's bottom edge lies in the horizon.
        for x in [-0.99f32, 0.0, 0.7] {
            let (p, n) = (Vec3::new(x, -1.0, 0.3), Vec3::Y);
            let two = projected_solid_angle(&tris[0], p, n) + projected_solid_angle(&tris[1], p, n);
            let one = projected_solid_angle_polygon(q.vertices(), q.n, p, n);
            assert!(two > 0.0 && (one - two).abs() <= 2e-5 * two, "floor {p}: {one} vs {two}");
        }
    }
}
