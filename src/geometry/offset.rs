//! Origins for rays leaving a surface, after Wächter & Binder, "A Fast and Robust Method
//! for Avoiding Self-Intersection", Ray Tracing Gems (2019), ch. 6.
//!
//! A computed hit point is off the true surface by a few ULPs of the coordinates involved.
//! Instead of a scene-dependent `ε` along the ray, the point is pushed along the normal by a
//! fixed number of ULPs per component (integer arithmetic on the float bit patterns, so the
//! push grows with the magnitude of each coordinate). A component close to zero has ULPs
//! far smaller than the error of the point, which comes from the *other*, larger
//! coordinates; W&B give such components a fixed absolute push instead (`float_scale`
//! below `origin`). Both of those constants assume a unit-sized scene; here they are taken
//! relative to the point's largest coordinate, which makes the method scale invariant (a
//! scene at 1e-4 and one at 1e4 get the same relative offsets) and equal to W&B's original
//! for points with largest coordinate ≈ 1.
//!
//! Limitation, shared with the original: the error bound is estimated from the point alone.
//! A hit very close to the world origin on a surface whose vertices are far from it (a big
//! triangle through the origin) has an error set by those vertices; pass their magnitude to
//! [`offset_ray_origin_at_scale`] in that case.
use glam::Vec3;

/// W&B's `int_scale`: 256 ULPs along a unit normal.
const INT_SCALE: f32 = 256.0;
/// W&B's `origin` (1/32), relative to the point's largest coordinate: components smaller
/// than this fraction of it take the fallback.
const ORIGIN: f32 = 1.0 / 32.0;
/// W&B's `float_scale` (1/65536), relative to the point's largest coordinate.
const FLOAT_SCALE: f32 = 1.0 / 65536.0;
/// Below this scale everything is subnormal-ish; keep a floor so the origin itself moves.
const MIN_SCALE: f32 = 1e-30;

/// Move `p` off the surface, to the side `n` points to (the side the new ray leaves from;
/// flip `n` for rays going through or into the surface). `n` need not be exactly unit but
/// should be close. The result lies strictly on the `n` side of the plane through `p`
/// (for finite `p` and nonzero `n`) and is off `p` by about 2⁻¹⁵·max|pᵢ|.
#[inline]
pub fn offset_ray_origin(p: Vec3, n: Vec3) -> Vec3 {
    offset_ray_origin_at_scale(p, n, 0.0)
}

/// [`offset_ray_origin`] with a lower bound `scale` for the magnitude of the coordinates the
/// hit point was computed from (e.g. the largest vertex coordinate of the triangle hit).
#[inline]
pub fn offset_ray_origin_at_scale(p: Vec3, n: Vec3, scale: f32) -> Vec3 {
    let s = p.abs().max_element().max(scale).max(MIN_SCALE);
    let of_i = [(INT_SCALE * n.x) as i32, (INT_SCALE * n.y) as i32, (INT_SCALE * n.z) as i32];
    let mut out = p;
    for a in 0..3 {
        let pa = p[a];
        out[a] = if pa.abs() < ORIGIN * s || !pa.is_finite() {
            pa + FLOAT_SCALE * s * n[a]
        } else {
            // Moving the bit pattern away from zero grows |p|; toward zero shrinks it. The
            // component is at least s/32 so it cannot cross zero for |of_i| <= 256.
            let step = if pa < 0.0 { -of_i[a] } else { of_i[a] };
            f32::from_bits((pa.to_bits() as i32).wrapping_add(step) as u32)
        };
    }
    out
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
        fn unit(&mut self) -> Vec3 {
            loop {
                let v = Vec3::new(self.f(), self.f(), self.f()) * 2.0 - Vec3::ONE;
                if v.length_squared() > 1e-4 && v.length_squared() <= 1.0 {
                    return v.normalize();
                }
            }
        }
    }

    /// Offset points are strictly on the n side of the plane through p, and the offset is
    /// tiny relative to |p|, for points at scales 1e-4 .. 1e4 (some with a zero coordinate
    /// or near an axis plane, which exercise the fallback).
    #[test]
    fn offset_is_on_normal_side_and_small() {
        let mut rng = Rng(0x1234_5678_9abc_def1);
        for i in 0..20000 {
            let scale = 10f32.powf(-4.0 + 8.0 * rng.f());
            let mut p = rng.unit() * scale * (0.1 + rng.f());
            match i % 5 {
                0 => p.x = 0.0,
                1 => p.y *= 1e-3,
                2 => p = Vec3::new(p.x, -0.0, 0.0),
                _ => {}
            }
            let n = rng.unit();
            let q = offset_ray_origin(p, n);
            // Exact in f64: the sign of (q - p) · n.
            let dq = q.as_dvec3() - p.as_dvec3();
            let side = dq.dot(n.as_dvec3());
            assert!(side > 0.0, "p={p:?} n={n:?} q={q:?}");
            let rel = dq.length() / p.as_dvec3().length();
            assert!(rel < 1e-4, "offset too large: rel {rel} p={p:?} n={n:?}");
            assert!(q.is_finite());
        }
    }

    #[test]
    fn origin_and_explicit_scale() {
        let n = Vec3::new(0.0, 1.0, 0.0);
        let q = offset_ray_origin(Vec3::ZERO, n);
        assert!(q.y > 0.0 && q.x == 0.0 && q.z == 0.0);
        // With an explicit scale the point near the origin of a unit-sized mesh moves by
        // W&B's original 2^-16.
        let q = offset_ray_origin_at_scale(Vec3::new(1e-3, 0.0, 0.0), n, 1.0);
        assert_eq!(q.y, FLOAT_SCALE);
    }

    /// Matches W&B's original constants for a unit-scale point.
    #[test]
    fn matches_wachter_binder_at_unit_scale() {
        let p = Vec3::new(1.0, 0.01, -0.5);
        let n = Vec3::new(0.6, 0.0, -0.8);
        let q = offset_ray_origin(p, n);
        assert_eq!(q.x.to_bits(), 1.0f32.to_bits() + 153);
        assert_eq!(q.y, 0.01);
        assert_eq!(q.z.to_bits(), (-0.5f32).to_bits() + 204);
    }
}
