//! Watertight ray–triangle intersection (Woop, Benthin & Wald, "Watertight Ray/Triangle
//! Intersection", JCGT 2(1), 2013), as in pbrt-v4 `IntersectTriangle`.
//!
//! The ray is turned into the +z axis by a permutation and a shear computed once per ray
//! ([`WatertightRay`]); the triangle's vertices, relative to the ray origin, are sheared into
//! that frame and the 2D edge functions `U, V, W` decide the hit. Edges shared by two
//! triangles evaluate to the same edge function on both sides, so no ray slips through a
//! mesh. When an edge function is exactly zero it is recomputed in f64 (paper §4.2), so the
//! tie is broken consistently.
//!
//! One-sidedness comes for free: the permutation keeps the frame right-handed, so
//! `det = U + V + W > 0` exactly when the ray meets the side the normal
//! `(p1 − p0) × (p2 − p1)` points to (`d · n < 0`).
use glam::{DVec3, Vec2, Vec3};

/// Per-ray constants of the watertight test (paper §3): the axis permutation `(kx, ky, kz)`
/// that makes `kz` the ray's dominant axis, and the shear `(Sx, Sy, Sz)`. A vertex `v`
/// relative to the origin maps to `x' = v[kx] − Sx·v[kz]`, `y' = v[ky] − Sy·v[kz]`,
/// `z' = Sz·v[kz]` exactly as in the paper, so the scalar test here and the 4-wide test of
/// [`super::tri4`] run the same operations in the same order and agree to the bit.
#[derive(Clone, Copy, Debug)]
pub struct WatertightRay {
    pub o: Vec3,
    pub kx: usize,
    pub ky: usize,
    pub kz: usize,
    /// `d[kx] / d[kz]`, computed as `d[kx] · (1 / d[kz])`.
    pub sx: f32,
    pub sy: f32,
    /// `1 / d[kz]`.
    pub sz: f32,
}

impl WatertightRay {
    #[inline]
    pub fn new(o: Vec3, d: Vec3) -> WatertightRay {
        let ad = d.abs();
        let kz = if ad.x >= ad.y && ad.x >= ad.z {
            0
        } else if ad.y >= ad.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        // Swapping x and y when the ray points down its major axis keeps the winding (and
        // therefore the sign of det) meaningful.
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let sz = 1.0 / d[kz];
        let (sx, sy) = (d[kx] * sz, d[ky] * sz);
        WatertightRay { o, kx, ky, kz, sx, sy, sz }
    }

    /// A vertex relative to the ray origin, permuted and sheared: `(x', y', v[kz])`. The
    /// `z'` scale is applied later, only for hits.
    #[inline(always)]
    fn shear(&self, p: Vec3) -> (f32, f32, f32) {
        let a = (p - self.o).to_array();
        let z = a[self.kz];
        (a[self.kx] - self.sx * z, a[self.ky] - self.sy * z, z)
    }
}

/// Barycentric weights `(b0, b1, b2)` of a hit and its distance, plus which side was hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    pub t: f32,
    pub b: [f32; 3],
    /// `det > 0`: the ray met the side `(p1 − p0) × (p2 − p1)` points to.
    pub front: bool,
}

/// The watertight test for `t ∈ (0, t_max)`. A one-sided triangle (`two_sided = false`) is
/// missed by rays arriving from behind. Callers must skip degenerate triangles
/// ([`is_degenerate`]); a NaN anywhere rejects the hit.
#[inline(always)]
pub fn intersect_triangle(p: &[Vec3; 3], two_sided: bool, r: &WatertightRay, t_max: f32) -> Option<TriangleHit> {
    let (ax, ay, az) = r.shear(p[0]);
    let (bx, by, bz) = r.shear(p[1]);
    let (cx, cy, cz) = r.shear(p[2]);
    let mut u = cx * by - cy * bx;
    let mut v = ax * cy - ay * cx;
    let mut w = bx * ay - by * ax;
    if u == 0.0 || v == 0.0 || w == 0.0 {
        let f = |px: f32, py: f32, qx: f32, qy: f32| (px as f64 * qy as f64 - py as f64 * qx as f64) as f32;
        u = f(cx, cy, bx, by);
        v = f(ax, ay, cx, cy);
        w = f(bx, by, ax, ay);
    }
    let front = u >= 0.0 && v >= 0.0 && w >= 0.0;
    let back = two_sided && u <= 0.0 && v <= 0.0 && w <= 0.0;
    if !(front || back) {
        return None;
    }
    let det = u + v + w;
    if det == 0.0 {
        return None;
    }
    let tz = u * (r.sz * az) + v * (r.sz * bz) + w * (r.sz * cz);
    let inv_det = 1.0 / det;
    let t = tz * inv_det;
    if !(t > 0.0 && t < t_max) {
        return None;
    }
    Some(TriangleHit { t, b: [u * inv_det, v * inv_det, w * inv_det], front: det > 0.0 })
}

/// Unnormalised geometric normal `(p1 − p0) × (p2 − p1)`, in f64 so that huge coordinates
/// neither overflow nor lose the orientation.
pub fn triangle_cross_f64(p: &[Vec3; 3]) -> DVec3 {
    let [p0, p1, p2] = p.map(|v| v.as_dvec3());
    (p1 - p0).cross(p2 - p1)
}

/// A triangle is degenerate when its vertices are not finite or its normal is lost in f32
/// rounding (sin of the angle between two edges below ~5e-7): such a triangle has
/// (numerically) zero area and must never be hit.
pub fn is_degenerate(p: &[Vec3; 3]) -> bool {
    if !p.iter().all(|v| v.is_finite()) {
        return true;
    }
    let e1 = (p[1] - p[0]).as_dvec3();
    let e2 = (p[2] - p[1]).as_dvec3();
    let n2 = e1.cross(e2).length_squared();
    let lim = (4.0 * f32::EPSILON as f64).powi(2) * e1.length_squared() * e2.length_squared();
    !(n2 > lim)
}

/// Unit geometric normal `normalize((p1 − p0) × (p2 − p1))`; zero for a degenerate triangle
/// (the tests' reference for the normal the shapes compute).
#[cfg(test)]
pub fn triangle_normal(p: &[Vec3; 3]) -> Vec3 {
    if is_degenerate(p) {
        return Vec3::ZERO;
    }
    triangle_cross_f64(p).normalize().as_vec3()
}

/// Area of the triangle (zero when degenerate).
pub fn triangle_area(p: &[Vec3; 3]) -> f32 {
    if is_degenerate(p) {
        return 0.0;
    }
    (0.5 * triangle_cross_f64(p).length()) as f32
}

/// Hit point, interpolated from the vertices (more accurate than `o + t·d`), and uv.
pub fn interpolate(p: &[Vec3; 3], uv: &[Vec2; 3], b: [f32; 3]) -> (Vec3, Vec2) {
    (p[0] * b[0] + p[1] * b[1] + p[2] * b[2], uv[0] * b[0] + uv[1] * b[1] + uv[2] * b[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Rng(u64);
    impl Rng {
        fn f(&mut self) -> f32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }
        fn v(&mut self) -> Vec3 {
            Vec3::new(self.f(), self.f(), self.f()) * 2.0 - Vec3::ONE
        }
    }

    /// Against an independent f64 Möller–Trumbore: same hit/miss away from edges, same t.
    #[test]
    fn matches_f64_moller_trumbore() {
        let mut rng = Rng(77);
        let mut hits = 0;
        for _ in 0..20000 {
            let p = [rng.v(), rng.v(), rng.v()];
            let o = rng.v() * 3.0;
            // Aim at a point near the triangle so that most rays hit or nearly hit it.
            let (s, t) = (rng.f() * 1.2 - 0.1, rng.f() * 1.2 - 0.1);
            let target = p[0] + (p[1] - p[0]) * s + (p[2] - p[0]) * t * (1.0 - s).abs();
            let d = (target - o).normalize_or(Vec3::Y);
            let r = WatertightRay::new(o, d);
            let got = intersect_triangle(&p, true, &r, f32::INFINITY);
            // Reference.
            let [p0, p1, p2] = p.map(|v| v.as_dvec3());
            let (od, dd) = (o.as_dvec3(), d.as_dvec3());
            let (e1, e2) = (p1 - p0, p2 - p0);
            let pv = dd.cross(e2);
            let det = e1.dot(pv);
            let s = od - p0;
            let bu = s.dot(pv) / det;
            let q = s.cross(e1);
            let bv = dd.dot(q) / det;
            let t = e2.dot(q) / det;
            let margin = 1e-4;
            let inside = bu > margin && bv > margin && bu + bv < 1.0 - margin && t > margin;
            let outside = bu < -margin || bv < -margin || bu + bv > 1.0 + margin || t < -margin;
            if inside {
                let h = got.expect("reference hit missed");
                let n = triangle_cross_f64(&p);
                assert_eq!(h.front, n.dot(dd) < 0.0);
                hits += 1;
                // Values are ill-conditioned for grazing rays; compare them elsewhere.
                if n.normalize().dot(dd).abs() < 0.2 {
                    continue;
                }
                assert!((h.t as f64 - t).abs() < 1e-4 * t.max(1.0));
                assert!((h.b[1] as f64 - bu).abs() < 1e-4 && (h.b[2] as f64 - bv).abs() < 1e-4, "{h:?} {bu} {bv} {p:?}");
            } else if outside {
                assert!(got.is_none());
            }
        }
        assert!(hits > 5000, "too few hits to mean anything: {hits}");
    }

    #[test]
    fn one_sided_culls_back_faces() {
        let p = [Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, -1.0, 0.0), Vec3::new(0.0, 1.0, 0.0)];
        // n = (p1-p0) x (p2-p1) = +z.
        assert!(triangle_normal(&p).abs_diff_eq(Vec3::Z, 1e-6));
        let from_front = WatertightRay::new(Vec3::new(0.0, 0.0, 1.0), -Vec3::Z);
        let from_back = WatertightRay::new(Vec3::new(0.0, 0.0, -1.0), Vec3::Z);
        assert!(intersect_triangle(&p, false, &from_front, 10.0).is_some_and(|h| h.front));
        assert!(intersect_triangle(&p, false, &from_back, 10.0).is_none());
        assert!(intersect_triangle(&p, true, &from_back, 10.0).is_some_and(|h| !h.front));
        // t range is open: (0, t_max).
        assert!(intersect_triangle(&p, false, &from_front, 1.0).is_none());
    }

    /// Rays through a shared edge that cross the surface (the two triangles lie on opposite
    /// sides of the edge as seen along the ray) hit at least one of them, never neither
    /// (watertightness). Rays that only graze the crease may legitimately miss both.
    #[test]
    fn shared_edge_is_watertight() {
        let mut rng = Rng(5);
        let a = Vec3::new(-1.0, 0.3, -0.7);
        let b = Vec3::new(1.1, -0.2, 0.9);
        let (c1, c2) = (Vec3::new(0.2, 1.0, 0.1), Vec3::new(-0.1, -1.0, -0.3));
        let t1 = [a, b, c1];
        let t2 = [b, a, c2];
        let mut tested = 0;
        for _ in 0..5000 {
            // Interior of the edge: at a vertex the fan of two triangles is incomplete.
            let s = 0.01 + 0.98 * rng.f();
            let target = a + (b - a) * s;
            let o = target + rng.v().normalize_or(Vec3::Z) * 5.0;
            let d = (target - o).normalize();
            let side = |c: Vec3| (c - a).as_dvec3().dot(d.as_dvec3().cross((b - a).as_dvec3()));
            if side(c1) * side(c2) >= 0.0 {
                continue;
            }
            tested += 1;
            let r = WatertightRay::new(o, d);
            let h1 = intersect_triangle(&t1, true, &r, f32::INFINITY);
            let h2 = intersect_triangle(&t2, true, &r, f32::INFINITY);
            assert!(h1.is_some() || h2.is_some(), "ray slipped through the edge: o={o:?} d={d:?} s={s}");
        }
        assert!(tested > 1000, "{tested}");
    }

    #[test]
    fn degenerate_never_hits_never_nan() {
        let line = [Vec3::ZERO, Vec3::X, Vec3::X * 2.0];
        let point = [Vec3::ONE; 3];
        assert!(is_degenerate(&line) && is_degenerate(&point));
        assert_eq!(triangle_normal(&line), Vec3::ZERO);
        assert_eq!(triangle_area(&point), 0.0);
        let nan = [Vec3::NAN, Vec3::X, Vec3::Y];
        assert!(is_degenerate(&nan));
        let ok = [Vec3::ZERO, Vec3::X, Vec3::Y];
        assert!(!is_degenerate(&ok));
        assert!((triangle_area(&ok) - 0.5).abs() < 1e-7);
        // Huge but valid.
        let huge = [Vec3::ZERO, Vec3::X * 1e30, Vec3::Y * 1e30];
        assert!(!is_degenerate(&huge));
        assert!(triangle_normal(&huge).is_finite());
    }
}
