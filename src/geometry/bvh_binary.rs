//! The binary-tree traversal the BVH used before the 4-wide layout ([`super::bvh4`]), kept
//! as a reference: benchmarks measure the wide tree against it in the same run, and tests
//! check both find the same hits.
//!
//! pbrt-v4 layout (§7.3): 32-byte nodes flattened depth first, the first child right after
//! its parent, the second at a stored offset; ordered traversal (near child first, by the
//! ray direction's sign on the split axis) with a fixed-size stack. Triangles are read from
//! a compact 40-byte copy ([`PackedPrim`]) rather than the 68-byte [`Primitive`] enum.
use super::aabb::RayInv;
use super::bvh::{LinearBvhNode, STACK_SIZE, TraversalStats};
use super::shapes;
use super::triangle::{WatertightRay, intersect_triangle};
use super::{Primitive, Ray, Shape};
use glam::Vec3;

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

/// A binary traversal over a [`super::Bvh`]'s nodes and (in-tree) primitives.
pub struct BinaryBvh<'a> {
    nodes: &'a [LinearBvhNode],
    prims: &'a [Primitive],
    /// Scene index of each primitive: exact-`t` ties go to the lower one, as in
    /// [`super::Bvh::closest_hit`].
    scene: &'a [u32],
    packed: Vec<PackedPrim>,
}

impl<'a> BinaryBvh<'a> {
    /// `scene[i]` is primitive `i`'s index in the scene (the tie-break key).
    pub fn new(nodes: &'a [LinearBvhNode], prims: &'a [Primitive], scene: &'a [u32]) -> BinaryBvh<'a> {
        assert_eq!(prims.len(), scene.len(), "one scene index per primitive");
        let packed = prims
            .iter()
            .map(|p| match p.shape {
                Shape::Triangle { p, two_sided, .. } => PackedPrim { p, kind: if two_sided { TWO_SIDED_TRIANGLE } else { ONE_SIDED_TRIANGLE } },
                _ => PackedPrim { p: [Vec3::ZERO; 3], kind: OTHER_SHAPE },
            })
            .collect();
        BinaryBvh { nodes, prims, scene, packed }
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

    /// Distance and index of the closest hit with `t ∈ (0, t_max)`; among hits at the same
    /// distance, the lowest scene index (so the same winner as the wide trees, on any tree).
    pub fn closest_hit(&self, ray: &Ray, t_max: f32, stats: &mut TraversalStats) -> Option<(f32, u32)> {
        if self.nodes.is_empty() || !(t_max > 0.0) {
            return None;
        }
        let wt = WatertightRay::new(ray.o, ray.d);
        let ri = RayInv::new(ray.o, ray.d);
        let (mut best, mut t_cur) = (u32::MAX, t_max);
        let mut stack = [0u32; STACK_SIZE];
        let (mut sp, mut idx) = (0usize, 0usize);
        let (mut visited, mut tests) = (0u64, 0u64);
        loop {
            let node = &self.nodes[idx];
            visited += 1;
            if node.bounds().intersect_p(&ri, t_cur) {
                if node.n_prims > 0 {
                    let first = node.offset as usize;
                    tests += node.n_prims as u64;
                    for i in first..first + node.n_prims as usize {
                        // `t ≤ t_cur` (an exact tie is a candidate), and below `t_max`.
                        let bound = if best == u32::MAX { t_cur } else { t_cur.next_up() };
                        if let Some(t) = self.prim_t(i, ray, &wt, bound)
                            && (t < t_cur || self.scene[i] < self.scene[best as usize])
                        {
                            t_cur = t;
                            best = i as u32;
                        }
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
        stats.prim_tests += tests;
        (best != u32::MAX).then_some((t_cur, best))
    }
}

/// Ask for the far child's cache line while the near subtree is traversed.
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
