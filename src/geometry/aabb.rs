//! Axis-aligned bounding boxes, and the scalar ray–box slab test that the SIMD box tests
//! of the wide BVH nodes (`bvh4`, `bvh8`) compute lane by lane.
//!
//! The slab test follows Williams et al. 2005, "An Efficient and Robust Ray–Box
//! Intersection Algorithm": the ray carries its reciprocal direction and the sign of each
//! component, so the near and far planes of every slab are picked without a comparison and
//! a zero direction component becomes an infinite reciprocal (IEEE semantics do the rest).
//! The one case IEEE leaves undefined, `0 · ∞ = NaN` for a ray lying exactly in a slab
//! plane, is made harmless by folding each slab into the interval with comparisons that
//! keep the old bound when the new one is NaN: such a slab imposes no constraint, which is
//! the right answer for a ray running inside the plane. As in pbrt-v4's
//! `Bounds3::IntersectP`, the far distance is enlarged by `1 + 2γ(3)` so that rounding never
//! rejects a box the exact ray would touch. The scalar form (`Aabb::intersect_range`) is
//! built for the tests and for the binary traversal of the `bvh-experiments` feature; the
//! queries run its SIMD forms.
use glam::Vec3;

/// Conservative rounding-error factor γ(n) = nε/(1 − nε) with ε = 2⁻²⁴ (pbrt-v4 §6.8.1).
pub const fn gamma(n: i32) -> f32 {
    let e = f32::EPSILON * 0.5;
    (n as f32 * e) / (1.0 - n as f32 * e)
}

/// Far-distance enlargement of the slab test (pbrt-v4 `IntersectP`).
#[cfg(any(test, feature = "bvh-experiments"))]
const FAR_SCALE: f32 = 1.0 + 2.0 * gamma(3);

/// An axis-aligned box. The empty box has `min = +∞`, `max = −∞`, so that `union` and
/// `grow` need no special case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

/// A ray prepared for many slab tests: origin, reciprocal direction, and for each axis
/// whether the direction is negative (Williams et al. 2005).
#[cfg(any(test, feature = "bvh-experiments"))]
#[derive(Clone, Copy, Debug)]
pub struct RayInv {
    pub o: Vec3,
    pub inv_d: Vec3,
    pub neg: [bool; 3],
}

#[cfg(any(test, feature = "bvh-experiments"))]
impl RayInv {
    /// Zero components give ±∞ reciprocals (keeping the sign of the zero), which the slab
    /// test relies on.
    #[inline]
    pub fn new(o: Vec3, d: Vec3) -> RayInv {
        let inv_d = Vec3::ONE / d;
        RayInv { o, inv_d, neg: [inv_d.x.is_sign_negative(), inv_d.y.is_sign_negative(), inv_d.z.is_sign_negative()] }
    }
}

/// `max(a, b)` that returns `a` when `b` is NaN (and compiles to one `maxss`).
#[cfg(any(test, feature = "bvh-experiments"))]
#[inline(always)]
fn max_keep(a: f32, b: f32) -> f32 {
    if b > a { b } else { a }
}

/// `min(a, b)` that returns `a` when `b` is NaN.
#[cfg(any(test, feature = "bvh-experiments"))]
#[inline(always)]
fn min_keep(a: f32, b: f32) -> f32 {
    if b < a { b } else { a }
}

impl Aabb {
    /// The empty box: the identity of [`Aabb::union`].
    pub const fn empty() -> Aabb {
        Aabb { min: Vec3::splat(f32::INFINITY), max: Vec3::splat(f32::NEG_INFINITY) }
    }

    pub fn from_point(p: Vec3) -> Aabb {
        Aabb { min: p, max: p }
    }

    /// True when the box contains no point (some `min > max`).
    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x || self.min.y > self.max.y || self.min.z > self.max.z
    }

    #[inline]
    pub fn union(&self, other: &Aabb) -> Aabb {
        Aabb { min: self.min.min(other.min), max: self.max.max(other.max) }
    }

    /// The smallest box containing `self` and the point `p`.
    #[inline]
    pub fn grow(&self, p: Vec3) -> Aabb {
        Aabb { min: self.min.min(p), max: self.max.max(p) }
    }

    /// Centre of the box, computed as `min/2 + max/2` so that boxes near `f32::MAX` do not
    /// overflow to infinity.
    #[inline]
    pub fn centroid(&self) -> Vec3 {
        self.min * 0.5 + self.max * 0.5
    }

    /// `max − min`; zero for the empty box.
    pub fn diagonal(&self) -> Vec3 {
        if self.is_empty() { Vec3::ZERO } else { self.max - self.min }
    }

    /// Surface area, the SAH's measure of hit probability (MacDonald & Booth 1990), in f64
    /// so that boxes whose f32 area would overflow still compare. Zero for the empty box.
    pub fn surface_area_f64(&self) -> f64 {
        let d = self.diagonal().as_dvec3();
        2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
    }

    /// The axis (0 = x, 1 = y, 2 = z) of the longest extent.
    pub fn largest_axis(&self) -> usize {
        let d = self.diagonal();
        if d.x >= d.y && d.x >= d.z {
            0
        } else if d.y >= d.z {
            1
        } else {
            2
        }
    }
}

#[cfg(test)]
impl Aabb {
    pub fn contains(&self, p: Vec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }
}

/// The scalar slab test (see the module doc).
#[cfg(any(test, feature = "bvh-experiments"))]
impl Aabb {
    /// Slab test: the parametric range `[t0, t1]` of the ray inside the box, clipped to
    /// `[0, t_max]`, or `None` when it is empty. A ray lying in a face plane counts as
    /// inside (see the module documentation).
    #[inline(always)]
    pub fn intersect_range(&self, r: &RayInv, t_max: f32) -> Option<(f32, f32)> {
        let b = [self.min, self.max];
        let mut t0 = 0.0f32;
        let mut t1 = t_max;
        for a in 0..3 {
            let neg = r.neg[a] as usize;
            let near = (b[neg][a] - r.o[a]) * r.inv_d[a];
            let far = (b[1 - neg][a] - r.o[a]) * r.inv_d[a] * FAR_SCALE;
            t0 = max_keep(t0, near);
            t1 = min_keep(t1, far);
        }
        if t0 <= t1 { Some((t0, t1)) } else { None }
    }

    /// Boolean slab test against `[0, t_max]`; see `Aabb::intersect_range`.
    #[inline(always)]
    pub fn intersect_p(&self, r: &RayInv, t_max: f32) -> bool {
        self.intersect_range(r, t_max).is_some()
    }
}

impl Default for Aabb {
    fn default() -> Self {
        Aabb::empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn from_points(a: Vec3, b: Vec3) -> Aabb {
        Aabb { min: a.min(b), max: a.max(b) }
    }

    /// Tiny xorshift generator so tests need no extra crate and are reproducible.
    struct Rng(u64);
    impl Rng {
        fn f(&mut self) -> f32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }
        fn v(&mut self, lo: f32, hi: f32) -> Vec3 {
            Vec3::new(self.f(), self.f(), self.f()) * (hi - lo) + Vec3::splat(lo)
        }
    }

    #[test]
    fn empty_is_union_identity() {
        let b = from_points(Vec3::new(-1.0, 2.0, 3.0), Vec3::new(4.0, -5.0, 6.0));
        assert_eq!(Aabb::empty().union(&b), b);
        assert!(Aabb::empty().is_empty());
        assert_eq!(Aabb::empty().surface_area_f64(), 0.0);
        assert_eq!(b.grow(Vec3::new(10.0, 0.0, 0.0)).max.x, 10.0);
        assert_eq!(b.surface_area_f64(), 2.0 * (5.0 * 7.0 + 7.0 * 3.0 + 3.0 * 5.0));
        assert_eq!(b.largest_axis(), 1);
        assert_eq!(b.centroid(), Vec3::new(1.5, -1.5, 4.5));
    }

    #[test]
    fn huge_box_centroid_is_finite() {
        let b = from_points(Vec3::splat(f32::MAX), Vec3::splat(f32::MAX * 0.9));
        assert!(b.centroid().is_finite());
        assert!(b.surface_area_f64().is_finite());
    }

    /// Against a brute-force answer: sample the segment densely and see whether a sample
    /// lies in the box. Only checks rays that clearly hit or clearly miss.
    #[test]
    fn slab_test_matches_sampling() {
        let mut rng = Rng(0x9e3779b97f4a7c15);
        let b = from_points(Vec3::splat(-1.0), Vec3::new(1.0, 0.5, 2.0));
        let big = Aabb { min: b.min - 0.01, max: b.max + 0.01 };
        let small = Aabb { min: b.min + 0.01, max: b.max - 0.01 };
        let mut checked = 0;
        for _ in 0..4000 {
            let o = rng.v(-3.0, 3.0);
            let d = (rng.v(-1.0, 1.0)).normalize_or(Vec3::X);
            let t_max = 6.0 * rng.f();
            let r = RayInv::new(o, d);
            let hit = b.intersect_p(&r, t_max);
            let n = 2000;
            let inside = |bb: &Aabb| (0..=n).any(|i| bb.contains(o + d * (t_max * i as f32 / n as f32)));
            if inside(&small) {
                assert!(hit, "missed o={o} d={d}");
                checked += 1;
            } else if !inside(&big) {
                assert!(!hit, "false hit o={o} d={d}");
                checked += 1;
            }
        }
        assert!(checked > 3000);
    }

    /// Axis-parallel rays, including rays lying exactly in a face plane (the `0 · ∞` case).
    #[test]
    fn zero_direction_components() {
        let b = from_points(Vec3::ZERO, Vec3::ONE);
        for (o, d, expect) in [
            (Vec3::new(0.5, 0.5, -1.0), Vec3::Z, true),
            (Vec3::new(0.0, 0.5, -1.0), Vec3::Z, true), // in the x = min plane
            (Vec3::new(1.0, 1.0, -1.0), Vec3::Z, true), // on the max edge
            (Vec3::new(0.0, 0.0, -1.0), -Vec3::NEG_Z, true),
            (Vec3::new(1.5, 0.5, -1.0), Vec3::Z, false),
            (Vec3::new(0.5, 0.5, -1.0), -Vec3::Z, false),
            (Vec3::new(0.5, 0.5, 0.5), Vec3::new(-0.0, -0.0, 1.0), true),
            (Vec3::new(-0.0, 0.5, 2.0), Vec3::new(0.0, 0.0, -1.0), true),
        ] {
            assert_eq!(b.intersect_p(&RayInv::new(o, d), 10.0), expect, "o={o} d={d}");
        }
        // t range is clipped to [0, t_max].
        let r = RayInv::new(Vec3::new(0.5, 0.5, -1.0), Vec3::Z);
        let (t0, t1) = b.intersect_range(&r, 10.0).unwrap_or((f32::NAN, f32::NAN));
        assert_eq!(t0, 1.0);
        assert!((t1 - 2.0).abs() < 1e-6);
        assert!(!b.intersect_p(&r, 0.5));
    }
}
