//! `radiance_photons`: precomputed radiance photons (Christensen 1999, "Faster Photon Map
//! Global Illumination"). The cache stage picks a fixed fraction of the global photons
//! and spawns a [`CacheEntry`] at each; once the global tree exists the photon-tree stage
//! estimates their irradiance and builds a tree over them
//! ([`build_radiance_cache`](crate::render::radiance_cache::build_radiance_cache)); at
//! shading time every global-map read (final-gather hits, and the direct visualisation
//! of `photon_direct_vis`) takes the nearest entry with a compatible normal instead of a
//! k-nearest density estimate. See `src/render/radiance_cache.rs` for the method.
//!
//! The entries are chosen without randomness: the j-th eligible photon in spawn order
//! is taken when ⌊(j+1)·f⌋ > ⌊j·f⌋, which takes exactly ⌊n·f⌋ of n, evenly through
//! the order. Photon order is random in space (each photon its own random path), so
//! this is a uniform subsample of the photon density, as Christensen's "every fourth".
use bevy_ecs::prelude::*;
use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::ecs::{CacheEntry, Caustic, Global, Photon, PlanContext, ShadowPhoton, Stage, StageSystem};
use crate::render::photon_maps::Kernel;
use crate::render::radiance_cache::RadianceCacheRequest;

#[derive(Clone, Debug, Serialize, Deserialize, Resource)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Fraction of the global photons that become radiance photons (Christensen: 1/4;
    /// smaller is faster to precompute and blurrier).
    pub fraction: f32,
    /// Largest distance from a lookup to its entry, scene units; farther lookups fall
    /// back to the full density estimate.
    pub lookup_radius: f32,
    /// Largest angle between the lookup normal and the entry's normal, degrees.
    pub max_normal_angle_deg: f32,
    /// Kernel of the precomputed density estimate.
    pub kernel: Kernel,
    /// Also precompute entries without the direct photons, for shaders that read the
    /// global map that way (`photon_direct_vis`, `final_gather` with `gather_rays: 0`);
    /// without them those reads fall back to the full estimate. Off by default: where
    /// direct photons dominate, that estimate costs far more than the full one.
    pub indirect_entries: bool,
}

impl Default for Params {
    fn default() -> Self {
        Params { fraction: 0.125, lookup_radius: 0.25, max_normal_angle_deg: 45.0, kernel: Kernel::Box, indirect_entries: false }
    }
}

/// Indices `j < n` the rule of the module docs takes for fraction `f`.
pub fn chosen(j: u64, f: f64) -> bool {
    ((j + 1) as f64 * f).floor() > (j as f64 * f).floor()
}

fn select(world: &mut World) {
    let f = world.resource::<Params>().fraction.clamp(0.0, 1.0) as f64;
    let mut q = world.query_filtered::<&Photon, (With<Global>, Without<Caustic>, Without<ShadowPhoton>)>();
    let entries: Vec<CacheEntry> = q
        .iter(world)
        .enumerate()
        .filter(|(j, _)| chosen(*j as u64, f))
        .map(|(_, p)| CacheEntry { position: p.position, normal: p.normal, irradiance: Vec3::ZERO, irradiance_indirect: Vec3::ZERO })
        .collect();
    world.spawn_batch(entries);
}

impl StageSystem for Params {
    fn skip_reason(&self, ctx: &PlanContext) -> Option<String> {
        crate::render::photon_maps::photon_consumer_skip_reason(ctx)
    }
    fn install(&self, world: &mut World, schedule: &mut Schedule) {
        world.insert_resource(self.clone());
        world.insert_resource(RadianceCacheRequest {
            kernel: self.kernel,
            lookup_radius: self.lookup_radius,
            min_cos: self.max_normal_angle_deg.clamp(0.0, 180.0).to_radians().cos(),
            indirect_entries: self.indirect_entries,
        });
        schedule.add_systems(select.in_set(Stage::Cache));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn takes_exactly_the_fraction_evenly() {
        for (n, f) in [(1000u64, 0.125), (999, 0.25), (10, 1.0), (10, 0.0), (7, 0.5)] {
            let taken: Vec<u64> = (0..n).filter(|&j| chosen(j, f)).collect();
            assert_eq!(taken.len() as u64, (n as f64 * f).floor() as u64, "n {n} f {f}");
            // Gaps between taken indices differ by at most one.
            let gaps: Vec<u64> = taken.windows(2).map(|w| w[1] - w[0]).collect();
            if let (Some(lo), Some(hi)) = (gaps.iter().min(), gaps.iter().max()) {
                assert!(hi - lo <= 1, "{gaps:?}");
            }
        }
    }
}
