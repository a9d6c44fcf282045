//! Spheres, finite vertical cylinders and horizontal annuli.
//!
//! Quadratics use the formulation of Haines et al., "Precision Improvements for Ray/Sphere
//! Intersection", Ray Tracing Gems (2019) ch. 7 (also pbrt-v4 §6.8.5): the discriminant is
//! computed as `r² − |f − (f·d/|d|²) d|²`, which keeps its precision for distant spheres,
//! and the two roots come from `q = b' + sign(b')√(aΔ)` as `c/q` and `q/a`, which avoids
//! cancellation. Hit points are then re-projected onto the surface so that the offset of
//! [`super::offset_ray_origin`] starts from a point on it.
//!
//! Every function returns the *own* (unflipped) normal; orienting it toward the ray is the
//! caller's job. Invalid parameters (non-positive radius, empty height range, NaN) make a
//! shape that is never hit.
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// The two roots `t0 ≤ t1` of `a t² − 2 b' t + c = 0` for a ray against a circle/sphere
/// of radius² `r2` at offset `f = o − center` (in 2 or 3 dimensions), or `None` when the
/// ray misses. NaN roots are possible in degenerate cases; callers test `t > 0` positively.
#[inline(always)]
fn roots(f_dot_d: f32, a: f32, f: impl Fn(f32) -> f32, f2: f32, r2: f32) -> Option<(f32, f32)> {
    let b_prime = -f_dot_d;
    // l = f + (b'/a) d is the vector from the circle's centre to the ray's closest point.
    let l2 = f(b_prime / a);
    let disc = r2 - l2;
    if !(disc >= 0.0) {
        return None;
    }
    let c = f2 - r2;
    let q = b_prime + (a * disc).sqrt().copysign(b_prime);
    let (t0, t1) = (c / q, q / a);
    Some(if t0 > t1 { (t1, t0) } else { (t0, t1) })
}

#[inline(always)]
fn first_in_range(t0: f32, t1: f32, t_max: f32, ok: impl Fn(f32) -> bool) -> Option<f32> {
    if t0 > 0.0 && t0 < t_max && ok(t0) {
        Some(t0)
    } else if t1 > 0.0 && t1 < t_max && ok(t1) {
        Some(t1)
    } else {
        None
    }
}

/// Azimuth around the vertical axis, as a fraction of a turn in [0, 1).
#[inline]
fn azimuth_u(x: f32, z: f32) -> f32 {
    let phi = z.atan2(x);
    let u = if phi < 0.0 { phi + 2.0 * PI } else { phi } / (2.0 * PI);
    if u < 1.0 { u } else { 0.0 }
}

/// Both ray parameters `t0 ≤ t1` where the ray's line meets the sphere (may be negative
/// or NaN in degenerate cases), or `None` when it misses or the radius is not positive.
#[inline]
pub fn sphere_roots(center: Vec3, radius: f32, o: Vec3, d: Vec3) -> Option<(f32, f32)> {
    if !(radius > 0.0 && radius.is_finite()) {
        return None;
    }
    let f = o - center;
    let a = d.length_squared();
    roots(f.dot(d), a, |s| (f + d * s).length_squared(), f.length_squared(), radius * radius)
}

/// Closest sphere hit in (0, t_max). Sphere radius must be positive and finite.
#[inline]
pub fn sphere_t(center: Vec3, radius: f32, o: Vec3, d: Vec3, t_max: f32) -> Option<f32> {
    let (t0, t1) = sphere_roots(center, radius, o, d)?;
    first_in_range(t0, t1, t_max, |_| true)
}

/// Point (re-projected onto the sphere), own outward unit normal, and uv: `u` the azimuth
/// around +y (from +x toward +z), `v = 1 − θ/π` with θ the polar angle from +y, so `v = 1`
/// at the top, matching the bottom-up texture rows of the seed.
pub fn sphere_surface(center: Vec3, radius: f32, o: Vec3, d: Vec3, t: f32) -> (Vec3, Vec3, Vec2) {
    let q = o + d * t - center;
    let n = q.normalize_or(Vec3::Y);
    let p = center + n * radius;
    let v = 1.0 - n.y.clamp(-1.0, 1.0).acos() / PI;
    (p, n, Vec2::new(azimuth_u(n.x, n.z), v))
}

/// Closest hit in (0, t_max) with the wall of the vertical cylinder of `radius` around the
/// axis through (axis.x, axis.z), for `y0 ≤ y ≤ y1`. Rays parallel to the axis miss (they
/// could only graze the wall).
#[inline]
pub fn cylinder_t(axis: Vec3, radius: f32, y0: f32, y1: f32, o: Vec3, d: Vec3, t_max: f32) -> Option<f32> {
    let (t0, t1) = cylinder_roots(axis, radius, y0, y1, o, d)?;
    first_in_range(t0, t1, t_max, |t| cylinder_y_ok(y0, y1, o, d, t))
}

/// Both roots `t0 ≤ t1` of the infinite cylinder (before the height test, see
/// [`cylinder_y_ok`]), or `None` when the ray's line misses it.
#[inline]
pub fn cylinder_roots(axis: Vec3, radius: f32, y0: f32, y1: f32, o: Vec3, d: Vec3) -> Option<(f32, f32)> {
    if !(radius > 0.0 && radius.is_finite() && y0 <= y1) {
        return None;
    }
    let f = Vec2::new(o.x - axis.x, o.z - axis.z);
    let d2 = Vec2::new(d.x, d.z);
    let a = d2.length_squared();
    if !(a > 0.0) {
        return None;
    }
    roots(f.dot(d2), a, |s| (f + d2 * s).length_squared(), f.length_squared(), radius * radius)
}

/// Whether the root `t` of the infinite cylinder lies within the wall's height range.
#[inline]
pub fn cylinder_y_ok(y0: f32, y1: f32, o: Vec3, d: Vec3, t: f32) -> bool {
    let y = o.y + d.y * t;
    y >= y0 && y <= y1
}

/// Point (re-projected radially onto the wall, y clamped to the range), own unit normal
/// (outward unless `inward`) and uv: `u` the azimuth, `v = (y − y0)/(y1 − y0)`.
pub fn cylinder_surface(axis: Vec3, radius: f32, y0: f32, y1: f32, inward: bool, o: Vec3, d: Vec3, t: f32) -> (Vec3, Vec3, Vec2) {
    let p = o + d * t;
    let radial = Vec2::new(p.x - axis.x, p.z - axis.z).normalize_or(Vec2::X);
    let y = p.y.clamp(y0, y1);
    let p = Vec3::new(axis.x + radial.x * radius, y, axis.z + radial.y * radius);
    let out = Vec3::new(radial.x, 0.0, radial.y);
    let n = if inward { -out } else { out };
    let h = y1 - y0;
    let v = if h > 0.0 { (y - y0) / h } else { 0.0 };
    (p, n, Vec2::new(azimuth_u(radial.x, radial.y), v))
}

/// Hit in (0, t_max) with the horizontal annulus at height `axis.y`, radii
/// `r_in ≤ ρ ≤ r_out` around the vertical axis through (axis.x, axis.z).
#[inline]
pub fn annulus_t(axis: Vec3, r_in: f32, r_out: f32, o: Vec3, d: Vec3, t_max: f32) -> Option<f32> {
    if !(r_in >= 0.0 && r_in <= r_out && r_out.is_finite() && r_out > 0.0) {
        return None;
    }
    if d.y == 0.0 {
        return None;
    }
    let t = (axis.y - o.y) / d.y;
    if !(t > 0.0 && t < t_max) {
        return None;
    }
    let rho2 = Vec2::new(o.x + d.x * t - axis.x, o.z + d.z * t - axis.z).length_squared();
    if rho2 >= r_in * r_in && rho2 <= r_out * r_out { Some(t) } else { None }
}

/// Point (exactly in the plane), own normal (`±y`), and uv: `u` the azimuth,
/// `v = (ρ − r_in)/(r_out − r_in)`.
pub fn annulus_surface(axis: Vec3, r_in: f32, r_out: f32, up: bool, o: Vec3, d: Vec3, t: f32) -> (Vec3, Vec3, Vec2) {
    let p = Vec3::new(o.x + d.x * t, axis.y, o.z + d.z * t);
    let rel = Vec2::new(p.x - axis.x, p.z - axis.z);
    let w = r_out - r_in;
    let v = if w > 0.0 { ((rel.length() - r_in) / w).clamp(0.0, 1.0) } else { 0.0 };
    let n = if up { Vec3::Y } else { Vec3::NEG_Y };
    (p, n, Vec2::new(azimuth_u(rel.x, rel.y), v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_known_answers() {
        let c = Vec3::new(1.0, 2.0, 3.0);
        let o = c - Vec3::Z * 5.0;
        assert_eq!(sphere_t(c, 2.0, o, Vec3::Z, f32::INFINITY), Some(3.0));
        // From inside: the far root.
        assert_eq!(sphere_t(c, 2.0, c, Vec3::Z, f32::INFINITY), Some(2.0));
        assert_eq!(sphere_t(c, 2.0, o, -Vec3::Z, f32::INFINITY), None);
        assert_eq!(sphere_t(c, 2.0, o + Vec3::X * 2.5, Vec3::Z, f32::INFINITY), None);
        assert_eq!(sphere_t(c, 0.0, o, Vec3::Z, f32::INFINITY), None);
        assert_eq!(sphere_t(c, -1.0, o, Vec3::Z, f32::INFINITY), None);
        let (p, n, uv) = sphere_surface(c, 2.0, o, Vec3::Z, 3.0);
        assert!(p.abs_diff_eq(c - Vec3::Z * 2.0, 1e-6) && n.abs_diff_eq(-Vec3::Z, 1e-6));
        assert!((uv.x - 0.75).abs() < 1e-6 && (uv.y - 0.5).abs() < 1e-6);
    }

    /// A distant small sphere: the RTG ch. 7 discriminant keeps the hit; naive b² − 4ac
    /// in f32 would lose it entirely at this ratio.
    #[test]
    fn sphere_far_away_precision() {
        let c = Vec3::new(0.0, 0.0, 1e5);
        let r = 0.01;
        let t = sphere_t(c, r, Vec3::ZERO, Vec3::Z, f32::INFINITY);
        assert!(t.is_some_and(|t| (t - (1e5 - r)).abs() < 0.02), "{t:?}");
        let off = Vec3::new(0.005, 0.0, 0.0);
        assert!(sphere_t(c, r, off, Vec3::Z, f32::INFINITY).is_some());
    }

    #[test]
    fn cylinder_known_answers() {
        let axis = Vec3::new(2.0, 0.0, -1.0);
        let o = Vec3::new(2.0 - 5.0, 0.5, -1.0);
        assert_eq!(cylinder_t(axis, 1.0, 0.0, 1.0, o, Vec3::X, f32::INFINITY), Some(4.0));
        // Above the wall.
        let hi = o + Vec3::Y;
        assert_eq!(cylinder_t(axis, 1.0, 0.0, 1.0, hi, Vec3::X, f32::INFINITY), None);
        // Vertical ray inside the tube never hits the wall.
        assert_eq!(cylinder_t(axis, 1.0, 0.0, 1.0, axis, Vec3::Y, f32::INFINITY), None);
        // Enters below the bottom edge, then the far side is in range.
        let d = Vec3::new(1.0, 0.25, 0.0).normalize();
        let o2 = Vec3::new(axis.x - 1.5, -0.2, axis.z);
        let t = cylinder_t(axis, 1.0, 0.0, 1.0, o2, d, f32::INFINITY).unwrap_or(f32::NAN);
        assert!((o2.x + d.x * t - (axis.x + 1.0)).abs() < 1e-5);
        let (p, n, uv) = cylinder_surface(axis, 1.0, 0.0, 1.0, true, o, Vec3::X, 4.0);
        assert!(p.abs_diff_eq(Vec3::new(1.0, 0.5, -1.0), 1e-6));
        assert!(n.abs_diff_eq(Vec3::X, 1e-6), "inward normal points to the axis");
        assert!((uv.x - 0.5).abs() < 1e-6 && (uv.y - 0.5).abs() < 1e-6);
    }

    #[test]
    fn annulus_known_answers() {
        let axis = Vec3::new(0.0, 1.0, 0.0);
        let down = Vec3::NEG_Y;
        let at = |x: f32| annulus_t(axis, 0.5, 1.0, Vec3::new(x, 3.0, 0.0), down, f32::INFINITY);
        assert_eq!(at(0.75), Some(2.0));
        assert_eq!(at(0.25), None);
        assert_eq!(at(1.25), None);
        assert_eq!(annulus_t(axis, 0.5, 1.0, Vec3::new(0.75, 3.0, 0.0), Vec3::X, f32::INFINITY), None);
        let (p, n, uv) = annulus_surface(axis, 0.5, 1.0, true, Vec3::new(0.75, 3.0, 0.0), down, 2.0);
        assert_eq!(p, Vec3::new(0.75, 1.0, 0.0));
        assert_eq!(n, Vec3::Y);
        assert!((uv.y - 0.5).abs() < 1e-6 && uv.x == 0.0);
    }
}
