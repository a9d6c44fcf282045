//! Collapsing the binary SAH tree into the 4-wide tree of [`super::bvh4`].
//!
//! Each wide node takes a binary node's two children and keeps opening the interior child
//! of largest surface area (the one a random ray is likeliest to enter, by the SAH's
//! measure) until it has four children or only leaves (Wald, Benthin & Boulos 2008 §3;
//! Embree's BVH4 builder does the same on its binary SAH splits). Binary leaves become wide
//! leaves unchanged, their primitives packed four to a [`Tri4`] block in leaf order.
use super::bvh::LinearBvhNode;
use super::bvh4::{Bvh4, Bvh4Node, INTERIOR};
use super::huge_pages::PageBuf;
use super::tri4::Tri4;
use super::{Primitive, Shape};

/// Collapses `bin` (depth-first binary nodes with absolute second-child offsets, leaves
/// indexing `prims`) into a wide tree.
/// The arrays are then copied to huge pages when `huge` (see `huge_pages`).
pub fn collapse(bin: &[LinearBvhNode], prims: &[Primitive], huge: bool) -> Bvh4 {
    let mut out = Wide { nodes: Vec::with_capacity(bin.len() / 2 + 1), blocks: Vec::with_capacity(prims.len() / 3 + 1) };
    let root = if bin.is_empty() { (0, 0) } else { child_ref(bin, 0, prims, &mut out) };
    Bvh4 { nodes: PageBuf::new(&out.nodes, huge), blocks: PageBuf::new(&out.blocks, huge), root }
}

/// The wide tree's arrays while they grow.
struct Wide {
    nodes: Vec<Bvh4Node>,
    blocks: Vec<Tri4>,
}

/// The `(child, count)` slot for binary node `i`: a new wide node, or a leaf's blocks.
fn child_ref(bin: &[LinearBvhNode], i: usize, prims: &[Primitive], out: &mut Wide) -> (u32, u32) {
    let n = &bin[i];
    if n.n_prims > 0 {
        return leaf_blocks(n.offset as usize, n.n_prims as usize, prims, out);
    }
    (wide_node(bin, i, prims, out), INTERIOR)
}

/// The binary nodes that become the children of the wide node replacing interior node
/// `i`: starting from its two children, the interior child of largest surface area is
/// opened until there are `width` (Wald, Benthin & Boulos 2008). Binary order is kept
/// (left subtree before right). Shared by the 4-wide and 8-wide collapses.
pub(crate) fn collapse_children(bin: &[LinearBvhNode], i: usize, width: usize) -> Vec<usize> {
    let mut kids: Vec<usize> = Vec::with_capacity(width);
    kids.extend([i + 1, bin[i].offset as usize]);
    while kids.len() < width {
        let open = kids
            .iter()
            .enumerate()
            .filter(|(_, k)| bin[**k].n_prims == 0)
            .max_by(|a, b| bin[*a.1].bounds().surface_area_f64().total_cmp(&bin[*b.1].bounds().surface_area_f64()))
            .map(|(slot, _)| slot);
        let Some(slot) = open else { break };
        let k = kids[slot];
        kids.splice(slot..=slot, [k + 1, bin[k].offset as usize]);
    }
    kids
}

/// Builds the wide node replacing binary interior node `i` and its subtree; returns its
/// index.
fn wide_node(bin: &[LinearBvhNode], i: usize, prims: &[Primitive], out: &mut Wide) -> u32 {
    let kids = collapse_children(bin, i, 4);
    let me = out.nodes.len();
    out.nodes.push(Bvh4Node::empty());
    for (slot, &k) in kids.iter().enumerate() {
        let (child, count) = child_ref(bin, k, prims, out);
        let b = bin[k].bounds();
        let node = &mut out.nodes[me];
        node.set_bounds(slot, b.min, b.max);
        node.child[slot] = child;
        node.count[slot] = count;
    }
    me as u32
}

/// Packs primitives `first..first + n` into consecutive blocks of four.
fn leaf_blocks(first: usize, n: usize, prims: &[Primitive], out: &mut Wide) -> (u32, u32) {
    let start = out.blocks.len();
    for base in (first..first + n).step_by(4) {
        let mut block = Tri4::new(base as u32);
        for (lane, p) in prims[base..(base + 4).min(first + n)].iter().enumerate() {
            match p.shape {
                Shape::Triangle { ref p, two_sided, .. } => block.set_triangle(lane, p, two_sided),
                _ => block.set_other(lane),
            }
        }
        out.blocks.push(block);
    }
    (start as u32, (out.blocks.len() - start) as u32)
}
