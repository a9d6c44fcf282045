//! Jensen's left-balanced kd-tree (Jensen 2001, "Realistic Image Synthesis Using Photon
//! Mapping", §6.3 "Balancing"): a complete binary tree whose every node is a photon,
//! stored in heap order — no node array, no pointers, 36 bytes per photon in total.
//! The queries are in [`LeftBalancedTree`].
//!
//! Each subtree's root is the photon whose rank on the longest axis of the subtree's
//! photon bounds equals the size of a left-balanced left subtree ([`left_size`]), found
//! by `select_nth_unstable_by` (O(n) introselect, as Jensen's median "can be found in
//! linear time"); its split axis goes into two spare bits of its flags. The selections
//! run in place, halves of big subtrees in parallel with `rayon::join`, leaving each
//! subtree in in-order layout; one O(n) pass then scatters it into heap order.
//!
//! `Params::leaf_size` is accepted for a uniform schema but unused: every node holds
//! exactly one photon (leaf size 1).

use serde::{Deserialize, Serialize};

use crate::photon_map::photon::drop_non_finite;
use rayon::prelude::*;

use crate::photon_map::{BuildPoint, LeftBalancedTree, MapPhoton, build_point};

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Unused: a left-balanced tree stores one photon per node (always 1).
    pub leaf_size: usize,
}

impl Default for Params {
    fn default() -> Self {
        Params { leaf_size: 1 }
    }
}

/// Subtrees at least this big balance their halves in parallel.
const PARALLEL_MIN: usize = 32 * 1024;

/// Builds the tree; photons with non-finite positions are dropped (see
/// [`drop_non_finite`]). The selections run on 16-byte [`BuildPoint`]s; the photons
/// are gathered into heap order once at the end.
pub fn build(mut photons: Vec<MapPhoton>, _params: &Params) -> LeftBalancedTree {
    drop_non_finite(&mut photons);
    assert!(photons.len() < u32::MAX as usize / 2, "too many photons for u32 heap indices");
    let mut points = build_point::points_of(&photons);
    let mut axes = vec![NO_AXIS; points.len()];
    balance(&mut points, &mut axes);
    let mut heap_to_inorder = vec![0u32; points.len()];
    scatter(0, points.len(), &mut heap_to_inorder, 0);
    let heap = heap_to_inorder
        .par_iter()
        .with_min_len(4096)
        .map(|&j| {
            let mut p = photons[points[j as usize].index as usize];
            if axes[j as usize] != NO_AXIS {
                p.set_tree_axis(axes[j as usize] as usize);
            }
            p
        })
        .collect();
    LeftBalancedTree::from_heap_order(heap)
}

/// `axes` entry of a position that is no subtree root with children.
const NO_AXIS: u8 = u8::MAX;

/// Nodes in the left subtree of a complete (left-balanced) binary tree of `n` nodes.
pub fn left_size(n: usize) -> usize {
    if n <= 1 {
        return 0;
    }
    let full = 1usize << (usize::BITS - 1 - n.leading_zeros()); // 2^⌊log2 n⌋
    let last_row = n - (full - 1);
    let half = full / 2;
    (half - 1) + last_row.min(half)
}

/// In-order balancing: the subtree root lands at `left_size(n)`, its left subtree before
/// it and its right subtree after it; `axes[i]` receives the split axis of the root at
/// in-order position `i`.
fn balance(points: &mut [BuildPoint], axes: &mut [u8]) {
    let n = points.len();
    if n <= 1 {
        return;
    }
    let axis = build_point::bounds(points).longest_axis();
    let l = left_size(n);
    points.select_nth_unstable_by(l, |a, b| a.pos[axis].total_cmp(&b.pos[axis]));
    axes[l] = axis as u8;
    let (lo, rest) = points.split_at_mut(l);
    let hi = &mut rest[1..];
    let (alo, arest) = axes.split_at_mut(l);
    let ahi = &mut arest[1..];
    if n >= PARALLEL_MIN {
        rayon::join(|| balance(lo, alo), || balance(hi, ahi));
    } else {
        balance(lo, alo);
        balance(hi, ahi);
    }
}

/// Records, for the in-order balanced subtree at positions `first..first + n` whose
/// root goes to heap slot `i`, which in-order position each heap slot takes.
fn scatter(first: usize, n: usize, heap_to_inorder: &mut [u32], i: usize) {
    if n == 0 {
        return;
    }
    let l = left_size(n);
    heap_to_inorder[i] = (first + l) as u32;
    scatter(first, l, heap_to_inorder, 2 * i + 1);
    scatter(first + l + 1, n - l - 1, heap_to_inorder, 2 * i + 2);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::photon_map::Bounds;
    use crate::photon_map::left_balanced_tree::complete_tree_depth;
    use crate::photon_map::{PhotonTree, conformance, synthetic};

    #[test]
    fn left_size_matches_heap_indices() {
        for n in 0..3000usize {
            // Count the 0-based heap slots < n below slot 1 (the root's left child).
            let (mut count, mut row, mut width) = (0, 1usize, 1usize);
            while row < n {
                count += width.min(n - row);
                row = 2 * row + 1;
                width *= 2;
            }
            assert_eq!(left_size(n), count, "n={n}");
        }
    }

    #[test]
    fn agrees_with_brute_force() {
        for (what, photons) in conformance::distributions() {
            let n = photons.len();
            let tree = build(photons, &Params::default());
            tree.validate().unwrap_or_else(|e| panic!("{what}: {e}"));
            assert_eq!(tree.photons().len(), n);
            assert_eq!(tree.memory_bytes(), 36 * n + n / 2);
            conformance::check_all(&tree, what);
        }
        conformance::check_prunes(&build(synthetic::uniform(50_000, 9), &Params::default()));
    }

    /// The pre-[`BuildPoint`] build, moving the photons themselves.
    fn reference(photons: &mut Vec<MapPhoton>) -> Vec<MapPhoton> {
        fn balance(photons: &mut [MapPhoton]) {
            let n = photons.len();
            if n <= 1 {
                return;
            }
            let axis = Bounds::of_points(photons.iter().map(MapPhoton::position)).longest_axis();
            let (lo, root, hi) = photons.select_nth_unstable_by(left_size(n), |a, b| a.pos[axis].total_cmp(&b.pos[axis]));
            root.set_tree_axis(axis);
            balance(lo);
            balance(hi);
        }
        fn scatter(src: &[MapPhoton], dst: &mut [MapPhoton], i: usize) {
            if src.is_empty() {
                return;
            }
            let l = left_size(src.len());
            dst[i] = src[l];
            scatter(&src[..l], dst, 2 * i + 1);
            scatter(&src[l + 1..], dst, 2 * i + 2);
        }
        balance(photons);
        let mut heap = photons.clone();
        scatter(photons, &mut heap, 0);
        heap
    }

    #[test]
    fn point_build_gives_the_photon_moving_tree() {
        for (what, mut photons) in conformance::distributions().into_iter().chain([("surfaces 100k", synthetic::on_surfaces(100_000, 8))]) {
            let tree = build(photons.clone(), &Params::default());
            assert_eq!(tree.photons().to_vec(), reference(&mut photons), "{what}");
        }
    }

    #[test]
    fn depth_is_log2_and_parallel_build_matches_serial() {
        let photons = synthetic::on_surfaces(100_000, 8);
        let a = build(photons.clone(), &Params::default());
        assert_eq!(a.depth(), complete_tree_depth(100_000));
        assert_eq!(a.depth(), 17); // ⌊log2 1e5⌋ + 1
        a.validate().unwrap();
        let b = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| build(photons, &Params::default()));
        assert_eq!(a.photons(), b.photons());
        assert_eq!(a.leaf_boxes().len(), 100_000 - 100_000 / 2);
    }
}

impl crate::render::photon_maps::TreeVariant for Params {
    fn build_tree(&self, photons: Vec<MapPhoton>) -> Box<dyn crate::photon_map::PhotonTree> {
        Box::new(build(photons, self))
    }
}
