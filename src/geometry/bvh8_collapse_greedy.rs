//! The greedy collapse of the binary SAH tree into the 8-wide tree of
//! [`crate::geometry::bvh8`], the simple alternative `Bvh::build`'s SAH-optimal collapse
//! (`bvh8_collapse_sah.rs`) is measured against; built only with the `bvh-experiments`
//! feature (`Collapse8::Greedy`), for `benches/bvh_layouts.rs`.
//!
//! As for the 4-wide tree (`bvh4_build`), each wide node takes a binary node's two children
//! and keeps opening the interior child of largest surface area until it has eight
//! children or only leaves (Wald et al. 2014 build Embree's BVH8 this way from binary SAH
//! splits). It stops opening when only leaves are left, which leaves 38% of the torus
//! tree's slots empty (docs/bvh.md).
//!
//! (Included from `bvh.rs` as `bvh::collapse_greedy`.)
use super::collapse_sah::{first_block, leaf_chunks};
use crate::geometry::bvh::LinearBvhNode;
use crate::geometry::bvh8::{Bvh8, Bvh8Node, ChildRef, REF_EMPTY, interior_ref};
use crate::geometry::tri4::Tri4;

/// Children per wide node.
const WIDTH: usize = 8;

/// Collapses `bin` (depth-first binary nodes with absolute second-child offsets, leaves
/// indexing the primitives) into an 8-wide tree over `blocks` (the primitives of every
/// binary leaf packed four to a block, as `bvh4_build::collapse` packs them).
pub fn collapse8(bin: &[LinearBvhNode], blocks: &[Tri4], huge: bool) -> Bvh8 {
    let mut nodes = Vec::with_capacity(bin.len() / 7 + 1);
    let root = if bin.is_empty() { REF_EMPTY } else { child_ref(bin, 0, blocks, &mut nodes) };
    Bvh8::new(&nodes, root, huge)
}

/// The reference for binary node `i`: a new wide node, or a leaf's blocks.
fn child_ref(bin: &[LinearBvhNode], i: usize, blocks: &[Tri4], nodes: &mut Vec<Bvh8Node>) -> ChildRef {
    let n = &bin[i];
    if n.n_prims > 0 {
        let first = first_block(blocks, n.offset);
        return leaf_chunks(n, first, (n.n_prims as u32).div_ceil(4), nodes);
    }
    let kids = crate::geometry::bvh4_build::collapse_children(bin, i, WIDTH);
    let me = nodes.len();
    nodes.push(Bvh8Node::empty());
    for (slot, &k) in kids.iter().enumerate() {
        let r = child_ref(bin, k, blocks, nodes);
        nodes[me].set_child(slot, &bin[k].bounds(), r);
    }
    interior_ref(me as u32)
}
