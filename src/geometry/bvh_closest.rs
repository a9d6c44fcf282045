//! The closest-hit search state of one ray and its tie rule (included from `bvh.rs` as
//! `bvh::closest`).
use super::Bvh;
use super::TraversalStats;
use super::tuning;
use crate::geometry::bvh4::prefetch_bytes;
use crate::geometry::shapes;
use crate::geometry::tri4::{Tri4, Tri4Ray};
use crate::geometry::triangle::{TriangleHit, WatertightRay};
use crate::geometry::{Hit, Primitive, Ray};

/// The closest-hit search state of one ray: `(t, primitive)` of the best hit so far and,
/// for a triangle, its leaf test's barycentrics and side; the full [`Hit`] is built once,
/// at the end ([`Closest::finish`]).
#[derive(Clone, Copy)]
pub(in crate::geometry) struct Closest {
    pub(in crate::geometry) r4: Tri4Ray,
    pub(in crate::geometry) best: u32,
    pub(in crate::geometry) t_best: f32,
    /// The winner's triangle-test result when it came from a `Tri4` lane.
    pub(in crate::geometry) lane: Option<TriangleHit>,
    pub(in crate::geometry) tests: u64,
}

impl Closest {
    #[inline(always)]
    pub(in crate::geometry) fn new(ray: &Ray, t_max: f32) -> Closest {
        Closest { r4: Tri4Ray::new(WatertightRay::new(ray.o, ray.d)), best: u32::MAX, t_best: t_max, lane: None, tests: 0 }
    }

    /// Tests a leaf's blocks and shrinks `t_cur` to the closest hit so far.
    #[inline(always)]
    pub(in crate::geometry) fn leaf<const TUNE: u32>(&mut self, bvh: &Bvh, blocks: &[Tri4], ray: &Ray, t_max: f32, t_cur: &mut f32) {
        const { assert!(TUNE & !tuning::ALL == 0) };
        let r4 = self.r4;
        let tests = bvh.leaf_hits(blocks, ray, &r4, t_max, *t_cur, |i, t, lane| self.offer::<TUNE>(bvh, i, t, lane));
        self.tests += tests;
        *t_cur = self.t_best;
    }

    /// A hit of primitive `i` at `t ≤ t_best` (and its lane's test result, for a triangle):
    /// kept when nearer, or as near with a lower scene index (the tie rule; `tie_wins` reads
    /// the scene index only on an exact tie).
    #[inline(always)]
    pub(in crate::geometry) fn offer<const TUNE: u32>(&mut self, bvh: &Bvh, i: u32, t: f32, lane: Option<TriangleHit>) {
        if t < self.t_best || (t == self.t_best && bvh.tie_wins(i, self.best)) {
            self.t_best = t;
            self.best = i;
            if TUNE & tuning::LANE_HIT != 0 {
                self.lane = lane;
            }
            if TUNE & tuning::PREFETCH_PRIM != 0
                && let Some(p) = bvh.prims.get(i as usize)
            {
                // The winner's `Primitive` is read once, after the traversal: ask for
                // it now so the miss overlaps the rest of the traversal.
                prefetch_bytes(p, &[0, size_of::<Primitive>() - 1]);
            }
        }
    }

    /// With [`tuning::LANE_HIT`] in `TUNE` and a triangle winner from a `Tri4` lane, its
    /// primitive and kept test result, to build the same [`Hit`] later with
    /// [`shapes::triangle_hit`] (as [`Closest::finish`] would now); adds the primitive tests
    /// then. Else `None`, and the caller runs [`Closest::finish`].
    #[inline(always)]
    pub(in crate::geometry) fn deferred<const TUNE: u32>(&self, stats: &mut TraversalStats) -> Option<(u32, TriangleHit)> {
        if TUNE & tuning::LANE_HIT == 0 {
            return None;
        }
        let h = self.lane?;
        stats.prim_tests += self.tests;
        Some((self.best, h))
    }

    /// The full [`Hit`] of the winner; adds the primitive tests. With
    /// [`tuning::LANE_HIT`], a triangle's `Hit` comes from its lane's kept result
    /// ([`shapes::triangle_hit`]), else (and for other shapes) from the scalar test run
    /// again: both give the same `Hit`, bit for bit, because the lane computed exactly the
    /// scalar test's values.
    #[inline(always)]
    pub(in crate::geometry) fn finish<const TUNE: u32>(self, bvh: &Bvh, ray: &Ray, stats: &mut TraversalStats) -> Option<Hit> {
        stats.prim_tests += self.tests;
        let prim = bvh.prims.get(self.best as usize)?;
        if TUNE & tuning::LANE_HIT != 0
            && let Some(h) = self.lane
        {
            return shapes::triangle_hit(prim, self.best, h);
        }
        // Same arithmetic as the hot loop, so the same root is found below next_up(t).
        shapes::intersect_with(prim, self.best, ray, &self.r4.wt, self.t_best.next_up())
    }
}
