//! Jensen's pointer-free photon map (Jensen 2001, "Realistic Image Synthesis Using
//! Photon Mapping", §6.3): every node is a photon, stored in heap order so the children
//! of node i (1-based) are 2i and 2i+1 and the tree needs no node array at all; the
//! split axis lives in two spare bits of the photon's flags, and is copied into a byte
//! per interior node ([`LeftBalancedTree`]'s `axes`) so the traversal reads only the
//! dense positions and that byte, never the payloads ([`PhotonArray`]). Its "left-balanced" shape
//! (a complete binary tree) is what makes heap order possible. Built by
//! `systems/photon_tree/left_balanced.rs`; the queries are here.
//!
//! In 0-based storage the children of slot i are 2i+1 and 2i+2.

use glam::Vec3;

use super::tree::{MAX_DEPTH, StackEntry, TraversalStack, box_dist2, dist2};
use super::{Bounds, KnnHeap, MapPhoton, PhotonArray, PhotonFilter, PhotonTree, QueryStats};

#[derive(Clone, Debug)]
pub struct LeftBalancedTree {
    photons: PhotonArray,
    /// Split axis of each interior node (heap slots `0..len / 2`).
    axes: Vec<u8>,
    bounds: Bounds,
}

/// Nodes on the longest path of a complete binary tree of `n` nodes.
pub fn complete_tree_depth(n: usize) -> usize {
    (usize::BITS - n.leading_zeros()) as usize
}

impl LeftBalancedTree {
    /// `photons` in heap order, each interior photon's split axis set with
    /// `set_tree_axis`. [`LeftBalancedTree::validate`] checks the order (tests call it).
    pub fn from_heap_order(photons: Vec<MapPhoton>) -> LeftBalancedTree {
        assert!(complete_tree_depth(photons.len()) <= MAX_DEPTH);
        let bounds = Bounds::of_points(photons.iter().map(MapPhoton::position));
        let axes = photons[..photons.len() / 2].iter().map(|p| p.tree_axis() as u8).collect();
        LeftBalancedTree { photons: PhotonArray::from_photons(&photons), axes, bounds }
    }

    /// Checks that every photon lies on the correct side of each ancestor's plane.
    pub fn validate(&self) -> Result<(), String> {
        if self.photons.is_empty() {
            return Ok(());
        }
        self.validate_node(0, self.bounds)
    }

    fn validate_node(&self, i: usize, cell: Bounds) -> Result<(), String> {
        let pos = Vec3::from_array(self.photons.positions()[i]);
        if pos.cmplt(cell.min).any() || pos.cmpgt(cell.max).any() {
            return Err(format!("photon {i} at {pos} outside its cell {cell:?}"));
        }
        let l = 2 * i + 1;
        if l < self.photons.len() {
            let axis = self.axes[i] as usize;
            if axis > 2 {
                return Err(format!("photon {i}: axis {axis}"));
            }
            let (lo, hi) = cell.split(axis, pos[axis]);
            self.validate_node(l, lo)?;
            if l + 1 < self.photons.len() {
                self.validate_node(l + 1, hi)?;
            }
        }
        Ok(())
    }

    /// The shared traversal: `accept(index, dist2, photon, bound)` is called for every
    /// photon within `bound()` and may shrink the bound (kNN) or not (radius query).
    #[inline(always)]
    fn traverse(&self, q: [f32; 3], stats: &mut QueryStats, mut bound: impl FnMut() -> f32, mut accept: impl FnMut(u32, f32)) {
        let photons = self.photons.positions();
        let axes = &self.axes[..];
        let n = photons.len();
        if n == 0 {
            return;
        }
        let mut stack = TraversalStack::with_root();
        let (mut visited, mut tested) = (0u64, 0u64);
        while let Some(StackEntry { mut node, rd, off }) = stack.pop() {
            if rd > bound() {
                continue;
            }
            loop {
                visited += 1;
                tested += 1;
                let i = node as usize;
                let p = &photons[i];
                let d2 = dist2(p, &q);
                if d2 <= bound() {
                    accept(node, d2);
                }
                let l = 2 * i + 1;
                if l >= n {
                    break;
                }
                let axis = axes[i] as usize;
                let diff = q[axis] - p[axis];
                let r = l + 1;
                let (near, far) = if diff <= 0.0 { (l, r) } else { (r, l) };
                if far < n {
                    let mut far_off = off;
                    far_off[axis] = diff;
                    let far_rd = box_dist2(&far_off);
                    if far_rd <= bound() {
                        stack.push(StackEntry { node: far as u32, rd: far_rd, off: far_off });
                    }
                }
                if near >= n {
                    break;
                }
                node = near as u32;
            }
        }
        stats.nodes_visited += visited;
        stats.photons_tested += tested;
    }

    fn leaf_boxes_rec(&self, i: usize, cell: Bounds, out: &mut Vec<Bounds>) {
        let l = 2 * i + 1;
        if l >= self.photons.len() {
            out.push(cell);
            return;
        }
        let axis = self.axes[i] as usize;
        let (lo, hi) = cell.split(axis, self.photons.positions()[i][axis]);
        self.leaf_boxes_rec(l, lo, out);
        if l + 1 < self.photons.len() {
            self.leaf_boxes_rec(l + 1, hi, out);
        }
    }
}

impl PhotonTree for LeftBalancedTree {
    fn name(&self) -> &'static str {
        "left_balanced"
    }

    fn photons(&self) -> &PhotonArray {
        &self.photons
    }

    fn memory_bytes(&self) -> usize {
        self.photons.memory_bytes() + self.axes.len()
    }

    fn depth(&self) -> usize {
        complete_tree_depth(self.photons.len())
    }

    fn for_each_within(&self, q: Vec3, r2: f32, stats: &mut QueryStats, f: &mut dyn FnMut(u32, f32)) {
        self.traverse(q.to_array(), stats, || r2, f);
    }

    fn knn(&self, q: Vec3, k: usize, max_r2: f32, filter: &PhotonFilter, heap: &mut KnnHeap, stats: &mut QueryStats) {
        heap.reset(k, max_r2);
        if k == 0 {
            return;
        }
        // Two borrows of `heap` (bound reader, pusher) cannot coexist; the bound is
        // mirrored in a Cell both closures share.
        let bound = std::cell::Cell::new(heap.bound());
        let filtered = !filter.is_all();
        let rest = self.photons.payloads();
        self.traverse(
            q.to_array(),
            stats,
            || bound.get(),
            |i, d2| {
                if !filtered || filter.accepts_payload(&rest[i as usize]) {
                    heap.push(d2, i);
                    bound.set(heap.bound());
                }
            },
        );
    }

    fn leaf_boxes(&self) -> Vec<Bounds> {
        let mut out = Vec::new();
        if !self.photons.is_empty() {
            self.leaf_boxes_rec(0, self.bounds, &mut out);
        }
        out
    }
}
