//! `merge_sum`: the seed's irradiance-cache photon merge (seed paper §3.3). A new global
//! photon that already has enough similar kept photons around it is not stored: its
//! power is shared among them, weighted by closeness (w ∝ 1 − d/r, the cone filter of
//! Jensen 2001 Eq. 7.7, normalised to sum to one). The seed: "instead of simply storing
//! a photon, it has to search for neighbors … this precomputation pays off in both
//! using less memory and having shorter render times"; and since it sums instead of
//! averaging (Ward), it must be "pickier about which photons are valid (more photons,
//! smaller radius)".
//!
//! The kept photons saturate at about `min_neighbors` per disc of radius `radius`, so
//! in bright, dense regions the map stops growing while the power stays exact: the
//! memory saving grows with the photon count (seed Table 3: 2 % at 500 k photons,
//! 53 % at 5 M). Similarity is judged against each kept photon's power *as cast*, so a
//! kept photon that has absorbed many others still accepts more.
use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};

use crate::render::merge_grid::MergeGrid;
use crate::render::merge_pass::{MergeStats, Similarity, WorkPhoton, install_rule};
use crate::ecs::{PlanContext, StageSystem};

#[derive(Clone, Debug, Serialize, Deserialize, Resource)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Merge radius, scene units.
    pub radius: f32,
    /// Similar kept photons needed within the radius before a new photon is merged.
    pub min_neighbors: usize,
    /// Largest angle between the two surface normals, degrees.
    pub max_normal_angle_deg: f32,
    /// Largest ratio between the two photons' mean powers.
    pub max_power_ratio: f32,
}

impl Default for Params {
    fn default() -> Self {
        Params { radius: 0.02, min_neighbors: 8, max_normal_angle_deg: 10.0, max_power_ratio: 2.0 }
    }
}

impl Params {
    pub fn similarity(&self) -> Similarity {
        Similarity::new(self.radius, self.min_neighbors, self.max_normal_angle_deg, self.max_power_ratio)
    }
}

/// The rule over photons in order (see the module docs).
pub fn merge(work: &mut [WorkPhoton], sim: &Similarity) -> MergeStats {
    let mut grid = MergeGrid::new(2.0 * sim.radius);
    let mut stats = MergeStats::default();
    let mut near: Vec<(u32, f32)> = Vec::new();
    for i in 0..work.len() {
        let new = work[i];
        near.clear();
        grid.for_each_candidate(new.position, sim.radius, |j| {
            let kept = &work[j as usize];
            let d2 = kept.position.distance_squared(new.position);
            stats.tested += 1;
            if sim.accepts(kept, kept.cast_mean as f64, &new, d2) {
                near.push((j, d2.sqrt()));
            }
        });
        if near.len() < sim.min_neighbors {
            grid.insert(i as u32, new.position);
            stats.kept += 1;
            continue;
        }
        let w = |d: f32| (1.0 - d / sim.radius.max(f32::MIN_POSITIVE)).max(0.0) as f64;
        let total: f64 = near.iter().map(|&(_, d)| w(d)).sum();
        for &(j, d) in &near {
            // All at exactly the radius: share equally.
            let share = if total > 0.0 { w(d) / total } else { 1.0 / near.len() as f64 };
            work[j as usize].power += new.power * share;
        }
        work[i].alive = false;
        stats.merged += 1;
    }
    stats.grid_bytes = grid.memory_bytes() as u64;
    stats
}

impl StageSystem for Params {
    /// The merge radius is in scene units: it scales with the scene.
    fn set_budget(&mut self, budget: &crate::ecs::SuiteBudget) {
        self.radius = Params::default().radius * budget.scale;
    }
    fn skip_reason(&self, ctx: &PlanContext) -> Option<String> {
        crate::render::photon_maps::photon_consumer_skip_reason(ctx)
    }
    fn install(&self, world: &mut World, schedule: &mut Schedule) {
        world.insert_resource(self.clone());
        install_rule(schedule, self.similarity(), merge, "merge_sum");
    }
}

#[cfg(test)]
mod tests {
    use crate::render::merge_pass::test_util::*;
    use crate::render::merge_pass::{Similarity, power_by_class};
    use super::*;
    use glam::{DVec3, Vec3};

    fn photon(x: f32, power: f32) -> WorkPhoton {
        photon_at(Vec3::new(x, 0.0, 0.0), Vec3::splat(power))
    }

    #[test]
    fn distributes_by_one_minus_d_over_r() {
        // Kept photons at distance 0.25, 0.5 and 1.5 (outside) of the fourth, r = 1.
        let mut w = vec![photon(0.25, 1.0), photon(-0.5, 1.0), photon(1.5, 1.0), photon(0.0, 1.5)];
        let s = merge(&mut w, &Similarity::new(1.0, 2, 10.0, 2.0));
        assert_eq!((s.merged, s.kept), (1, 3));
        assert!(!w[3].alive);
        // Weights 0.75 and 0.5, normalised: 0.6 and 0.4 of 1.5.
        assert_close(w[0].power, DVec3::splat(1.0 + 0.9), "nearer");
        assert_close(w[1].power, DVec3::splat(1.0 + 0.6), "farther");
        assert_close(w[2].power, DVec3::splat(1.0), "outside");
        // Not enough neighbours, or too different a power: kept.
        let mut w = vec![photon(0.25, 1.0), photon(-0.5, 1.0), photon(0.0, 2.5)];
        assert_eq!(merge(&mut w, &Similarity::new(1.0, 2, 10.0, 2.0)).merged, 0);
        let mut w = vec![photon(0.25, 1.0), photon(0.0, 1.0)];
        assert_eq!(merge(&mut w, &Similarity::new(1.0, 2, 10.0, 2.0)).merged, 0);
    }

    #[test]
    fn conserves_power_per_class_and_never_crosses_surfaces() {
        let mut work = corner(20_000, 1);
        let (before, surf_before) = (power_by_class(&work), power_by_surface(&work));
        let s = merge(&mut work, &Similarity::new(0.02, 4, 10.0, 2.0));
        assert!(s.merged > 4_000, "the test must actually merge: {s:?}");
        assert_eq!(s.merged + s.kept, work.len() as u64);
        assert_eq!(work.iter().filter(|w| w.alive).count() as u64, s.kept);
        let (after, surf_after) = (power_by_class(&work), power_by_surface(&work));
        assert_eq!(before.keys().collect::<Vec<_>>(), after.keys().collect::<Vec<_>>());
        for (k, v) in &before {
            assert_close(after[k], *v, "class total");
        }
        for (k, v) in &surf_before {
            assert_close(surf_after[k], *v, "surface total");
        }
        // Kept photons never moved off their surface.
        assert!(work.iter().filter(|w| w.alive).all(|w| if w.normal.z > 0.5 { w.position.z == 0.0 } else { w.position.x == 0.0 }));
    }

    #[test]
    fn is_deterministic() {
        let (mut a, mut b) = (corner(3000, 2), corner(3000, 2));
        let sim = Similarity::new(0.03, 3, 10.0, 2.0);
        assert_eq!(merge(&mut a, &sim), merge(&mut b, &sim));
        assert!(a.iter().zip(&b).all(|(x, y)| x.alive == y.alive && x.power == y.power));
    }
}
