//! The seed's original kd-tree (the class homework tree; seed paper §3.1, Figure 1a):
//! a cell holding more than `leaf_size` photons is split at the spatial midpoint of its
//! longest axis. Cheap to build, but the cells do not follow the photons: where density
//! jumps (caustics) a dense cluster sits deep down a chain of nearly empty cells, which
//! is what the seed's median tree fixes. Kept as the baseline of that comparison.
//!
//! Termination: midpoint splits of a cell always shrink it, but coincident photons can
//! never be separated, and halving a cell down to float precision takes up to ~150
//! levels per axis. So a cell becomes a leaf when
//! - it has zero extent, or halving no longer changes a float (no progress possible),
//! - a split would leave every photon on one side and the photons all coincide, or
//! - the depth reaches [`MAX_DEPTH`](crate::photon_map::tree::MAX_DEPTH).
//!
//! Built on 16-byte [`BuildPoint`]s, the photons permuted into tree order once at the
//! end. Cells of at least [`PARALLEL_MIN`] points build their halves in parallel, each
//! into its own node array appended afterwards, so the node order (depth first) and
//! the tree are the same as a sequential build's.

use serde::{Deserialize, Serialize};

use crate::photon_map::photon::drop_non_finite;
use crate::photon_map::tree::MAX_DEPTH;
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
pub const PARALLEL_MIN: usize = 32 * 1024;

/// Builds the tree; photons with non-finite positions are dropped (see
/// [`drop_non_finite`]).
pub fn build(mut photons: Vec<MapPhoton>, params: &Params) -> BucketKdTree {
    drop_non_finite(&mut photons);
    assert!(photons.len() <= u32::MAX as usize, "more than 2^32 photons");
    let leaf = params.leaf_size.clamp(1, KdNode::MAX_INDEX);
    if photons.is_empty() {
        return BucketKdTree::from_parts("midpoint", Default::default(), Vec::new(), Bounds::EMPTY, 0);
    }
    let mut points = build_point::points_of(&photons);
    let bounds = build_point::bounds(&points);
    let mut b = Builder::new(leaf, points.len());
    b.cell(&mut points, 0, bounds, 1);
    let photons = build_point::permute(photons, points);
    let Builder { nodes, depth, .. } = b;
    BucketKdTree::from_parts("midpoint", photons, nodes, bounds, depth)
}

/// Moves the points below the plane `pos[A] = split` to the front (left: < split, right:
/// >= split) and returns how many there are. `A` is a constant so that the loop indexes
/// the point without a bounds check.
///
/// The Lomuto scan "if below, swap `j` with `m` and advance `m`", written without a
/// branch: both slots are always written back, to swapped or to their own places, the
/// destinations chosen by the comparison with `select_unpredictable` (a conditional
/// move; LLVM turned a plain `if` on the values back into a branch). Same result as the
/// branchy loop, whose comparison is a coin flip in the upper levels (points in a cell
/// are in no spatial order), so it mispredicted about every other point.
fn partition<const A: usize>(points: &mut [BuildPoint], split: f32) -> usize {
    use std::hint::select_unpredictable;
    let mut m = 0;
    for j in 0..points.len() {
        let (x, y) = (points[j], points[m]);
        let below = x.pos[A] < split;
        let (to_x, to_y) = select_unpredictable(below, (m, j), (j, m));
        points[to_y] = y;
        points[to_x] = x;
        m += below as usize;
    }
    m
}

struct Builder {
    leaf: usize,
    nodes: Vec<KdNode>,
    depth: usize,
}

impl Builder {
    fn new(leaf: usize, n: usize) -> Builder {
        Builder { leaf, nodes: Vec::with_capacity(2 * n / leaf + 1), depth: 0 }
    }

    fn cell(&mut self, points: &mut [BuildPoint], first: usize, cell: Bounds, depth: usize) {
        let n = points.len();
        let me = self.nodes.len();
        self.nodes.push(KdNode::leaf(first, n));
        self.depth = self.depth.max(depth);
        if n <= self.leaf || depth >= MAX_DEPTH {
            return;
        }
        let axis = cell.longest_axis();
        let (lo, hi) = (cell.min[axis], cell.max[axis]);
        let split = lo + (hi - lo) * 0.5;
        if !(split > lo && split < hi) {
            return; // zero extent, or float precision exhausted
        }
        let m = match axis {
            0 => partition::<0>(points, split),
            1 => partition::<1>(points, split),
            _ => partition::<2>(points, split),
        };
        if (m == 0 || m == n) && all_coincident(points) {
            return;
        }
        let (lc, hc) = cell.split(axis, split);
        let (lp, rp) = points.split_at_mut(m);
        let right = if n >= PARALLEL_MIN {
            let (mut a, mut b) = (Builder::new(self.leaf, lp.len()), Builder::new(self.leaf, rp.len()));
            rayon::join(|| a.cell(lp, first, lc, depth + 1), || b.cell(rp, first + m, hc, depth + 1));
            self.append(a);
            let right = self.nodes.len();
            self.append(b);
            right
        } else {
            self.cell(lp, first, lc, depth + 1);
            let right = self.nodes.len();
            self.cell(rp, first + m, hc, depth + 1);
            right
        };
        self.nodes[me] = KdNode::interior(axis, split, right);
    }

    /// Appends a subtree built by another builder (its node indices start at 0).
    fn append(&mut self, sub: Builder) {
        let base = self.nodes.len();
        self.depth = self.depth.max(sub.depth);
        self.nodes.extend(sub.nodes.into_iter().map(|n| n.offset(base)));
    }
}

fn all_coincident(points: &[BuildPoint]) -> bool {
    points.split_first().is_none_or(|(a, rest)| rest.iter().all(|p| p.pos == a.pos))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::photon_map::{PhotonTree, conformance, synthetic};
    use glam::Vec3;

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
    fn terminates_on_coincident_and_duplicated_photons() {
        // All at one point: one leaf.
        let tree = build(synthetic::coincident(10_000, Vec3::splat(0.3)), &Params::default());
        assert_eq!((tree.depth(), tree.nodes().len()), (1, 1));
        // A duplicated point at the origin (tiny floats: the worst case for halving)
        // inside a spread of other photons: bounded depth, still correct.
        let mut photons = synthetic::uniform(2000, 3);
        photons.extend(synthetic::coincident(5000, Vec3::ZERO));
        photons.extend(synthetic::coincident(5000, Vec3::new(1e-30, 0.0, 0.0)));
        let tree = build(photons, &Params::default());
        tree.validate().unwrap();
        assert!(tree.depth() <= MAX_DEPTH);
        conformance::check_all(&tree, "duplicated");
    }

    #[test]
    fn parallel_point_build_gives_the_sequential_photon_moving_tree() {
        // The pre-BuildPoint sequential build, moving photons.
        fn reference(photons: &mut [MapPhoton], first: usize, cell: Bounds, depth: usize, leaf: usize, nodes: &mut Vec<KdNode>) {
            let n = photons.len();
            let me = nodes.len();
            nodes.push(KdNode::leaf(first, n));
            if n <= leaf || depth >= MAX_DEPTH {
                return;
            }
            let axis = cell.longest_axis();
            let (lo, hi) = (cell.min[axis], cell.max[axis]);
            let split = lo + (hi - lo) * 0.5;
            if !(split > lo && split < hi) {
                return;
            }
            let mut m = 0;
            for j in 0..n {
                if photons[j].pos[axis] < split {
                    photons.swap(j, m);
                    m += 1;
                }
            }
            if (m == 0 || m == n) && photons.iter().all(|p| p.pos == photons[0].pos) {
                return;
            }
            let (lc, hc) = cell.split(axis, split);
            let (lp, rp) = photons.split_at_mut(m);
            reference(lp, first, lc, depth + 1, leaf, nodes);
            let right = nodes.len();
            reference(rp, first + m, hc, depth + 1, leaf, nodes);
            nodes[me] = KdNode::interior(axis, split, right);
        }
        for photons in [synthetic::on_surfaces(150_000, 2), synthetic::clustered(100_000, 3, 5)] {
            let tree = build(photons.clone(), &Params::default());
            tree.validate().unwrap();
            let mut want = photons;
            let mut nodes = Vec::new();
            let bounds = Bounds::of_points(want.iter().map(MapPhoton::position));
            reference(&mut want, 0, bounds, 1, Params::default().leaf_size, &mut nodes);
            assert_eq!(tree.nodes(), &nodes[..]);
            assert_eq!(tree.photons().to_vec(), want);
        }
    }

    #[test]
    fn clusters_make_it_deeper_than_median() {
        let photons = synthetic::clustered(50_000, 3, 7);
        let mid = build(photons.clone(), &Params::default());
        let med = crate::systems::photon_tree::median::build(photons, &Default::default());
        mid.validate().unwrap();
        assert!(mid.depth() > med.depth(), "midpoint {} vs median {}", mid.depth(), med.depth());
        assert!(mid.depth() <= MAX_DEPTH);
    }
}

impl crate::render::photon_maps::TreeVariant for Params {
    fn build_tree(&self, photons: Vec<MapPhoton>) -> Box<dyn crate::photon_map::PhotonTree> {
        Box::new(build(photons, self))
    }
}
