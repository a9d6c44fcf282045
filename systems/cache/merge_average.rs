//! `merge_average`: Ward's variant of the photon merge (Ward, Rubinstein & Clear 1988,
//! "A Ray Tracing Solution for Diffuse Interreflection": one cached record stands for
//! its neighbourhood; seed paper §3.3: "he averages the energy into one sample point").
//! A new global photon with enough similar kept entries around it (the same test as
//! `merge_sum`) is folded into the *nearest* of them: the entry's power becomes the sum,
//! its position the power-weighted mean of the two, its normal and direction the
//! normalised power-weighted means. Power is only ever moved, so the map's total power
//! is exactly what was cast (tested); the photon's position error is at most the merge
//! radius, the same blur a density estimate of that radius already makes.
//!
//! Similarity is judged against the entry's mean power per merged photon, so an entry
//! that has absorbed many photons still accepts photons like its first one. A mean of
//! points on a plane stays on the plane; on a curved surface it sinks below it by at
//! most r²/(2R) for curvature radius R.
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
    /// Similar kept entries needed within the radius before a new photon is merged.
    pub min_neighbors: usize,
    /// Largest angle between the two surface normals, degrees.
    pub max_normal_angle_deg: f32,
    /// Largest ratio between the photon's mean power and the entry's mean per photon.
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

#[inline]
fn mean(v: glam::DVec3) -> f64 {
    v.element_sum() / 3.0
}

/// The rule over photons in order (see the module docs).
pub fn merge(work: &mut [WorkPhoton], sim: &Similarity) -> MergeStats {
    let mut grid = MergeGrid::new(2.0 * sim.radius);
    let mut stats = MergeStats::default();
    for i in 0..work.len() {
        let new = work[i];
        let (mut similar, mut nearest) = (0usize, None::<(f32, u32)>);
        grid.for_each_candidate(new.position, sim.radius, |j| {
            let kept = &work[j as usize];
            let d2 = kept.position.distance_squared(new.position);
            stats.tested += 1;
            if sim.accepts(kept, mean(kept.power) / kept.count as f64, &new, d2) {
                similar += 1;
                // Ties go to the earlier entry, whatever order the cells are visited in.
                if nearest.is_none_or(|(bd, bj)| (d2, j) < (bd, bj)) {
                    nearest = Some((d2, j));
                }
            }
        });
        let Some((_, j)) = nearest.filter(|_| similar >= sim.min_neighbors) else {
            grid.insert(i as u32, new.position);
            stats.kept += 1;
            continue;
        };
        let e = &mut work[j as usize];
        let (we, wn) = (mean(e.power), mean(new.power));
        let total = we + wn;
        let (a, b) = if total > 0.0 { (we / total, wn / total) } else { (0.5, 0.5) };
        let lerp = |x: glam::Vec3, y: glam::Vec3| (x.as_dvec3() * a + y.as_dvec3() * b).as_vec3();
        let old = e.position;
        e.position = lerp(e.position, new.position);
        e.normal = lerp(e.normal, new.normal).normalize_or(e.normal);
        e.direction = lerp(e.direction, new.direction).normalize_or(e.direction);
        e.power += new.power;
        e.count += 1;
        let moved_to = e.position;
        grid.relocate(j, old, moved_to);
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
        install_rule(schedule, self.similarity(), merge, "merge_average");
    }
}

#[cfg(test)]
mod tests {
    use crate::render::merge_pass::test_util::*;
    use crate::render::merge_pass::{Similarity, power_by_class};
    use super::*;
    use glam::{DVec3, Vec3};

    fn photon(p: Vec3, power: Vec3) -> WorkPhoton {
        photon_at(p, power)
    }

    #[test]
    fn folds_into_the_nearest_entry_at_the_power_weighted_mean() {
        let mut w = vec![
            photon(Vec3::new(0.0, 0.0, 0.0), Vec3::splat(1.0)),
            photon(Vec3::new(0.9, 0.0, 0.0), Vec3::splat(1.0)),
            photon(Vec3::new(0.3, 0.0, 0.0), Vec3::new(1.5, 1.5, 3.0)),
        ];
        let s = merge(&mut w, &Similarity::new(1.0, 2, 10.0, 2.0));
        assert_eq!((s.merged, s.kept), (1, 2));
        assert!(!w[2].alive && w[1].power == DVec3::splat(1.0));
        assert_eq!(w[0].power, DVec3::new(2.5, 2.5, 4.0));
        // Weights: mean power 1 and 2 → the mean sits 2/3 of the way to the new photon.
        assert!((w[0].position.x - 0.2).abs() < 1e-6, "{}", w[0].position);
        assert_eq!(w[0].count, 2);
    }

    #[test]
    fn conserves_power_and_never_crosses_surfaces() {
        let mut work = corner(20_000, 3);
        let (before, surf_before) = (power_by_class(&work), power_by_surface(&work));
        let s = merge(&mut work, &Similarity::new(0.02, 4, 10.0, 2.0));
        assert!(s.merged > 4_000, "the test must actually merge: {s:?}");
        assert_eq!(s.merged + s.kept, work.len() as u64);
        let (after, surf_after) = (power_by_class(&work), power_by_surface(&work));
        for (k, v) in &before {
            assert_close(after[k], *v, "class total");
        }
        for (k, v) in &surf_before {
            assert_close(surf_after[k], *v, "surface total");
        }
        // Every entry stayed on its plane (means of points on a plane), with its normal.
        for w in work.iter().filter(|w| w.alive) {
            if w.normal.z > 0.5 {
                assert!(w.position.z == 0.0 && w.normal.dot(Vec3::Z) > 1.0 - 1e-6, "{w:?}");
            } else {
                assert!(w.position.x == 0.0 && w.normal.dot(Vec3::X) > 1.0 - 1e-6, "{w:?}");
            }
        }
        // Each merged photon is accounted for in exactly one entry.
        assert_eq!(work.iter().filter(|w| w.alive).map(|w| w.count as u64).sum::<u64>(), work.len() as u64);
    }
}
