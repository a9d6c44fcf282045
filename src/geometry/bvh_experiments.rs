//! Entry points for `benches/bvh_layouts.rs` and the tests of the `bvh-experiments`
//! feature: the queries of [`Bvh`] with traversal choices other than the default ones, so
//! that each choice of docs/bvh.md can be measured against the default in the same run.
//! Every entry point returns the same hits as [`Bvh::closest_hit`], bit for bit.
//!
//! (Included from `bvh.rs` as `bvh::experiments`; built only with the feature.)
#[cfg(target_arch = "x86_64")]
use super::avx2;
use super::{Bvh, STREAM_WIDTH, TraversalStats, WidePath};
use crate::geometry::bvh_binary::BinaryBvh;
use crate::geometry::bvh4::Bvh4;
use crate::geometry::bvh8::Bvh8;
use crate::geometry::huge_pages::PageBuf;
use crate::geometry::{Hit, Ray};

impl Bvh {
    /// The binary traversal of the tree ([`BinaryBvh`]), to measure the wide trees
    /// against and cross-check them. Builds its own compact triangle copy (allocates).
    pub fn binary_reference(&self) -> BinaryBvh<'_> {
        BinaryBvh::new(&self.nodes, &self.prims[..self.in_tree], &self.scene[..self.in_tree])
    }

    /// A copy of this BVH whose arrays are on ordinary (4 KiB) pages, to measure what huge
    /// pages gain (`huge_pages`); queries give the same results.
    pub fn on_small_pages(&self) -> Bvh {
        let wide = Bvh4 { nodes: PageBuf::new(&self.wide.nodes, false), blocks: PageBuf::new(&self.wide.blocks, false), root: self.wide.root };
        let wide8 = Bvh8::new(&self.wide8.nodes, self.wide8.root, false);
        Bvh {
            nodes: self.nodes.clone(),
            bounds: self.bounds,
            wide,
            wide8,
            path: self.path,
            prims: PageBuf::new(&self.prims, false),
            in_tree: self.in_tree,
            scene: self.scene.clone(),
            depth: self.depth,
        }
    }

    /// [`Bvh::closest_hits`] with `W` rays in flight instead of [`STREAM_WIDTH`].
    pub fn closest_hits_width<const W: usize>(&self, rays: &[Ray], t_max: f32, stats: &mut TraversalStats, out: &mut Vec<Option<Hit>>) {
        self.interleaved::<W>(rays, t_max, stats, out);
    }

    /// [`Bvh::closest_hit`] on the 4-wide tree with the [`super::tuning`] bits `TUNE`.
    pub fn closest_hit_tuned<const TUNE: u32>(&self, ray: &Ray, t_max: f32, stats: &mut TraversalStats) -> Option<Hit> {
        self.closest_hit4::<TUNE>(ray, t_max, stats)
    }

    /// [`Bvh::closest_hit`] and [`Bvh::closest_hits`] on the 8-wide tree with the other
    /// prefetch policy than the one they use (see `bvh8::Walk8::step`); the 4-wide queries
    /// on [`WidePath::Sse4`].
    pub fn closest_hits_other_prefetch(&self, rays: &[Ray], t_max: f32, stats: &mut TraversalStats, out: &mut Vec<Option<Hit>>, stream: bool) {
        #[cfg(target_arch = "x86_64")]
        if self.path == WidePath::Avx2x8 {
            out.clear();
            if stream {
                // SAFETY: `path` is `Avx2x8` only when AVX2, BMI1 and POPCNT were detected.
                unsafe { self.closest_hits8::<STREAM_WIDTH, { !avx2::STREAM_NEXT_ONLY }, { avx2::TUNE8 }>(rays, t_max, stats, out) };
            } else {
                // SAFETY: as above.
                out.extend(rays.iter().map(|r| unsafe { self.closest_hit8::<{ !avx2::SINGLE_NEXT_ONLY }, { avx2::TUNE8 }>(r, t_max, stats) }));
            }
            return;
        }
        if stream {
            self.closest_hits(rays, t_max, stats, out);
        } else {
            out.clear();
            out.extend(rays.iter().map(|r| self.closest_hit(r, t_max, stats)));
        }
    }

    /// [`Bvh::closest_hit`] per ray (`stream` false) or [`Bvh::closest_hits`] (`stream`
    /// true) with the [`super::tuning`] bits `TUNE` instead of [`super::tuning::BEST`]: on
    /// [`WidePath::Avx2x8`] the 8-wide queries; on [`WidePath::Sse4`] the 4-wide single-ray
    /// query with `TUNE`, or the 4-wide stream.
    pub fn closest_hits_tuned<const TUNE: u32>(&self, rays: &[Ray], t_max: f32, stats: &mut TraversalStats, out: &mut Vec<Option<Hit>>, stream: bool) {
        #[cfg(target_arch = "x86_64")]
        if self.path == WidePath::Avx2x8 {
            out.clear();
            if stream {
                // SAFETY: `path` is `Avx2x8` only when AVX2, BMI1 and POPCNT were detected.
                unsafe { self.closest_hits8::<STREAM_WIDTH, { avx2::STREAM_NEXT_ONLY }, TUNE>(rays, t_max, stats, out) };
            } else {
                // SAFETY: as above.
                out.extend(rays.iter().map(|r| unsafe { self.closest_hit8::<{ avx2::SINGLE_NEXT_ONLY }, TUNE>(r, t_max, stats) }));
            }
            return;
        }
        if stream {
            self.closest_hits(rays, t_max, stats, out);
        } else {
            out.clear();
            out.extend(rays.iter().map(|r| self.closest_hit4::<TUNE>(r, t_max, stats)));
        }
    }
}
