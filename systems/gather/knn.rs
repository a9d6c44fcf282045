//! k-nearest-neighbour gathering, the seed's proposed future work (seed paper §5): the
//! `k` nearest accepted photons within `max_radius`, found in one traversal with a
//! bounded max-heap (Jensen 2001, §6.4). The estimate divides by the disc through the
//! k-th photon, r² = its squared distance (Jensen 2001, Eq. 7.6); with fewer than `k`
//! photons inside `max_radius`, by the whole search disc, `max_radius²`.

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::photon_map::{GatherScratch, Gathered, PhotonFilter, PhotonTree, QueryStats};

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Photons wanted (seed: 50).
    pub k: usize,
    /// Search radius limit, scene units; 0 = automatic: 4× the radius of a disc holding
    /// `k` photons at the map's mean density.
    pub max_radius: f32,
}

impl Default for Params {
    fn default() -> Self {
        Params { k: 50, max_radius: 0.0 }
    }
}

pub fn gather<'s>(
    tree: &dyn PhotonTree,
    q: Vec3,
    filter: &PhotonFilter,
    params: &Params,
    scratch: &'s mut GatherScratch,
    stats: &mut QueryStats,
) -> Gathered<'s> {
    let max_r2 = params.max_radius.max(0.0).powi(2);
    let heap = &mut scratch.heap;
    tree.knn(q, params.k, max_r2, filter, heap, stats);
    let r2 = if params.k > 0 && heap.is_full() { heap.max_dist2() } else { max_r2 };
    Gathered { photons: heap.as_slice(), r2 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::photon_map::{brute, synthetic};
    use crate::systems::photon_tree::{left_balanced, median};

    #[test]
    fn matches_brute_force_and_reports_kth_radius() {
        let photons = synthetic::on_surfaces(20_000, 3);
        let trees: Vec<Box<dyn PhotonTree>> =
            vec![Box::new(median::build(photons.clone(), &Default::default())), Box::new(left_balanced::build(photons, &Default::default()))];
        let mut scratch = GatherScratch::new();
        let mut stats = QueryStats::default();
        let mut rng = synthetic::Rng::new(4);
        let params = Params { k: 50, max_radius: 0.15 };
        let mut partial = 0;
        for tree in &trees {
            for _ in 0..200 {
                let (q, n) = synthetic::surface_point(&mut rng);
                let filter = PhotonFilter::ALL.with_normal(n, 0.7);
                let g = gather(tree.as_ref(), q, &filter, &params, &mut scratch, &mut stats);
                let want = brute::knn_dist2(tree.photons(), q, 50, 0.15 * 0.15, &filter);
                let mut got: Vec<f32> = g.photons.iter().map(|p| p.dist2).collect();
                got.sort_by(f32::total_cmp);
                assert_eq!(got, want);
                if want.len() == 50 {
                    assert_eq!(g.r2, want[49]);
                } else {
                    partial += 1;
                    assert_eq!(g.r2, 0.15 * 0.15);
                }
            }
        }
        assert!(partial > 0 && partial < 400, "both cases exercised: {partial}");
    }
}

impl crate::render::photon_maps::Gatherer for Params {
    fn gather<'s>(&self, tree: &dyn PhotonTree, q: Vec3, filter: &PhotonFilter, scratch: &'s mut GatherScratch, stats: &mut QueryStats) -> Gathered<'s> {
        gather(tree, q, filter, self, scratch, stats)
    }
    fn resolved(&self, density: f64) -> std::sync::Arc<dyn crate::render::photon_maps::Gatherer> {
        let mut p = self.clone();
        if !(p.max_radius > 0.0) {
            p.max_radius = 4.0 * crate::render::photon_maps::k_radius(p.k, density);
        }
        std::sync::Arc::new(p)
    }
    fn describe(&self) -> String {
        format!("knn k {}, max_radius {:.4}", self.k, self.max_radius)
    }
}

crate::gather_variant!(Params);
