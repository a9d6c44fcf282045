//! Bounding volume hierarchy over the scene's primitives, and its ray queries.
//!
//! Built as a binary SAH tree (`bvh_build`), flattened depth first into 32-byte
//! [`LinearBvhNode`]s as in pbrt-v4 (§7.3); the queries run on the same tree collapsed to
//! 4-wide nodes with SIMD box tests and leaves of
//! [`Tri4`] blocks ([`super::bvh4`]): 4x fewer node visits per ray and
//! 1.1–1.3x the binary traversal's throughput (docs/bvh.md).
//! On CPUs with AVX2 the queries run instead on an 8-wide tree collapsed from the same
//! binary tree, over the same blocks ([`super::bvh8`], chosen once per BVH by
//! [`WidePath`]; the 4-wide SSE tree is the portable fallback). Its nodes, leaf
//! blocks and primitives live on 2 MiB pages (`huge_pages`), and
//! [`Bvh::closest_hits`] traces a batch with several rays' traversals interleaved, which
//! hides most cache misses of incoherent rays (`bvh_stream.rs`). Primitives are
//! reordered into leaf order and owned by the BVH.
//!
//! Queries never allocate. Closest-hit traversal only tracks `(t, primitive)`, breaking
//! ties in `t` towards the lower *scene* index (the primitive's position in the list given
//! to [`Bvh::build`], [`Bvh::scene_index`]), so the winner depends neither on the traversal
//! order nor on the tree (its leaf order): any build gives the same hits (docs/bvh.md).
//! The full [`Hit`] is built once, for the winner, by the same code a brute-force loop
//! over [`shapes::intersect_with`] runs, so both agree to the bit.
//!
//! With the `bvh-experiments` feature, `bvh_experiments.rs` adds entry points for
//! `benches/bvh_layouts.rs`: the binary traversal, the traversal refinements of
//! [`tuning`] one by one, the other prefetch policy, other stream widths, small pages.
pub use super::bvh_build::{BuildOptions, Collapse8};
use super::bvh_build::{BuildPrim, build_nodes};
use super::bvh4::Bvh4;
use super::bvh4_build::collapse;
use super::bvh8::Bvh8;
use super::huge_pages::PageBuf;
use super::shapes::{self, is_degenerate_shape};
use super::tri4::{Tri4, Tri4Ray};
use super::triangle::{TriangleHit, WatertightRay};
use super::{Aabb, Hit, Primitive, Ray};
pub use collapse_sah::CollapseCosts;
use glam::Vec3;

/// Traversal stack depth. The builder bounds the tree depth below this (see `bvh_build`).
pub const STACK_SIZE: usize = 64;

/// Finished rays whose triangle [`Hit`] the 8-wide stream builds together with
/// [`tuning::DEFER_HIT`].
pub const DEFER_BATCH: usize = 16;

/// Traversal refinements of [`Bvh::closest_hit_tuned`], as bits (`bvh_tuning.rs`).
#[path = "bvh_tuning.rs"]
pub mod tuning;

/// Which wide tree the queries traverse, chosen once per BVH when it is built.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum WidePath {
    /// The 4-wide tree with SSE box and triangle tests (x86_64 baseline; any CPU).
    #[default]
    Sse4,
    /// The 8-wide tree with AVX2 box tests ([`super::bvh8`]); only on CPUs with AVX2 (and
    /// POPCNT, BMI1).
    Avx2x8,
}

impl WidePath {
    /// Whether this CPU can run `self`.
    pub fn supported(self) -> bool {
        match self {
            WidePath::Sse4 => true,
            #[cfg(target_arch = "x86_64")]
            // `popcnt` and `bmi1` (`tzcnt`) come with AVX2 on every Intel and AMD core, but
            // are separate CPUID bits: the traversal counts and scans hit masks with them.
            WidePath::Avx2x8 => {
                std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("bmi1") && std::arch::is_x86_feature_detected!("popcnt")
            }
            #[cfg(not(target_arch = "x86_64"))]
            WidePath::Avx2x8 => false,
        }
    }

    /// The fastest path this CPU supports, unless the environment variable `PHOTONLAB_BVH`
    /// is `sse4` (to measure or test the fallback in a whole run).
    pub fn detect() -> WidePath {
        let forced_sse = std::env::var("PHOTONLAB_BVH").is_ok_and(|v| v.eq_ignore_ascii_case("sse4"));
        if !forced_sse && WidePath::Avx2x8.supported() { WidePath::Avx2x8 } else { WidePath::Sse4 }
    }
}

/// Counters of one or more queries, for the run report.
#[derive(Default, Clone, Copy, Debug)]
pub struct TraversalStats {
    pub nodes_visited: u64,
    pub prim_tests: u64,
}

/// A BVH node in the depth-first array (pbrt-v4 `LinearBVHNode`): bounds, and either the
/// first primitive of a leaf or the index of the second child of an interior node.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct LinearBvhNode {
    pub min: Vec3,
    /// Leaf: index of its first primitive. Interior: index of the second child.
    pub offset: u32,
    pub max: Vec3,
    /// Number of primitives; 0 marks an interior node.
    pub n_prims: u16,
    /// Split axis of an interior node (0, 1, 2).
    pub axis: u8,
    _pad: u8,
}

const _: () = assert!(std::mem::size_of::<LinearBvhNode>() == 32);

impl LinearBvhNode {
    pub fn new(b: &Aabb, offset: u32, n_prims: u16, axis: u8) -> LinearBvhNode {
        LinearBvhNode { min: b.min, offset, max: b.max, n_prims, axis, _pad: 0 }
    }
    pub fn bounds(&self) -> Aabb {
        Aabb { min: self.min, max: self.max }
    }
}

#[derive(Clone, Debug, Default)]
pub struct Bvh {
    /// The binary tree the wide trees were collapsed from: kept only for the tests and the
    /// `bvh-experiments` feature (the queries never read it).
    #[cfg(any(test, feature = "bvh-experiments"))]
    nodes: Vec<LinearBvhNode>,
    /// Bounds of everything that can be hit.
    bounds: Aabb,
    wide: Bvh4,
    /// The 8-wide tree over `wide`'s blocks, traversed when `path` is [`WidePath::Avx2x8`].
    wide8: Bvh8,
    path: WidePath,
    /// Leaf order; then the primitives that can never be hit (degenerate), outside the tree.
    prims: PageBuf<Primitive>,
    /// Number of primitives in the tree (the first `in_tree` of `prims`).
    #[cfg(any(test, feature = "bvh-experiments"))]
    in_tree: usize,
    /// `scene[i]`: the index in the list given to [`Bvh::build`] of `prims[i]`; exact-`t`
    /// ties go to the lower one, whatever the leaf order. Read only on ties.
    scene: Vec<u32>,
    /// Depth of the binary tree.
    #[cfg(any(test, feature = "bvh-experiments"))]
    depth: usize,
}

impl Bvh {
    /// Builds the BVH (binned SAH, in parallel on the current rayon pool). Degenerate
    /// primitives (zero-area triangles, zero radius, NaN) are kept in [`Bvh::prims`], after
    /// all others, but are not in the tree: they are never hit.
    pub fn build(prims: Vec<Primitive>) -> Bvh {
        Bvh::build_with(prims, &BuildOptions::default())
    }

    /// [`Bvh::build`] with other build choices (bins, SAH constants, leaf size, the 8-wide
    /// collapse), to compare trees. Queries return the same hits on every tree, bit for bit
    /// (ties by scene index), up to [`Hit::prim`], which is in each tree's leaf order
    /// ([`Bvh::scene_index`] maps it back).
    pub fn build_with(prims: Vec<Primitive>, options: &BuildOptions) -> Bvh {
        let mut items: Vec<BuildPrim> = Vec::with_capacity(prims.len());
        let mut dead: Vec<u32> = Vec::new();
        for (i, p) in prims.iter().enumerate() {
            let b = shapes::bounds(&p.shape);
            if is_degenerate_shape(&p.shape) || b.is_empty() || !(b.min.is_finite() && b.max.is_finite()) {
                dead.push(i as u32);
            } else {
                items.push(BuildPrim { bounds: b, centroid: b.centroid(), index: i as u32 });
            }
        }
        let (nodes, depth) = build_nodes(&mut items, options);
        debug_assert!(depth <= STACK_SIZE);
        let scene: Vec<u32> = items.iter().map(|b| b.index).chain(dead).collect();
        let prims: Vec<Primitive> = scene.iter().map(|&i| prims[i as usize]).collect();
        let wide = collapse(&nodes, &prims, true);
        let wide8 = match &options.collapse8 {
            Collapse8::Sah(costs) => collapse_sah::collapse8_sah(&nodes, &wide.blocks, costs, true),
            #[cfg(feature = "bvh-experiments")]
            Collapse8::Greedy => collapse_greedy::collapse8(&nodes, &wide.blocks, true),
        };
        Bvh {
            bounds: nodes.first().map_or(Aabb::empty(), |n| n.bounds()),
            #[cfg(any(test, feature = "bvh-experiments"))]
            nodes,
            wide,
            wide8,
            path: WidePath::detect(),
            prims: PageBuf::new(&prims, true),
            #[cfg(any(test, feature = "bvh-experiments"))]
            in_tree: items.len(),
            scene,
            #[cfg(any(test, feature = "bvh-experiments"))]
            depth,
        }
    }

    /// This BVH with its queries on `path`, or on [`WidePath::Sse4`] when this CPU does not
    /// support `path`. Every path returns the same hits, bit for bit.
    pub fn with_path(mut self, path: WidePath) -> Bvh {
        self.path = if path.supported() { path } else { WidePath::Sse4 };
        self
    }

    /// The wide tree the queries traverse.
    pub fn path(&self) -> WidePath {
        self.path
    }

    /// The primitives in BVH order; [`Hit::prim`] indexes this.
    pub fn prims(&self) -> &[Primitive] {
        &self.prims
    }

    /// The index in the list given to [`Bvh::build`] of primitive `i` of [`Bvh::prims`]
    /// (BVH order), or `u32::MAX` past the end. Exact-`t` ties go to the lower one.
    pub fn scene_index(&self, i: u32) -> u32 {
        self.scene.get(i as usize).copied().unwrap_or(u32::MAX)
    }

    /// Whether primitive `a` wins an exact-`t` tie against primitive `b` (both BVH
    /// indices; `b` may be `u32::MAX`, no hit yet): the lower scene index wins, so the
    /// result does not depend on the tree's leaf order.
    #[inline(always)]
    pub(super) fn tie_wins(&self, a: u32, b: u32) -> bool {
        self.scene_index(a) < self.scene_index(b)
    }

    /// Heap bytes held: wide nodes, leaf blocks, primitives and scene indices (and the
    /// binary nodes where they are kept).
    pub fn memory_bytes(&self) -> usize {
        let bytes = self.prims.capacity_bytes() + self.scene.capacity() * size_of::<u32>() + self.wide.memory_bytes() + self.wide8.memory_bytes();
        #[cfg(any(test, feature = "bvh-experiments"))]
        return bytes + self.nodes.capacity() * size_of::<LinearBvhNode>();
        #[cfg(not(any(test, feature = "bvh-experiments")))]
        bytes
    }

    /// Bounds of everything that can be hit (empty for an empty scene).
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Calls `hit(prim, t, lane)` for every primitive of `blocks` hit in `(0, t_max)` with
    /// `t ≤ t_best`: triangles four at a time (`lane` = the scalar test's full result for
    /// that triangle), other shapes one by one (`lane` = `None`). Returns the number of
    /// primitives tested.
    #[inline(always)]
    pub(super) fn leaf_hits(
        &self,
        blocks: &[Tri4],
        ray: &Ray,
        r4: &Tri4Ray,
        t_max: f32,
        t_best: f32,
        mut hit: impl FnMut(u32, f32, Option<TriangleHit>),
    ) -> u64 {
        let mut tests = 0u64;
        for b in blocks {
            tests += b.lanes as u64;
            let h = b.intersect_bary(r4, t_max, t_best);
            let mut mask = h.mask;
            while mask != 0 {
                let l = mask.trailing_zeros();
                mask &= mask - 1;
                hit(b.first + l, h.t[l as usize], Some(h.lane(l as usize)));
            }
            let mut other = b.other_mask();
            while other != 0 {
                let i = b.first + other.trailing_zeros();
                other &= other - 1;
                if let Some(t) = shapes::hit_t(&self.prims[i as usize].shape, ray, &r4.wt, t_max)
                    && t <= t_best
                {
                    hit(i, t, None);
                }
            }
        }
        tests
    }

    /// The closest hit with `t ∈ (0, t_max)`. Among hits at the same distance, the one with
    /// the lowest scene index wins ([`Bvh::scene_index`]: as in a brute-force loop over the
    /// primitives in the order given to [`Bvh::build`]), whatever the tree.
    pub fn closest_hit(&self, ray: &Ray, t_max: f32, stats: &mut TraversalStats) -> Option<Hit> {
        #[cfg(target_arch = "x86_64")]
        if self.path == WidePath::Avx2x8 {
            // SAFETY: `path` is `Avx2x8` only when AVX2, BMI1 and POPCNT were detected (`with_path`, `detect`).
            return unsafe { self.closest_hit8::<{ avx2::SINGLE_NEXT_ONLY }, { avx2::TUNE8 }>(ray, t_max, stats) };
        }
        self.closest_hit4::<{ tuning::BEST }>(ray, t_max, stats)
    }

    /// [`Bvh::closest_hit`] on the 4-wide tree with the [`tuning`] bits `TUNE`.
    pub(super) fn closest_hit4<const TUNE: u32>(&self, ray: &Ray, t_max: f32, stats: &mut TraversalStats) -> Option<Hit> {
        let mut c = Closest::new(ray, t_max);
        stats.nodes_visited += self.wide.traverse::<true, TUNE>(ray, t_max, |blocks, t_cur| {
            c.leaf::<TUNE>(self, blocks, ray, t_max, t_cur);
            false
        });
        c.finish::<TUNE>(self, ray, stats)
    }

    /// Whether anything is hit with `t ∈ (0, t_max)` (occlusion); stops at the first hit.
    pub fn any_hit(&self, ray: &Ray, t_max: f32, stats: &mut TraversalStats) -> bool {
        #[cfg(target_arch = "x86_64")]
        if self.path == WidePath::Avx2x8 {
            // SAFETY: as in `closest_hit`.
            return unsafe { self.any_hit8(ray, t_max, stats) };
        }
        let r4 = Tri4Ray::new(WatertightRay::new(ray.o, ray.d));
        let mut found = false;
        let mut tests = 0u64;
        stats.nodes_visited += self.wide.traverse::<false, { tuning::BEST }>(ray, t_max, |blocks, _| {
            tests += self.leaf_hits(blocks, ray, &r4, t_max, t_max, |_, _, _| found = true);
            found
        });
        stats.prim_tests += tests;
        found
    }

    /// Every hit along the ray with `t ∈ (0, t_max)`, sorted by `t` (ties by scene index), for
    /// shadow photons and antiphotons. `out` is cleared first; reuse it across calls to
    /// avoid allocation. A sphere or cylinder crossed by the ray contributes both its
    /// entry and its exit.
    pub fn all_hits(&self, ray: &Ray, t_max: f32, stats: &mut TraversalStats, out: &mut Vec<Hit>) {
        out.clear();
        #[cfg(target_arch = "x86_64")]
        if self.path == WidePath::Avx2x8 {
            // SAFETY: as in `closest_hit`.
            unsafe { self.all_hits8(ray, t_max, stats, out) };
            self.sort_hits(out);
            return;
        }
        let wt = WatertightRay::new(ray.o, ray.d);
        let mut tests = 0u64;
        stats.nodes_visited += self.wide.traverse::<false, { tuning::BEST }>(ray, t_max, |blocks, _| {
            for b in blocks {
                tests += b.lanes as u64;
                for i in b.first..b.first + b.lanes {
                    shapes::intersect_all(&self.prims[i as usize], i, ray, &wt, t_max, out);
                }
            }
            false
        });
        stats.prim_tests += tests;
        self.sort_hits(out);
    }

    /// Sorts hits of this BVH by distance, ties by scene index (then by entry before exit
    /// of the same primitive: a stable sort keeps `intersect_all`'s order), so the order
    /// does not depend on the tree.
    pub fn sort_hits(&self, hits: &mut [Hit]) {
        hits.sort_by(|a, b| a.t.total_cmp(&b.t).then(self.scene_index(a.prim).cmp(&self.scene_index(b.prim))));
    }
}

/// Inspection of the trees, for the tests and `benches/bvh_layouts.rs`.
#[cfg(any(test, feature = "bvh-experiments"))]
impl Bvh {
    /// The binary SAH tree the wide trees were collapsed from.
    pub fn nodes(&self) -> &[LinearBvhNode] {
        &self.nodes
    }

    /// Nodes of the binary tree (see [`Bvh::nodes`]).
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Depth of the binary tree (1 for a single leaf, 0 when empty).
    pub fn depth(&self) -> usize {
        self.depth
    }

    /// The 4-wide tree (traversed on [`WidePath::Sse4`]); its blocks are the leaves of both.
    pub fn wide(&self) -> &Bvh4 {
        &self.wide
    }

    /// The 8-wide tree (traversed on [`WidePath::Avx2x8`]).
    pub fn wide8(&self) -> &Bvh8 {
        &self.wide8
    }

    /// Number of primitives that can be hit (the first ones of [`Bvh::prims`]).
    pub fn in_tree(&self) -> usize {
        self.in_tree
    }
}

#[path = "bvh_closest.rs"]
mod closest;
pub(super) use closest::Closest;

#[path = "bvh8_collapse_sah.rs"]
mod collapse_sah;

#[cfg(feature = "bvh-experiments")]
#[path = "bvh8_collapse_greedy.rs"]
mod collapse_greedy;

#[cfg(feature = "bvh-experiments")]
#[path = "bvh_experiments.rs"]
mod experiments;

#[path = "bvh_stream.rs"]
mod stream;
pub use stream::STREAM_WIDTH;

#[cfg(target_arch = "x86_64")]
#[path = "bvh_avx2.rs"]
mod avx2;

#[cfg(test)]
#[path = "bvh_test_scenes.rs"]
mod test_scenes;

#[cfg(test)]
#[path = "bvh_tests.rs"]
mod tests;

#[cfg(test)]
#[path = "bvh_build_options_tests.rs"]
mod build_options_tests;

#[cfg(all(test, feature = "bvh-experiments"))]
#[path = "bvh_tuning_tests.rs"]
mod tuning_tests;
