//! Closest hits of many rays at once, their traversals interleaved in one thread.
//!
//! Why: an incoherent ray's traversal is a chain of dependent loads — a node's box test
//! decides which node or leaf block to load next — and on a 100k-triangle mesh most of
//! those loads miss the L2 cache (docs/bvh.md: ~60% of the single-ray time sits on the first
//! load from a node or block). One ray cannot go on while it waits; another ray can. So
//! [`Bvh::closest_hits`] keeps [`STREAM_WIDTH`] rays in flight and advances them round
//! robin, one node or leaf per turn: each step prefetches what its ray visits next, and by
//! the time the ray's turn comes again the data is in cache. This is the interleaving of
//! independent pointer chases ("asynchronous memory access chaining", Kocberber et al.,
//! VLDB 2015) applied to ray traversal; the rays, their order and each ray's traversal are
//! unchanged, so every result (and every counter) is bit for bit that of
//! [`Bvh::closest_hit`].
use super::super::bvh4::Walk;
use super::{Bvh, Closest, TraversalStats, tuning};
use crate::geometry::{Hit, Ray};

/// Rays in flight per thread. Enough to cover a DRAM miss (~100 ns) with the other rays'
/// steps (~20–40 ns each), few enough that their stack tops stay in L1.
pub const STREAM_WIDTH: usize = 8;

/// One ray in flight: its traversal and closest-hit state, and its index in the batch.
struct Slot {
    walk: Walk,
    closest: Closest,
    ray: usize,
}

impl Bvh {
    /// [`Bvh::closest_hit`] of every ray, `out[i]` for `rays[i]`, with [`STREAM_WIDTH`]
    /// traversals interleaved (see the module doc): the same hits, faster for incoherent
    /// rays. `out` is cleared first; reuse it across calls to avoid allocation. Sequential:
    /// callers split large batches over the rayon pool themselves (e.g. `par_chunks`).
    pub fn closest_hits(&self, rays: &[Ray], t_max: f32, stats: &mut TraversalStats, out: &mut Vec<Option<Hit>>) {
        self.interleaved::<STREAM_WIDTH>(rays, t_max, stats, out);
    }

    /// [`Bvh::closest_hits`] with `W` rays in flight; the same results for every `W ≥ 1`.
    /// On [`super::WidePath::Avx2x8`] the walks are the 8-wide ones (`bvh_avx2.rs`).
    pub(super) fn interleaved<const W: usize>(&self, rays: &[Ray], t_max: f32, stats: &mut TraversalStats, out: &mut Vec<Option<Hit>>) {
        #[cfg(target_arch = "x86_64")]
        if self.path == super::WidePath::Avx2x8 {
            // SAFETY: `path` is `Avx2x8` only when AVX2, BMI1 and POPCNT were detected.
            return unsafe { self.closest_hits8::<W, { super::avx2::STREAM_NEXT_ONLY }, { super::avx2::TUNE8 }>(rays, t_max, stats, out) };
        }
        const TUNE: u32 = tuning::BEST;
        out.clear();
        out.resize(rays.len(), None);
        let idle = Closest::new(&Ray::new(glam::Vec3::ZERO, glam::Vec3::X), 0.0);
        let mut slots: [Slot; W] = std::array::from_fn(|_| Slot { walk: Walk::idle(), closest: idle, ray: usize::MAX });
        let mut next = 0usize;
        // Give a slot the next ray that has something to search; rays that have not
        // (t_max ≤ 0) are finished on the spot, as `closest_hit` finishes them. False when
        // the batch is exhausted.
        let refill = |s: &mut Slot, next: &mut usize, stats: &mut TraversalStats, out: &mut [Option<Hit>]| -> bool {
            while let Some(ray) = rays.get(*next) {
                let i = *next;
                *next += 1;
                s.closest = Closest::new(ray, t_max);
                s.ray = i;
                if s.walk.start(&self.wide, ray, t_max) {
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
                let (walk, closest) = (&mut s.walk, &mut s.closest);
                let more = walk.step::<true, TUNE>(&self.wide, &mut |blocks, t_cur| {
                    closest.leaf::<TUNE>(self, blocks, ray, t_max, t_cur);
                    false
                });
                if more {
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
