//! The seed's GatherPhotons: a radius query that starts at `radius` and grows it ×1.5
//! until at least `k` (accepted) photons lie inside or `max_radius` is reached. The
//! density estimate then divides by the final disc, π r² (Jensen 2001, Eq. 7.6), and
//! uses *every* photon inside it, so it may use many more than `k`.
//!
//! Each growth step re-runs the radius query (the seed's behaviour): the cost is a few
//! traversals where the initial radius is too small, which the `knn` variant avoids.

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::photon_map::{GatherScratch, Gathered, Neighbor, PhotonFilter, PhotonTree, QueryStats};

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Photons wanted (seed: 50).
    pub k: usize,
    /// Initial search radius, scene units; 0 = automatic: half the radius of a disc
    /// holding `k` photons at the map's mean density.
    pub radius: f32,
    /// The radius never grows past this; 0 = automatic: 4× that disc's radius.
    pub max_radius: f32,
}

impl Default for Params {
    fn default() -> Self {
        Params { k: 50, radius: 0.0, max_radius: 0.0 }
    }
}

/// Growth factor per step (the seed's).
pub const GROWTH: f32 = 1.5;

pub fn gather<'s>(
    tree: &dyn PhotonTree,
    q: Vec3,
    filter: &PhotonFilter,
    params: &Params,
    scratch: &'s mut GatherScratch,
    stats: &mut QueryStats,
) -> Gathered<'s> {
    let photons = tree.photons();
    let max_r = params.max_radius.max(0.0);
    let mut r = params.radius.max(0.0).min(max_r);
    let found = &mut scratch.found;
    loop {
        found.clear();
        if filter.is_all() {
            tree.for_each_within(q, r * r, stats, &mut |index, dist2| found.push(Neighbor { dist2, index }));
        } else {
            tree.for_each_within(q, r * r, stats, &mut |index, dist2| {
                if filter.accepts(&photons.photon(index as usize)) {
                    found.push(Neighbor { dist2, index });
                }
            });
        }
        if found.len() >= params.k || r >= max_r {
            break;
        }
        r = if r > 0.0 { (r * GROWTH).min(max_r) } else { max_r };
    }
    Gathered { photons: found, r2: r * r }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::photon_map::{MapPhoton, brute, synthetic};
    use crate::systems::photon_tree::median;

    #[test]
    fn finds_at_least_k_when_enough_exist() {
        let tree = median::build(synthetic::on_surfaces(20_000, 1), &Default::default());
        let params = Params { k: 50, radius: 0.001, max_radius: 2.0 };
        let mut scratch = GatherScratch::new();
        let mut stats = QueryStats::default();
        let mut rng = synthetic::Rng::new(2);
        for _ in 0..200 {
            let (q, n) = synthetic::surface_point(&mut rng);
            for filter in [PhotonFilter::ALL, PhotonFilter::ALL.with_normal(n, 0.7)] {
                let g = gather(&tree, q, &filter, &params, &mut scratch, &mut stats);
                assert!(g.len() >= 50, "{} photons at {q}", g.len());
                // Exactly the accepted photons within the final radius.
                let want = brute::within(tree.photons(), q, g.r2).into_iter().filter(|&(i, _)| filter.accepts(&tree.photons().photon(i as usize))).count();
                assert_eq!(g.len(), want);
                // The radius before the last growth step held fewer than k.
                let prev = (g.r2.sqrt() / GROWTH).powi(2);
                if g.r2.sqrt() > params.radius * 1.0001 {
                    let n_prev =
                        brute::within(tree.photons(), q, prev).into_iter().filter(|&(i, _)| filter.accepts(&tree.photons().photon(i as usize))).count();
                    assert!(n_prev < 50 + 2, "{n_prev} already inside r/1.5");
                }
                for p in g.photons {
                    assert!(filter.accepts(&tree.photons().photon(p.index as usize)));
                }
            }
        }
    }

    #[test]
    fn stops_at_max_radius_and_handles_zero_radius() {
        let tree = median::build(synthetic::uniform(100, 1), &Default::default());
        let mut scratch = GatherScratch::new();
        let mut stats = QueryStats::default();
        let params = Params { k: 1000, radius: 0.0, max_radius: 0.3 };
        let filter = PhotonFilter::ALL.with_flags(MapPhoton::FLAG_CAUSTIC, MapPhoton::FLAG_CAUSTIC);
        let g = gather(&tree, Vec3::splat(0.5), &filter, &params, &mut scratch, &mut stats);
        assert_eq!(g.r2, 0.3 * 0.3);
        assert!(g.len() < 100 && g.photons.iter().all(|p| p.dist2 <= g.r2));
    }
}

impl crate::render::photon_maps::Gatherer for Params {
    fn gather<'s>(&self, tree: &dyn PhotonTree, q: Vec3, filter: &PhotonFilter, scratch: &'s mut GatherScratch, stats: &mut QueryStats) -> Gathered<'s> {
        gather(tree, q, filter, self, scratch, stats)
    }
    fn resolved(&self, density: f64) -> std::sync::Arc<dyn crate::render::photon_maps::Gatherer> {
        let mut p = self.clone();
        let rk = crate::render::photon_maps::k_radius(p.k, density);
        if !(p.max_radius > 0.0) {
            p.max_radius = 4.0 * rk;
        }
        if !(p.radius > 0.0) {
            p.radius = (0.5 * rk).min(p.max_radius);
        }
        std::sync::Arc::new(p)
    }
    fn describe(&self) -> String {
        format!("radius_grow k {}, radius {:.4}, max_radius {:.4}", self.k, self.radius, self.max_radius)
    }
}

crate::gather_variant!(Params);
