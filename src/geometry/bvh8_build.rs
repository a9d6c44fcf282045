//! Collapsing the binary SAH tree into the 8-wide tree of [`super::bvh8`].
//!
//! As for the 4-wide tree (`bvh4_build`), each wide node takes a binary node's two children
//! and keeps opening the interior child of largest surface area until it has eight
//! children or only leaves (Wald et al. 2014 build Embree's BVH8 this way from binary SAH
//! splits). Leaves are not repacked: a binary leaf's primitives are already in the 4-wide
//! tree's [`Tri4`] blocks (in leaf order, sorted by first primitive), and the 8-wide leaf
//! references those same blocks, so both trees share one block array.
//!
//! Since session 6 `Bvh::build` collapses by SAH-optimal dynamic programming instead
//! (`bvh8_collapse_sah.rs`); this greedy collapse stays for `BuildOptions::collapse8 =
//! None` (the bench compares both).
use super::bvh::LinearBvhNode;
use super::bvh8::{Bvh8, Bvh8Node, ChildRef, MAX_LEAF_BLOCKS, REF_EMPTY, interior_ref, leaf_ref};
use super::tri4::Tri4;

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
    let kids = super::bvh4_build::collapse_children(bin, i, WIDTH);
    let me = nodes.len();
    nodes.push(Bvh8Node::empty());
    for (slot, &k) in kids.iter().enumerate() {
        let r = child_ref(bin, k, blocks, nodes);
        nodes[me].set_child(slot, &bin[k].bounds(), r);
    }
    interior_ref(me as u32)
}

/// The index of the block whose lane 0 is primitive `first_prim` (blocks are sorted by
/// first primitive, and every leaf starts a block).
pub(super) fn first_block(blocks: &[Tri4], first_prim: u32) -> u32 {
    let k = blocks.partition_point(|b| b.first < first_prim);
    // An internal invariant of `bvh4_build::leaf_blocks`, not an input property.
    assert!(blocks.get(k).is_some_and(|b| b.first == first_prim), "no leaf block starts at primitive {first_prim}");
    k as u32
}

/// A leaf of `count` blocks from `first`: one reference when it fits
/// ([`MAX_LEAF_BLOCKS`]), else a node whose slots split the blocks (every slot with the
/// leaf's box). The builder's leaves hold at most `MAX_LEAF` = 8 primitives (2 blocks), so
/// this only guards the encoding.
pub(super) fn leaf_chunks(leaf: &LinearBvhNode, first: u32, count: u32, nodes: &mut Vec<Bvh8Node>) -> ChildRef {
    if count <= MAX_LEAF_BLOCKS {
        return leaf_ref(first, count);
    }
    let me = nodes.len();
    nodes.push(Bvh8Node::empty());
    let per = count.div_ceil(WIDTH as u32);
    for (slot, start) in (0..count).step_by(per as usize).enumerate() {
        let r = leaf_chunks(leaf, first + start, per.min(count - start), nodes);
        nodes[me].set_child(slot, &leaf.bounds(), r);
    }
    interior_ref(me as u32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::bvh4_build::collapse;
    use crate::geometry::bvh8::{REF_INTERIOR, decode};
    use crate::geometry::{Aabb, Primitive, Shape};
    use glam::{Vec2, Vec3};

    /// A leaf too large for one reference (the builder never makes one, but the encoding
    /// must not silently truncate it): split over slots, every block referenced once.
    #[test]
    fn oversized_leaf_is_split_into_slots() {
        let n = 60usize; // 15 blocks > MAX_LEAF_BLOCKS
        let prims: Vec<Primitive> = (0..n)
            .map(|i| {
                let o = Vec3::new(i as f32, 0.0, 0.0);
                Primitive { shape: Shape::Triangle { p: [o, o + Vec3::X, o + Vec3::Y], uv: [Vec2::ZERO; 3], two_sided: true }, material: 0 }
            })
            .collect();
        let b = Aabb { min: Vec3::ZERO, max: Vec3::new(n as f32 + 1.0, 1.0, 0.0) };
        let bin = [LinearBvhNode::new(&b, 0, n as u16, 0)];
        let w4 = collapse(&bin, &prims, false);
        let w8 = collapse8(&bin, &w4.blocks, false);
        let mut seen = vec![0; w4.blocks.len()];
        let mut stack = vec![w8.root];
        while let Some(r) = stack.pop() {
            let (i, kind) = decode(r);
            if kind == REF_INTERIOR {
                let node = &w8.nodes[i];
                for s in 0..8 {
                    if node.refs[s] != REF_EMPTY {
                        assert_eq!(node.bounds(s), b);
                        stack.push(node.refs[s]);
                    }
                }
            } else {
                assert!((1..=MAX_LEAF_BLOCKS).contains(&kind));
                seen[i..i + kind as usize].iter_mut().for_each(|s| *s += 1);
            }
        }
        assert_eq!(w4.blocks.len(), 15);
        assert!(seen.iter().all(|&s| s == 1), "{seen:?}");
    }
}
