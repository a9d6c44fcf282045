//! SAH-optimal collapse of the binary SAH tree into the 8-wide tree of [`crate::geometry::bvh8`], by
//! dynamic programming over the binary tree (Ylitie, Karras & Laine 2017, "Efficient
//! Incoherent Ray Traversal on GPUs Through Compressed Wide BVHs", §3.1).
//!
//! Why (docs/bvh.md): a greedy collapse (open the interior child of largest area until
//! eight children, `bvh8_collapse_greedy.rs` with the `bvh-experiments` feature) stops
//! opening when only leaves are left, which leaves 38% of the torus tree's slots empty,
//! and never weighs "one more node step" against "a bigger leaf". The DP picks, for every binary subtree, the cheapest way to spend up to
//! eight slots on it under the SAH with our traversal's two costs: one 8-wide node step
//! (`node`) and one [`Tri4`] block test (`block`).
//!
//! For binary node `n` of surface area `A(n)` and `i` = 1..=8 slots (Ylitie et al. eq. 2–4,
//! with their `C_prim` counted in blocks):
//! - `C(n, 1) = min(C_leaf(n), C_node(n))`: `n` takes one slot, as a leaf of all its
//!   subtree's blocks (`C_leaf = A(n)·block·blocks(n)`, only when they fit one leaf
//!   reference) or as a wide node (`C_node = A(n)·node + D(n, 8)`);
//! - `C(n, i) = min(C(n, i − 1), D(n, i))` for `i ≥ 2`;
//! - `D(n, i) = min_{1 ≤ j < i} C(left, j) + C(right, i − j)`: the slots split between
//!   the two children.
//!
//! A binary leaf is always a leaf: `C(n, i) = A(n)·block·blocks(n)`.
//!
//! Leaves are not repacked: a subtree's binary leaves are consecutive in leaf order, and
//! `bvh4_build` packs each binary leaf into consecutive blocks in that order, so a whole
//! subtree's blocks are one run of the shared block array — a leaf reference of `blocks(n)`
//! blocks from the subtree's first (no change to the primitive order, so none to
//! `Bvh::prims` or to anything built from it).
//!
//! (Included from `bvh.rs` as `bvh::collapse_sah`.)
use crate::geometry::bvh::LinearBvhNode;
use crate::geometry::bvh8::{Bvh8, Bvh8Node, ChildRef, MAX_LEAF_BLOCKS, REF_EMPTY, interior_ref, leaf_ref};
use crate::geometry::tri4::Tri4;

/// Children per wide node.
const WIDTH: usize = 8;

/// The SAH costs of the 8-wide traversal, in any common unit (only their ratio matters).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CollapseCosts {
    /// One 8-wide node step (stack pop, slab test of eight boxes, sort and push).
    pub node: f64,
    /// One 4-lane [`Tri4`] block test.
    pub block: f64,
    /// Most blocks a leaf made of a whole binary subtree may have (1..=[`MAX_LEAF_BLOCKS`];
    /// binary leaves keep theirs).
    pub max_leaf_blocks: u32,
    /// Count a leaf's cost in block *pairs* (`⌈blocks/2⌉`), as the traversal with
    /// `tuning::PAIR8` tests them (one 8-lane test per pair).
    #[cfg(feature = "bvh-experiments")]
    pub pairs: bool,
}

impl CollapseCosts {
    /// `C_leaf / A(n)` for a leaf of `blocks` blocks.
    fn leaf(&self, blocks: u32) -> f64 {
        #[cfg(feature = "bvh-experiments")]
        if self.pairs {
            return self.block * blocks.div_ceil(2) as f64;
        }
        self.block * blocks as f64
    }
}

impl Default for CollapseCosts {
    fn default() -> CollapseCosts {
        // On the torus bench (docs/bvh.md) a block test costs about as much as a node step
        // or more, and leaves merged from several binary leaves did not pay.
        CollapseCosts {
            node: 1.0,
            block: 2.0,
            max_leaf_blocks: 1,
            #[cfg(feature = "bvh-experiments")]
            pairs: false,
        }
    }
}

/// How binary node `n` spends `i` slots (index `i − 1` of [`Plan::how`]).
#[derive(Clone, Copy, Debug, PartialEq)]
enum How {
    /// One slot: a leaf of the subtree's blocks.
    Leaf,
    /// One slot: a wide node whose eight slots are split as `Split` at `D(n, 8)`.
    Node,
    /// As with one slot fewer.
    Fewer,
    /// `j` slots to the left child, `i − j` to the right one.
    Split(u8),
}

/// The DP table of one binary node.
#[derive(Clone, Copy, Debug)]
struct Plan {
    cost: [f64; WIDTH],
    how: [How; WIDTH],
    /// The split of `D(n, 8)` (the slots of `n`'s own wide node when `how[0] == Node`).
    node_split: u8,
}

/// Collapses `bin` (depth-first binary nodes with absolute second-child offsets, leaves
/// indexing the primitives) into an 8-wide tree over `blocks` (every binary leaf packed
/// four to a block, as `bvh4_build::collapse` packs them), choosing the wide nodes by the
/// DP of the module doc.
pub fn collapse8_sah(bin: &[LinearBvhNode], blocks: &[Tri4], costs: &CollapseCosts, huge: bool) -> Bvh8 {
    if bin.is_empty() {
        return Bvh8::new(&[], REF_EMPTY, huge);
    }
    let max_blocks = costs.max_leaf_blocks.clamp(1, MAX_LEAF_BLOCKS);
    // Per binary node: blocks of its subtree, its first primitive, its DP table. Children
    // come after their parent in the depth-first array, so one backward pass has them.
    let mut n_blocks = vec![0u32; bin.len()];
    let mut first_prim = vec![0u32; bin.len()];
    let mut plans = vec![Plan { cost: [0.0; WIDTH], how: [How::Leaf; WIDTH], node_split: 0 }; bin.len()];
    for i in (0..bin.len()).rev() {
        let n = &bin[i];
        let area = n.bounds().surface_area_f64();
        if n.n_prims > 0 {
            n_blocks[i] = (n.n_prims as u32).div_ceil(4);
            first_prim[i] = n.offset;
            plans[i].cost = [area * costs.leaf(n_blocks[i]); WIDTH];
            continue;
        }
        let (l, r) = (i + 1, n.offset as usize);
        n_blocks[i] = n_blocks[l] + n_blocks[r];
        first_prim[i] = first_prim[l];
        let (pl, pr) = (&plans[l].cost, &plans[r].cost);
        // D(n, k) for k = 2..=8 and its best split.
        let mut dist = [(f64::INFINITY, 0u8); WIDTH + 1];
        for (k, d) in dist.iter_mut().enumerate().skip(2) {
            for j in 1..k {
                let c = pl[j - 1] + pr[k - j - 1];
                if c < d.0 {
                    *d = (c, j as u8);
                }
            }
        }
        let c_node = area * costs.node + dist[WIDTH].0;
        let c_leaf = if n_blocks[i] <= max_blocks { area * costs.leaf(n_blocks[i]) } else { f64::INFINITY };
        let p = &mut plans[i];
        p.node_split = dist[WIDTH].1;
        (p.cost[0], p.how[0]) = if c_leaf <= c_node { (c_leaf, How::Leaf) } else { (c_node, How::Node) };
        for (k, &(d, j)) in dist.iter().enumerate().skip(2) {
            let fewer = p.cost[k - 2];
            (p.cost[k - 1], p.how[k - 1]) = if fewer <= d { (fewer, How::Fewer) } else { (d, How::Split(j)) };
        }
    }
    let mut nodes = Vec::with_capacity(bin.len() / 7 + 1);
    let ctx = Ctx { bin, blocks, plans: &plans, n_blocks: &n_blocks, first_prim: &first_prim };
    let root = ctx.emit(0, &mut nodes);
    Bvh8::new(&nodes, root, huge)
}

struct Ctx<'a> {
    bin: &'a [LinearBvhNode],
    blocks: &'a [Tri4],
    plans: &'a [Plan],
    n_blocks: &'a [u32],
    first_prim: &'a [u32],
}

impl Ctx<'_> {
    /// The reference for binary node `i` in one slot: a leaf of its subtree's blocks, or a
    /// new wide node (depth first, parents before children).
    fn emit(&self, i: usize, nodes: &mut Vec<Bvh8Node>) -> ChildRef {
        let n = &self.bin[i];
        if n.n_prims > 0 || self.plans[i].how[0] == How::Leaf {
            let first = first_block(self.blocks, self.first_prim[i]);
            return leaf_chunks(n, first, self.n_blocks[i], nodes);
        }
        let mut kids = Vec::with_capacity(WIDTH);
        let j = self.plans[i].node_split as usize;
        self.gather(i + 1, j, &mut kids);
        self.gather(n.offset as usize, WIDTH - j, &mut kids);
        debug_assert!((2..=WIDTH).contains(&kids.len()));
        let me = nodes.len();
        nodes.push(Bvh8Node::empty());
        for (slot, &k) in kids.iter().enumerate() {
            let r = self.emit(k, nodes);
            nodes[me].set_child(slot, &self.bin[k].bounds(), r);
        }
        interior_ref(me as u32)
    }

    /// The binary nodes that take the `slots` slots given to subtree `i` (left to right).
    fn gather(&self, i: usize, slots: usize, out: &mut Vec<usize>) {
        let n = &self.bin[i];
        if slots <= 1 || n.n_prims > 0 {
            out.push(i);
            return;
        }
        match self.plans[i].how[slots - 1] {
            How::Split(j) => {
                self.gather(i + 1, j as usize, out);
                self.gather(n.offset as usize, slots - j as usize, out);
            }
            _ => self.gather(i, slots - 1, out),
        }
    }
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
        let w8 = collapse8_sah(&bin, &w4.blocks, &CollapseCosts::default(), false);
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
