//! The ray queries on the 8-wide tree ([`crate::geometry::bvh8`]), for
//! [`WidePath::Avx2x8`](super::WidePath::Avx2x8): the same searches as the 4-wide ones in
//! `bvh.rs` and `bvh_stream.rs` — same leaf tests ([`Closest`], `Bvh::leaf_hits`), same tie
//! rule, same final [`Hit`] — with [`Walk8`] as the traversal. Every function here needs
//! AVX2; the public queries call them only after detecting it.
use super::super::bvh8::Walk8;
use super::{Bvh, Closest, TraversalStats, tuning};

use crate::geometry::tri4::Tri4Ray;
use crate::geometry::triangle::WatertightRay;
use crate::geometry::{Hit, Ray, shapes};

/// The [`tuning`] bits the public queries use on this path.
pub(super) const TUNE8: u32 = tuning::BEST;
/// The [`Walk8::step`] prefetch policy the public queries use (docs/bvh.md, session 4):
/// every entered child, for single rays and in ray streams (next-only measured no better
/// in streams and 0.8–0.9x for single rays).
pub(super) const SINGLE_NEXT_ONLY: bool = false;
pub(super) const STREAM_NEXT_ONLY: bool = false;

impl Bvh {
    /// [`Bvh::closest_hit`] on the 8-wide tree, with the prefetch policy `NEXT_ONLY` of
    /// [`Walk8::step`].
    #[target_feature(enable = "avx2,bmi1,popcnt")]
    pub(super) fn closest_hit8<const NEXT_ONLY: bool, const TUNE: u32>(&self, ray: &Ray, t_max: f32, stats: &mut TraversalStats) -> Option<Hit> {
        let mut c = Closest::new(ray, t_max);
        let mut w = Walk8::idle();
        if w.start(&self.wide8, ray, t_max) {
            let blocks = &self.wide.blocks[..];
            let mut leaf = |b: &[_], t_cur: &mut f32| {
                c.leaf::<TUNE>(self, b, ray, t_max, t_cur);
                false
            };
            while w.step::<NEXT_ONLY, TUNE>(&self.wide8, blocks, &mut leaf) {}
        }
        stats.nodes_visited += w.visited;
        c.finish::<TUNE>(self, ray, stats)
    }

    /// [`Bvh::any_hit`] on the 8-wide tree (visited near to far, which finds a blocker
    /// sooner than the unordered 4-wide walk; the answer is the same).
    #[target_feature(enable = "avx2,bmi1,popcnt")]
    pub(super) fn any_hit8(&self, ray: &Ray, t_max: f32, stats: &mut TraversalStats) -> bool {
        let r4 = Tri4Ray::new(WatertightRay::new(ray.o, ray.d));
        let (mut found, mut tests) = (false, 0u64);
        let mut w = Walk8::idle();
        if w.start(&self.wide8, ray, t_max) {
            let blocks = &self.wide.blocks[..];
            let mut leaf = |b: &[_], _: &mut f32| {
                tests += self.leaf_hits(b, ray, &r4, t_max, t_max, |_, _, _| found = true);
                found
            };
            while w.step::<SINGLE_NEXT_ONLY, TUNE8>(&self.wide8, blocks, &mut leaf) {}
        }
        stats.nodes_visited += w.visited;
        stats.prim_tests += tests;
        found
    }

    /// [`Bvh::all_hits`] on the 8-wide tree, unsorted (the caller sorts).
    #[target_feature(enable = "avx2,bmi1,popcnt")]
    pub(super) fn all_hits8(&self, ray: &Ray, t_max: f32, stats: &mut TraversalStats, out: &mut Vec<Hit>) {
        let wt = WatertightRay::new(ray.o, ray.d);
        let mut tests = 0u64;
        let mut w = Walk8::idle();
        if w.start(&self.wide8, ray, t_max) {
            let blocks = &self.wide.blocks[..];
            let mut leaf = |bs: &[crate::geometry::tri4::Tri4], _: &mut f32| {
                for b in bs {
                    tests += b.lanes as u64;
                    for i in b.first..b.first + b.lanes {
                        shapes::intersect_all(&self.prims[i as usize], i, ray, &wt, t_max, out);
                    }
                }
                false
            };
            while w.step::<SINGLE_NEXT_ONLY, TUNE8>(&self.wide8, blocks, &mut leaf) {}
        }
        stats.nodes_visited += w.visited;
        stats.prim_tests += tests;
    }

    /// [`Bvh::closest_hits_width`] on the 8-wide tree: `W` walks interleaved round robin,
    /// one node or leaf per turn, exactly as in `bvh_stream.rs`.
    #[target_feature(enable = "avx2,bmi1,popcnt")]
    pub(super) fn closest_hits8<const W: usize, const NEXT_ONLY: bool, const TUNE: u32>(
        &self,
        rays: &[Ray],
        t_max: f32,
        stats: &mut TraversalStats,
        out: &mut Vec<Option<Hit>>,
    ) {
        out.clear();
        out.resize(rays.len(), None);
        let idle = Closest::new(&Ray::new(glam::Vec3::ZERO, glam::Vec3::X), 0.0);
        let mut slots: [Slot8; W] = std::array::from_fn(|_| Slot8 { walk: Walk8::idle(), closest: idle, ray: usize::MAX });
        let blocks = &self.wide.blocks[..];
        let mut next = 0usize;
        // Give a slot the next ray that has something to search; rays that have not are
        // finished on the spot, as `closest_hit` finishes them. False when none is left.
        let refill = |s: &mut Slot8, next: &mut usize, stats: &mut TraversalStats, out: &mut [Option<Hit>]| -> bool {
            while let Some(ray) = rays.get(*next) {
                let i = *next;
                *next += 1;
                s.closest = Closest::new(ray, t_max);
                s.ray = i;
                if s.walk.start(&self.wide8, ray, t_max) {
                    return true;
                }
                out[i] = None;
                stats.nodes_visited += s.walk.visited;
            }
            false
        };
        let mut live = [false; W];
        for (l, s) in live.iter_mut().zip(slots.iter_mut()) {
            *l = refill(s, &mut next, stats, out);
        }
        let mut active = live.iter().filter(|&&l| l).count();
        while active > 0 {
            for (k, s) in slots.iter_mut().enumerate() {
                if !live[k] {
                    continue;
                }
                let ray = &rays[s.ray];
                let c = &mut s.closest;
                let mut leaf = |b: &[_], t_cur: &mut f32| {
                    c.leaf::<TUNE>(self, b, ray, t_max, t_cur);
                    false
                };
                if s.walk.step::<NEXT_ONLY, TUNE>(&self.wide8, blocks, &mut leaf) {
                    continue;
                }
                stats.nodes_visited += s.walk.visited;
                out[s.ray] = s.closest.finish::<TUNE>(self, ray, stats);
                if !refill(s, &mut next, stats, out) {
                    live[k] = false;
                    active -= 1;
                }
            }
        }
    }
}

/// One ray in flight: its 8-wide walk, closest-hit state and index in the batch.
struct Slot8 {
    walk: Walk8,
    closest: Closest,
    ray: usize,
}
