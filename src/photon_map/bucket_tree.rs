//! A kd-tree with buckets of photons in its leaves: the shape shared by the seed's
//! midpoint-split tree and its median-balanced tree (seed paper §3.1). The variants
//! differ only in where they put the planes (`systems/photon_tree/`), so the queries
//! live here once.
//!
//! Layout, chosen so a gather streams through little memory:
//! - photons are permuted into tree order, each leaf owning a contiguous run, so there
//!   is no index indirection and a leaf scan is a linear read of the dense 12-byte
//!   positions ([`PhotonArray`]: the payloads are read only for filtered candidates);
//! - nodes are 8 bytes in depth-first order (the left child follows its parent, the
//!   right child's index is stored), so the near child is usually the next cache line.
//!
//! Queries descend iteratively with a fixed stack, nearest child first, and prune a far
//! child by the exact squared distance from the query to its cell as far as the planes
//! crossed so far bound it (Arya & Mount's incremental distance), which is tighter than
//! the distance to the last plane alone that Jensen (2001, §6.4) uses.

use glam::Vec3;

use super::tree::{MAX_DEPTH, SCAN_BATCH, StackEntry, TraversalStack, batch_dist2, box_dist2, prefetch};
use super::{Bounds, KnnHeap, PhotonArray, PhotonFilter, PhotonTree, QueryStats};

/// One node, 8 bytes. Interior: `a` = split plane (f32 bits), `b` = right child << 2 |
/// axis. Leaf: `a` = first photon, `b` = photon count << 2 | 3.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct KdNode {
    a: u32,
    b: u32,
}

impl KdNode {
    /// Largest photon count of a leaf and largest node index (30 bits).
    pub const MAX_INDEX: usize = (1 << 30) - 1;

    /// Photons left of the plane have `pos[axis] <= split`, right `>= split`.
    pub fn interior(axis: usize, split: f32, right: usize) -> KdNode {
        debug_assert!(axis < 3 && right <= Self::MAX_INDEX);
        KdNode { a: split.to_bits(), b: ((right as u32) << 2) | axis as u32 }
    }

    pub fn leaf(first: usize, count: usize) -> KdNode {
        debug_assert!(first <= u32::MAX as usize && count <= Self::MAX_INDEX);
        KdNode { a: first as u32, b: ((count as u32) << 2) | 3 }
    }

    /// The node moved into a node array `by` slots further on (a subtree built on its
    /// own and appended): an interior node's right child moves with it.
    pub fn offset(self, by: usize) -> KdNode {
        if self.is_leaf() { self } else { KdNode::interior(self.axis(), self.split(), self.right() as usize + by) }
    }

    #[inline(always)]
    pub fn is_leaf(self) -> bool {
        self.b & 3 == 3
    }
    #[inline(always)]
    pub fn axis(self) -> usize {
        (self.b & 3) as usize
    }
    #[inline(always)]
    pub fn split(self) -> f32 {
        f32::from_bits(self.a)
    }
    #[inline(always)]
    pub fn right(self) -> u32 {
        self.b >> 2
    }
    /// `(first, count)` of a leaf's photons.
    #[inline(always)]
    pub fn leaf_range(self) -> (usize, usize) {
        (self.a as usize, (self.b >> 2) as usize)
    }
}

#[derive(Clone, Debug)]
pub struct BucketKdTree {
    name: &'static str,
    photons: PhotonArray,
    nodes: Vec<KdNode>,
    bounds: Bounds,
    depth: usize,
}

impl BucketKdTree {
    /// Assembles a tree from a builder's output: `nodes[0]` is the root, photons are in
    /// tree order, `bounds` bounds them all. A builder must keep `depth <= MAX_DEPTH`;
    /// [`BucketKdTree::validate`] checks every invariant (tests call it).
    pub fn from_parts(name: &'static str, photons: PhotonArray, nodes: Vec<KdNode>, bounds: Bounds, depth: usize) -> BucketKdTree {
        assert!(depth <= MAX_DEPTH, "kd-tree depth {depth} > {MAX_DEPTH}");
        BucketKdTree { name, photons, nodes, bounds, depth }
    }

    pub fn nodes(&self) -> &[KdNode] {
        &self.nodes
    }

    pub fn bounds(&self) -> Bounds {
        self.bounds
    }

    /// Checks the structure: every photon in exactly one leaf, on the correct side of
    /// every plane above it, the recorded depth exact.
    pub fn validate(&self) -> Result<(), String> {
        let mut covered = vec![0u8; self.photons.len()];
        let mut max_depth = 0;
        if !self.nodes.is_empty() {
            self.validate_node(0, self.bounds, 1, &mut covered, &mut max_depth)?;
        }
        if let Some(i) = covered.iter().position(|&c| c != 1) {
            return Err(format!("photon {i} is in {} leaves", covered[i]));
        }
        if max_depth != self.depth {
            return Err(format!("depth {} recorded, {max_depth} found", self.depth));
        }
        Ok(())
    }

    fn validate_node(&self, i: usize, cell: Bounds, depth: usize, covered: &mut [u8], max_depth: &mut usize) -> Result<(), String> {
        let n = *self.nodes.get(i).ok_or(format!("node {i} out of range"))?;
        *max_depth = (*max_depth).max(depth);
        if n.is_leaf() {
            let (first, count) = n.leaf_range();
            for j in first..first + count {
                let p = self.photons.get(j).ok_or(format!("leaf {i}: photon {j} out of range"))?;
                let pos = p.position();
                if pos.cmplt(cell.min).any() || pos.cmpgt(cell.max).any() {
                    return Err(format!("photon {j} at {pos} outside its cell {cell:?}"));
                }
                covered[j] += 1;
            }
            return Ok(());
        }
        let (lo, hi) = cell.split(n.axis(), n.split());
        self.validate_node(i + 1, lo, depth + 1, covered, max_depth)?;
        self.validate_node(n.right() as usize, hi, depth + 1, covered, max_depth)
    }

    #[inline(always)]
    fn knn_impl<const FILTERED: bool>(&self, q: [f32; 3], filter: &PhotonFilter, heap: &mut KnnHeap, stats: &mut QueryStats) {
        let nodes = &self.nodes[..];
        let pos = self.photons.positions();
        let rest = self.photons.payloads();
        let mut stack = TraversalStack::with_root();
        let (mut visited, mut tested) = (0u64, 0u64);
        while let Some(StackEntry { mut node, rd, off }) = stack.pop() {
            if rd > heap.bound() {
                continue;
            }
            loop {
                visited += 1;
                let n = nodes[node as usize];
                if n.is_leaf() {
                    let (first, count) = n.leaf_range();
                    tested += count as u64;
                    let mut d = [0.0f32; SCAN_BATCH];
                    for (b, chunk) in pos[first..first + count].chunks(SCAN_BATCH).enumerate() {
                        batch_dist2(chunk, &q, &mut d);
                        let base = first + b * SCAN_BATCH;
                        for (j, &d2) in d[..chunk.len()].iter().enumerate() {
                            if d2 <= heap.bound() && (!FILTERED || filter.accepts_payload(&rest[base + j])) {
                                heap.push(d2, (base + j) as u32);
                            }
                        }
                    }
                    break;
                }
                let axis = n.axis();
                let diff = q[axis] - n.split();
                let (near, far) = if diff <= 0.0 { (node + 1, n.right()) } else { (n.right(), node + 1) };
                let mut far_off = off;
                far_off[axis] = diff;
                let far_rd = box_dist2(&far_off);
                if far_rd <= heap.bound() {
                    stack.push(StackEntry { node: far, rd: far_rd, off: far_off });
                    self.prefetch_if_leaf(far);
                }
                node = near;
            }
        }
        stats.nodes_visited += visited;
        stats.photons_tested += tested;
    }

    /// Starts loading a pending far child's photons if it is a leaf (see [`prefetch`]).
    #[inline(always)]
    fn prefetch_if_leaf(&self, node: u32) {
        let n = self.nodes[node as usize];
        if n.is_leaf() {
            let (first, count) = n.leaf_range();
            prefetch(&self.photons.positions()[first..first + count]);
        }
    }

    fn leaf_boxes_rec(&self, i: usize, cell: Bounds, out: &mut Vec<Bounds>) {
        let n = self.nodes[i];
        if n.is_leaf() {
            out.push(cell);
        } else {
            let (lo, hi) = cell.split(n.axis(), n.split());
            self.leaf_boxes_rec(i + 1, lo, out);
            self.leaf_boxes_rec(n.right() as usize, hi, out);
        }
    }
}

impl PhotonTree for BucketKdTree {
    fn name(&self) -> &'static str {
        self.name
    }

    fn photons(&self) -> &PhotonArray {
        &self.photons
    }

    fn memory_bytes(&self) -> usize {
        self.photons.memory_bytes() + self.nodes.len() * size_of::<KdNode>()
    }

    fn depth(&self) -> usize {
        self.depth
    }

    fn for_each_within(&self, q: Vec3, r2: f32, stats: &mut QueryStats, f: &mut dyn FnMut(u32, f32)) {
        if self.nodes.is_empty() {
            return;
        }
        let q = q.to_array();
        let nodes = &self.nodes[..];
        let pos = self.photons.positions();
        let mut stack = TraversalStack::with_root();
        while let Some(StackEntry { mut node, off, .. }) = stack.pop() {
            loop {
                stats.nodes_visited += 1;
                let n = nodes[node as usize];
                if n.is_leaf() {
                    let (first, count) = n.leaf_range();
                    stats.photons_tested += count as u64;
                    let mut d = [0.0f32; SCAN_BATCH];
                    for (b, chunk) in pos[first..first + count].chunks(SCAN_BATCH).enumerate() {
                        batch_dist2(chunk, &q, &mut d);
                        let base = first + b * SCAN_BATCH;
                        for (j, &d2) in d[..chunk.len()].iter().enumerate() {
                            if d2 <= r2 {
                                f((base + j) as u32, d2);
                            }
                        }
                    }
                    break;
                }
                let axis = n.axis();
                let diff = q[axis] - n.split();
                let (near, far) = if diff <= 0.0 { (node + 1, n.right()) } else { (n.right(), node + 1) };
                let mut far_off = off;
                far_off[axis] = diff;
                let far_rd = box_dist2(&far_off);
                if far_rd <= r2 {
                    stack.push(StackEntry { node: far, rd: far_rd, off: far_off });
                    self.prefetch_if_leaf(far);
                }
                node = near;
            }
        }
    }

    fn knn(&self, q: Vec3, k: usize, max_r2: f32, filter: &PhotonFilter, heap: &mut KnnHeap, stats: &mut QueryStats) {
        heap.reset(k, max_r2);
        if self.nodes.is_empty() || k == 0 {
            return;
        }
        if filter.is_all() {
            self.knn_impl::<false>(q.to_array(), filter, heap, stats);
        } else {
            self.knn_impl::<true>(q.to_array(), filter, heap, stats);
        }
    }

    fn leaf_boxes(&self) -> Vec<Bounds> {
        let mut out = Vec::new();
        if !self.nodes.is_empty() {
            self.leaf_boxes_rec(0, self.bounds, &mut out);
        }
        out
    }
}
