//! The ray queries on the 8-wide tree ([`crate::geometry::bvh8`]), for
//! [`WidePath::Avx2x8`](super::WidePath::Avx2x8): the same searches as the 4-wide ones in
//! `bvh.rs` and `bvh_stream.rs` — same leaf tests ([`Closest`], `Bvh::leaf_hits`), same tie
//! rule, same final [`Hit`] — with [`Walk8`] as the traversal. Every function here needs
//! AVX2; the public queries call them only after detecting it.
use super::super::bvh8::Walk8;
use super::{Bvh, Closest, DEFER_BATCH, TraversalStats, tuning};

use crate::geometry::tri4::{Tri4, Tri4Ray};
use crate::geometry::triangle::{TriangleHit, WatertightRay};
use crate::geometry::{Hit, Ray, shapes};

/// The [`tuning`] bits the public queries use on this path.
pub(super) const TUNE8: u32 = tuning::BEST;
/// The [`Walk8::step`] prefetch policy the public queries use: every entered child, for
/// single rays and in ray streams (next-only is no faster in streams and 0.8–0.9x for
/// single rays on the torus bench, docs/bvh.md).
pub(super) const SINGLE_NEXT_ONLY: bool = false;
pub(super) const STREAM_NEXT_ONLY: bool = false;

impl Bvh {
    /// [`Bvh::closest_hit`] on the 8-wide tree, with the prefetch policy `NEXT_ONLY` of
    /// [`Walk8::step`].
    #[inline]
    #[target_feature(enable = "avx2,bmi1,popcnt")]
    pub(super) fn closest_hit8<const NEXT_ONLY: bool, const TUNE: u32>(&self, ray: &Ray, t_max: f32, stats: &mut TraversalStats) -> Option<Hit> {
        let mut c = Closest::new(ray, t_max);
        let mut w = Walk8::idle();
        if w.start(&self.wide8, ray, t_max) {
            let blocks = &self.wide.blocks[..];
            let mut leaf = |b: &[_], t_cur: &mut f32| {
                c.leaf8::<TUNE>(self, b, ray, t_max, t_cur);
                false
            };
            while w.step::<NEXT_ONLY, TUNE>(&self.wide8, blocks, &mut leaf) {}
        }
        stats.nodes_visited += w.visited;
        c.finish::<TUNE>(self, ray, stats)
    }

    /// [`Bvh::any_hit`] on the 8-wide tree (visited near to far, which finds a blocker
    /// sooner than the unordered 4-wide walk; the answer is the same).
    #[inline]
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
    #[inline]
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

    /// `Bvh::interleaved` on the 8-wide tree: `W` walks interleaved round robin,
    /// one node or leaf per turn, exactly as in `bvh_stream.rs`.
    #[inline]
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
                if TUNE & tuning::PREFETCH_IO != 0 {
                    // The batch is read and written in order, a few rays apart: ask for the
                    // ray and output slot `RAY_AHEAD` rays on (the profile showed the ray
                    // loads and output stores missing; the hardware prefetcher competes
                    // with the traversal's own prefetches).
                    prefetch_ptr(rays.as_ptr().wrapping_add(i + RAY_AHEAD), size_of::<Ray>());
                    prefetch_ptr(out.as_ptr().wrapping_add(i + RAY_AHEAD), size_of::<Option<Hit>>());
                }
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
        let no_hit = TriangleHit { t: 0.0, b: [0.0; 3], front: false };
        let mut pending = [Pending { ray: 0, prim: 0, h: no_hit }; DEFER_BATCH];
        let mut n_pending = 0;
        while active > 0 {
            for (k, s) in slots.iter_mut().enumerate() {
                if !live[k] {
                    continue;
                }
                let ray = &rays[s.ray];
                let c = &mut s.closest;
                let mut leaf = |b: &[_], t_cur: &mut f32| {
                    c.leaf8::<TUNE>(self, b, ray, t_max, t_cur);
                    false
                };
                if s.walk.step::<NEXT_ONLY, TUNE>(&self.wide8, blocks, &mut leaf) {
                    continue;
                }
                stats.nodes_visited += s.walk.visited;
                match if TUNE & tuning::DEFER_HIT != 0 { s.closest.deferred::<TUNE>(stats) } else { None } {
                    Some((prim, h)) => {
                        pending[n_pending] = Pending { ray: s.ray, prim, h };
                        n_pending += 1;
                        if n_pending == DEFER_BATCH {
                            self.finish_pending(&pending, out);
                            n_pending = 0;
                        }
                    }
                    _ => out[s.ray] = s.closest.finish::<TUNE>(self, ray, stats),
                }
                if !refill(s, &mut next, stats, out) {
                    live[k] = false;
                    active -= 1;
                }
            }
        }
        self.finish_pending(&pending[..n_pending], out);
    }

    /// The [`Hit`]s of deferred triangle winners ([`tuning::DEFER_HIT`]): the same
    /// [`shapes::triangle_hit`] as [`Closest::finish`] runs, on the same kept lane result, so
    /// the same bits; done for several rays at once, long after their primitives were
    /// prefetched, and the loads of independent rays overlap.
    #[inline(always)]
    fn finish_pending(&self, pending: &[Pending], out: &mut [Option<Hit>]) {
        for p in pending {
            out[p.ray] = shapes::triangle_hit(&self.prims[p.prim as usize], p.prim, p.h);
        }
    }
}

impl Closest {
    /// [`Closest::leaf`] on the 8-wide path, or with [`tuning`]`::PAIR8` (the
    /// `bvh-experiments` feature) the leaf's blocks tested in pairs (`tri8.rs`).
    ///
    /// `inline(always)`, so it cannot carry `target_feature`: it is only called from the
    /// AVX2 traversal functions of this file, inlined into them. (An `#[inline]`
    /// `target_feature` version was left out of line by LLVM, one call per leaf.)
    #[inline(always)]
    fn leaf8<const TUNE: u32>(&mut self, bvh: &Bvh, blocks: &[Tri4], ray: &Ray, t_max: f32, t_cur: &mut f32) {
        #[cfg(feature = "bvh-experiments")]
        if TUNE & tuning::PAIR8 != 0 {
            return self.leaf_pairs::<TUNE>(bvh, blocks, ray, t_max, t_cur);
        }
        self.leaf::<TUNE>(bvh, blocks, ray, t_max, t_cur)
    }
}

/// How many rays ahead [`tuning::PREFETCH_IO`] asks for the input ray and output slot.
const RAY_AHEAD: usize = 16;

/// Prefetches the first and last byte of `len` bytes at `p` (any address: a prefetch never
/// faults, so `p` may lie past the end of its slice).
#[inline(always)]
fn prefetch_ptr<T>(p: *const T, len: usize) {
    use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
    let b = p.cast::<i8>();
    // SAFETY: SSE prefetch, part of the x86_64 baseline; it reads nothing architecturally.
    unsafe {
        _mm_prefetch::<_MM_HINT_T0>(b);
        _mm_prefetch::<_MM_HINT_T0>(b.wrapping_add(len - 1));
    }
}

/// A finished ray whose triangle [`Hit`] is still to be built ([`tuning::DEFER_HIT`]).
#[derive(Clone, Copy)]
struct Pending {
    ray: usize,
    prim: u32,
    h: TriangleHit,
}

/// One ray in flight: its 8-wide walk, closest-hit state and index in the batch.
struct Slot8 {
    walk: Walk8,
    closest: Closest,
    ray: usize,
}
