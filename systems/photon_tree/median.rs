//! The seed's balanced kd-tree (seed paper §3.1, Figure 1b): each cell is split on the
//! longest axis of its photons' bounds, between the two medians, so both halves hold
//! the same number of photons (±1) and the depth is ⌈log2(n / leaf_size)⌉ + 1 whatever
//! the distribution — the fix for the midpoint tree's deep, lopsided cells in caustics.
//!
//! The median comes from `select_nth_unstable_by` (introselect, O(n) per cell) rather
//! than the full sort the seed used: the split only needs the median element and the
//! two sides partitioned around it, not the order within each side, so a sort's
//! O(n log n) per cell (O(n log² n) for the tree) is wasted work. The build is
//! O(n log n) and runs the two halves of big cells in parallel with `rayon::join`.
//!
//! Because every split is by count, the node count of a subtree depends only on its
//! photon count ([`node_count`]), so the depth-first node array is allocated once and
//! each parallel task writes its own disjoint slice of it — no merging.

use serde::{Deserialize, Serialize};

use crate::photon_map::photon::drop_non_finite;
use crate::photon_map::{Bounds, BucketKdTree, BuildPoint, KdNode, MapPhoton, build_point};

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// A cell with at most this many photons becomes a leaf (≥ 1). 32 measured fastest
    /// for k = 50 on 10⁶ photons (benches/kdtree.rs: 6 and 64 were slower).
    pub leaf_size: usize,
}

impl Default for Params {
    fn default() -> Self {
        Params { leaf_size: 32 }
    }
}

/// Cells at least this big build their halves in parallel.
const PARALLEL_MIN: usize = 32 * 1024;

/// Builds the tree; photons with non-finite positions are dropped (see
/// [`drop_non_finite`]). The selections run on 16-byte [`BuildPoint`]s and the photons
/// are permuted into tree order once at the end.
pub fn build(mut photons: Vec<MapPhoton>, params: &Params) -> BucketKdTree {
    drop_non_finite(&mut photons);
    assert!(photons.len() <= u32::MAX as usize, "more than 2^32 photons");
    let leaf = params.leaf_size.clamp(1, KdNode::MAX_INDEX);
    let n = photons.len();
    if n == 0 {
        return BucketKdTree::from_parts("median", Default::default(), Vec::new(), Bounds::EMPTY, 0);
    }
    // Spans per phase (Perfetto shows which are serial: the top cells' selections).
    let (mut points, bounds) = {
        let _s = tracing::info_span!("median_points").entered();
        let points = build_point::points_of(&photons);
        let bounds = build_point::bounds(&points);
        (points, bounds)
    };
    let mut nodes = vec![KdNode::default(); node_count(n, leaf)];
    tracing::info_span!("median_cells").in_scope(|| build_cell(&mut points, bounds, 0, &mut nodes, 0, leaf));
    let photons = tracing::info_span!("median_permute").in_scope(|| build_point::permute(photons, points));
    BucketKdTree::from_parts("median", photons, nodes, bounds, depth(n, leaf))
}

/// Nodes of a subtree over `n` photons: 1 for a leaf, else 1 + both halves.
pub fn node_count(n: usize, leaf: usize) -> usize {
    node_count_pair(n, leaf).0
}

/// `(node_count(m), node_count(m + 1))`. Halving keeps every level's cell sizes within
/// one of each other, so the pair recursion is O(log n) instead of visiting every node.
fn node_count_pair(m: usize, leaf: usize) -> (usize, usize) {
    if m < leaf {
        return (1, 1);
    }
    let h = m / 2;
    let (a, b) = node_count_pair(h, leaf);
    let f = |x: usize| if x == h { a } else { b };
    let count = |x: usize| {
        if x <= leaf { 1 } else { 1 + f(x / 2) + f(x - x / 2) }
    };
    (count(m), count(m + 1))
}

/// Depth of the subtree over `n` photons (the larger half is the deeper).
pub fn depth(n: usize, leaf: usize) -> usize {
    let (mut n, mut d) = (n, 1);
    while n > leaf {
        n -= n / 2;
        d += 1;
    }
    d
}

/// Moves the median (by coordinate `A`) to `points[mid]`, smaller ones before it, and
/// returns the median's coordinate. `A` is a constant so that the comparisons index the
/// point without a bounds check (10^6 photons: see docs/kdtree.md).
fn select_median<const A: usize>(points: &mut [BuildPoint], mid: usize) -> f32 {
    let (_, median, _) = points.select_nth_unstable_by(mid, |a, b| a.pos[A].total_cmp(&b.pos[A]));
    median.pos[A]
}

/// Builds the cell over `points` (tree positions `first..`, bounded exactly by
/// `bounds`) into `nodes`, whose first element has global index `base`.
///
/// The children's bounds are computed here, in one pass over both halves right after
/// the selection, and handed down: that pass also yields the largest coordinate left
/// of the median (the left half's `max[axis]`), which a separate fold found before, and
/// spares each child its own bounds pass (half a pass over the points per level less;
/// min/max are exact, so the bounds, the axes and the tree are the same).
fn build_cell(points: &mut [BuildPoint], bounds: Bounds, first: usize, nodes: &mut [KdNode], base: usize, leaf: usize) {
    let n = points.len();
    if n <= leaf {
        nodes[0] = KdNode::leaf(first, n);
        return;
    }
    let axis = bounds.longest_axis();
    let mid = n / 2;
    let _s = (n >= PARALLEL_MIN).then(|| tracing::info_span!("median_cell", photons = n).entered());
    let hi_min = match axis {
        0 => select_median::<0>(points, mid),
        1 => select_median::<1>(points, mid),
        _ => select_median::<2>(points, mid),
    };
    let (lp, rp) = points.split_at_mut(mid);
    let (lb, rb) = if n >= PARALLEL_MIN {
        rayon::join(|| build_point::bounds(lp), || build_point::bounds(rp))
    } else {
        (build_point::bounds(lp), build_point::bounds(rp))
    };
    let lo_max = lb.max[axis];
    let mut split = lo_max + (hi_min - lo_max) * 0.5;
    if !(split >= lo_max && split <= hi_min) {
        split = hi_min; // rounding or overflow at extreme coordinates
    }
    let left_nodes = node_count(mid, leaf);
    nodes[0] = KdNode::interior(axis, split, base + 1 + left_nodes);
    let (ln, rn) = nodes[1..].split_at_mut(left_nodes);
    if n >= PARALLEL_MIN {
        rayon::join(|| build_cell(lp, lb, first, ln, base + 1, leaf), || build_cell(rp, rb, first + mid, rn, base + 1 + left_nodes, leaf));
    } else {
        build_cell(lp, lb, first, ln, base + 1, leaf);
        build_cell(rp, rb, first + mid, rn, base + 1 + left_nodes, leaf);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::photon_map::{PhotonTree, conformance, synthetic};

    #[test]
    fn node_count_matches_direct_recursion() {
        fn direct(n: usize, leaf: usize) -> usize {
            if n <= leaf { 1 } else { 1 + direct(n / 2, leaf) + direct(n - n / 2, leaf) }
        }
        for leaf in [1, 2, 3, 8, 12] {
            for n in 0..2000 {
                assert_eq!(node_count(n, leaf), direct(n, leaf), "n={n} leaf={leaf}");
            }
        }
    }

    #[test]
    fn agrees_with_brute_force() {
        for leaf_size in [1, 12] {
            for (what, photons) in conformance::distributions() {
                let tree = build(photons, &Params { leaf_size });
                tree.validate().unwrap_or_else(|e| panic!("{what}: {e}"));
                conformance::check_all(&tree, what);
            }
        }
        conformance::check_prunes(&build(synthetic::uniform(50_000, 9), &Params::default()));
    }

    #[test]
    fn depth_is_logarithmic_even_when_degenerate() {
        let leaf = Params::default().leaf_size;
        for photons in [synthetic::coincident(10_000, glam::Vec3::ZERO), synthetic::clustered(100_000, 3, 1), synthetic::on_line(40_000, 2)] {
            let n = photons.len();
            let tree = build(photons, &Params::default());
            tree.validate().unwrap();
            let bound = (n as f64 / leaf as f64).log2().ceil() as usize + 2;
            assert!(tree.depth() <= bound, "depth {} > {bound} for n={n}", tree.depth());
            assert!(tree.bytes_per_photon() <= 40.0, "{}", tree.bytes_per_photon());
        }
    }

    #[test]
    fn parallel_build_is_deterministic_and_valid() {
        let photons = synthetic::on_surfaces(200_000, 4);
        let a = build(photons.clone(), &Params::default());
        a.validate().unwrap();
        let b = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| build(photons, &Params::default()));
        assert_eq!(a.nodes(), b.nodes());
        assert_eq!(a.photons(), b.photons());
    }

    /// The pre-[`BuildPoint`] build, moving the photons themselves: the point build
    /// must give exactly this tree.
    fn reference_cell(photons: &mut [MapPhoton], first: usize, nodes: &mut [KdNode], base: usize, leaf: usize) {
        let n = photons.len();
        if n <= leaf {
            nodes[0] = KdNode::leaf(first, n);
            return;
        }
        let axis = Bounds::of_points(photons.iter().map(MapPhoton::position)).longest_axis();
        let mid = n / 2;
        let (lo, median, _) = photons.select_nth_unstable_by(mid, |a, b| a.pos[axis].total_cmp(&b.pos[axis]));
        let hi_min = median.pos[axis];
        let lo_max = lo.iter().fold(f32::NEG_INFINITY, |m, p| m.max(p.pos[axis]));
        let mut split = lo_max + (hi_min - lo_max) * 0.5;
        if !(split >= lo_max && split <= hi_min) {
            split = hi_min;
        }
        let left_nodes = node_count(mid, leaf);
        nodes[0] = KdNode::interior(axis, split, base + 1 + left_nodes);
        let (lp, rp) = photons.split_at_mut(mid);
        let (ln, rn) = nodes[1..].split_at_mut(left_nodes);
        reference_cell(lp, first, ln, base + 1, leaf);
        reference_cell(rp, first + mid, rn, base + 1 + left_nodes, leaf);
    }

    #[test]
    fn point_build_gives_the_photon_moving_tree() {
        for (what, photons) in conformance::distributions().into_iter().chain([("surfaces 100k", synthetic::on_surfaces(100_000, 8))]) {
            if photons.is_empty() {
                continue;
            }
            let leaf = Params::default().leaf_size;
            let tree = build(photons.clone(), &Params::default());
            let mut want = photons;
            let mut nodes = vec![KdNode::default(); node_count(want.len(), leaf)];
            reference_cell(&mut want, 0, &mut nodes, 0, leaf);
            assert_eq!(tree.nodes(), &nodes[..], "{what}");
            assert_eq!(tree.photons().to_vec(), want, "{what}");
        }
    }

    #[test]
    fn drops_non_finite_photons() {
        let mut photons = synthetic::uniform(100, 1);
        photons[5].pos[1] = f32::NAN;
        photons[7].pos[0] = f32::INFINITY;
        let tree = build(photons, &Params::default());
        assert_eq!(tree.photons().len(), 98);
        tree.validate().unwrap();
    }
}

impl crate::render::photon_maps::TreeVariant for Params {
    fn build_tree(&self, photons: Vec<MapPhoton>) -> Box<dyn crate::photon_map::PhotonTree> {
        Box::new(build(photons, self))
    }
}
