//! Bounding volume hierarchy over the scene's primitives, and its ray queries.
//!
//! Layout follows pbrt-v4 (§7.3): nodes are flattened depth first into 32-byte
//! [`LinearBvhNode`]s, the first child right after its parent, the second at a stored
//! offset; primitives are reordered into leaf order and owned by the BVH. Beside the
//! [`Primitive`]s the BVH keeps a compact copy of the triangle vertices ([`PackedPrim`]) so
//! the hot loop reads 40 contiguous bytes per candidate instead of the 68-byte enum.
//!
//! Traversal is ordered (near child first, by the ray direction's sign on the node's split
//! axis) with a fixed-size stack array, so queries never allocate. Closest-hit traversal
//! only tracks `(t, primitive)`; the full [`Hit`] is built once, for the winner, by the same
//! code a brute-force loop over [`shapes::intersect`] runs, so both agree to the bit.
use super::aabb::RayInv;
use super::bvh_build::{BuildPrim, build_nodes};
use super::shapes::{self, is_degenerate_shape};
use super::triangle::{WatertightRay, intersect_triangle};
use super::{Aabb, Hit, Primitive, Ray, Shape};
use glam::Vec3;

/// Traversal stack depth. The builder bounds the tree depth below this (see `bvh_build`).
pub const STACK_SIZE: usize = 64;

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

/// What the hot loop needs of a primitive: triangle vertices, or a note to look at the
/// full [`Primitive`].
#[derive(Clone, Copy, Debug)]
pub struct PackedPrim {
    pub p: [Vec3; 3],
    pub kind: u32,
}

const ONE_SIDED_TRIANGLE: u32 = 0;
const TWO_SIDED_TRIANGLE: u32 = 1;
const OTHER_SHAPE: u32 = 2;

#[derive(Clone, Debug, Default)]
pub struct Bvh {
    nodes: Vec<LinearBvhNode>,
    /// Leaf order; then the primitives that can never be hit (degenerate), outside the tree.
    prims: Vec<Primitive>,
    packed: Vec<PackedPrim>,
    depth: usize,
}

impl Bvh {
    /// Builds the BVH (binned SAH, in parallel on the current rayon pool). Degenerate
    /// primitives (zero-area triangles, zero radius, NaN) are kept in [`Bvh::prims`], after
    /// all others, but are not in the tree: they are never hit.
    pub fn build(prims: Vec<Primitive>) -> Bvh {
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
        let (nodes, depth) = build_nodes(&mut items);
        debug_assert!(depth <= STACK_SIZE);
        let order = items.iter().map(|b| b.index).chain(dead);
        let prims: Vec<Primitive> = order.map(|i| prims[i as usize]).collect();
        let packed = prims[..items.len()]
            .iter()
            .map(|p| match p.shape {
                Shape::Triangle { p, two_sided, .. } => PackedPrim { p, kind: if two_sided { TWO_SIDED_TRIANGLE } else { ONE_SIDED_TRIANGLE } },
                _ => PackedPrim { p: [Vec3::ZERO; 3], kind: OTHER_SHAPE },
            })
            .collect();
        Bvh { nodes, prims, packed, depth }
    }

    /// The primitives in BVH order; [`Hit::prim`] indexes this.
    pub fn prims(&self) -> &[Primitive] {
        &self.prims
    }

    pub fn nodes(&self) -> &[LinearBvhNode] {
        &self.nodes
    }

    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Depth of the tree (1 for a single leaf, 0 when empty).
    pub fn depth(&self) -> usize {
        self.depth
    }

    /// Heap bytes held: nodes, primitives and the packed hot-loop copy.
    pub fn memory_bytes(&self) -> usize {
        self.nodes.capacity() * std::mem::size_of::<LinearBvhNode>()
            + self.prims.capacity() * std::mem::size_of::<Primitive>()
            + self.packed.capacity() * std::mem::size_of::<PackedPrim>()
    }

    /// Bounds of everything that can be hit (empty for an empty scene).
    pub fn bounds(&self) -> Aabb {
        self.nodes.first().map_or(Aabb::empty(), |n| n.bounds())
    }

    /// Distance to primitive `i` if it is hit in (0, t_max).
    #[inline(always)]
    fn prim_t(&self, i: usize, ray: &Ray, wt: &WatertightRay, t_max: f32) -> Option<f32> {
        let pk = &self.packed[i];
        match pk.kind {
            ONE_SIDED_TRIANGLE => intersect_triangle(&pk.p, false, wt, t_max).map(|h| h.t),
            TWO_SIDED_TRIANGLE => intersect_triangle(&pk.p, true, wt, t_max).map(|h| h.t),
            _ => shapes::hit_t(&self.prims[i].shape, ray, wt, t_max),
        }
    }

    /// Ordered depth-first traversal. `leaf(first, count, t_max)` tests a leaf's primitives,
    /// may shrink `t_max`, and returns true to stop.
    #[inline(always)]
    fn traverse(&self, ray: &Ray, mut t_max: f32, stats: &mut TraversalStats, mut leaf: impl FnMut(usize, usize, &mut f32) -> bool) {
        if self.nodes.is_empty() || !(t_max > 0.0) {
            return;
        }
        let ri = RayInv::new(ray.o, ray.d);
        let mut stack = [0u32; STACK_SIZE];
        let mut sp = 0usize;
        let mut idx = 0usize;
        let mut visited = 0u64;
        loop {
            let node = &self.nodes[idx];
            visited += 1;
            if node.bounds().intersect_p(&ri, t_max) {
                if node.n_prims > 0 {
                    if leaf(node.offset as usize, node.n_prims as usize, &mut t_max) {
                        break;
                    }
                } else {
                    let (near, far) = if ri.neg[node.axis as usize] { (node.offset as usize, idx + 1) } else { (idx + 1, node.offset as usize) };
                    stack[sp] = far as u32;
                    sp += 1;
                    prefetch(&self.nodes[far]);
                    idx = near;
                    continue;
                }
            }
            if sp == 0 {
                break;
            }
            sp -= 1;
            idx = stack[sp] as usize;
        }
        stats.nodes_visited += visited;
    }

    /// The closest hit with `t ∈ (0, t_max)`.
    pub fn closest_hit(&self, ray: &Ray, t_max: f32, stats: &mut TraversalStats) -> Option<Hit> {
        let wt = WatertightRay::new(ray.o, ray.d);
        let mut best = u32::MAX;
        let mut t_best = t_max;
        let mut tests = 0u64;
        self.traverse(ray, t_max, stats, |first, n, t_cur| {
            tests += n as u64;
            for i in first..first + n {
                if let Some(t) = self.prim_t(i, ray, &wt, *t_cur) {
                    *t_cur = t;
                    t_best = t;
                    best = i as u32;
                }
            }
            false
        });
        stats.prim_tests += tests;
        if best == u32::MAX {
            return None;
        }
        // Same arithmetic as the hot loop, so the same root is found below next_up(t).
        shapes::intersect_with(&self.prims[best as usize], best, ray, &wt, t_best.next_up())
    }

    /// Whether anything is hit with `t ∈ (0, t_max)` (occlusion); stops at the first hit.
    pub fn any_hit(&self, ray: &Ray, t_max: f32, stats: &mut TraversalStats) -> bool {
        let wt = WatertightRay::new(ray.o, ray.d);
        let mut found = false;
        let mut tests = 0u64;
        self.traverse(ray, t_max, stats, |first, n, t_cur| {
            for i in first..first + n {
                tests += 1;
                if self.prim_t(i, ray, &wt, *t_cur).is_some() {
                    found = true;
                    return true;
                }
            }
            false
        });
        stats.prim_tests += tests;
        found
    }

    /// Every hit along the ray with `t ∈ (0, t_max)`, sorted by `t` (ties by primitive), for
    /// shadow photons and antiphotons. `out` is cleared first; reuse it across calls to
    /// avoid allocation. A sphere or cylinder crossed by the ray contributes both its
    /// entry and its exit.
    pub fn all_hits(&self, ray: &Ray, t_max: f32, stats: &mut TraversalStats, out: &mut Vec<Hit>) {
        out.clear();
        let wt = WatertightRay::new(ray.o, ray.d);
        let mut tests = 0u64;
        self.traverse(ray, t_max, stats, |first, n, t_cur| {
            tests += n as u64;
            for i in first..first + n {
                shapes::intersect_all(&self.prims[i], i as u32, ray, &wt, *t_cur, out);
            }
            false
        });
        stats.prim_tests += tests;
        sort_hits(out);
    }
}

/// Ask for the far child's cache line while the near subtree is traversed: incoherent
/// rays are bound by node-fetch latency once the tree outgrows L2.
#[inline(always)]
fn prefetch<T>(x: &T) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        // SAFETY: SSE is part of the x86_64 baseline, and a prefetch never faults or reads
        // memory architecturally; the pointer comes from a live reference anyway.
        unsafe { _mm_prefetch::<_MM_HINT_T0>((x as *const T).cast::<i8>()) };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = x;
}

/// Sort by distance, ties by primitive index, so results are deterministic.
pub fn sort_hits(hits: &mut [Hit]) {
    hits.sort_unstable_by(|a, b| a.t.total_cmp(&b.t).then(a.prim.cmp(&b.prim)));
}

#[cfg(test)]
#[path = "bvh_tests.rs"]
mod tests;
