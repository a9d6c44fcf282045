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
//! Built sequentially: its node count is data-dependent, and as the baseline it should
//! stay the simple algorithm.

use serde::{Deserialize, Serialize};

use crate::photon_map::photon::drop_non_finite;
use crate::photon_map::tree::MAX_DEPTH;
use crate::photon_map::{Bounds, BucketKdTree, KdNode, MapPhoton};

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

/// Builds the tree; photons with non-finite positions are dropped (see
/// [`drop_non_finite`]).
pub fn build(mut photons: Vec<MapPhoton>, params: &Params) -> BucketKdTree {
    drop_non_finite(&mut photons);
    assert!(photons.len() <= u32::MAX as usize, "more than 2^32 photons");
    let leaf = params.leaf_size.clamp(1, KdNode::MAX_INDEX);
    if photons.is_empty() {
        return BucketKdTree::from_parts("midpoint", photons, Vec::new(), Bounds::EMPTY, 0);
    }
    let bounds = Bounds::of_points(photons.iter().map(MapPhoton::position));
    let mut b = Builder { leaf, nodes: Vec::with_capacity(2 * photons.len() / leaf + 1), depth: 0 };
    b.cell(&mut photons, 0, bounds, 1);
    let Builder { nodes, depth, .. } = b;
    BucketKdTree::from_parts("midpoint", photons, nodes, bounds, depth)
}

struct Builder {
    leaf: usize,
    nodes: Vec<KdNode>,
    depth: usize,
}

impl Builder {
    fn cell(&mut self, photons: &mut [MapPhoton], first: usize, cell: Bounds, depth: usize) {
        let n = photons.len();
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
        // Photons below the plane to the front (left: < split, right: >= split).
        let mut m = 0;
        for j in 0..n {
            if photons[j].pos[axis] < split {
                photons.swap(j, m);
                m += 1;
            }
        }
        if (m == 0 || m == n) && all_coincident(photons) {
            return;
        }
        let (lc, hc) = cell.split(axis, split);
        let (lp, rp) = photons.split_at_mut(m);
        self.cell(lp, first, lc, depth + 1);
        let right = self.nodes.len();
        self.cell(rp, first + m, hc, depth + 1);
        self.nodes[me] = KdNode::interior(axis, split, right);
    }
}

fn all_coincident(photons: &[MapPhoton]) -> bool {
    photons.split_first().is_none_or(|(a, rest)| rest.iter().all(|p| p.pos == a.pos))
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
    fn clusters_make_it_deeper_than_median() {
        let photons = synthetic::clustered(50_000, 3, 7);
        let mid = build(photons.clone(), &Params::default());
        let med = crate::systems::photon_tree::median::build(photons, &Default::default());
        mid.validate().unwrap();
        assert!(mid.depth() > med.depth(), "midpoint {} vs median {}", mid.depth(), med.depth());
        assert!(mid.depth() <= MAX_DEPTH);
    }
}

impl crate::ecs::StageSystem for Params {
    fn skip_reason(&self, ctx: &crate::ecs::PlanContext) -> Option<String> {
        crate::render::photon_maps::photon_consumer_skip_reason(ctx)
    }
    fn install(&self, world: &mut bevy_ecs::world::World, schedule: &mut bevy_ecs::schedule::Schedule) {
        let p = self.clone();
        let builder = crate::render::photon_maps::TreeBuilder(std::sync::Arc::new(move |photons| Box::new(build(photons, &p))));
        crate::render::photon_maps::install_tree_builder(world, schedule, builder);
    }
}
