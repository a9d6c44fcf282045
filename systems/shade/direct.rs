//! `direct`: Whitted-style ray tracing (Whitted 1980) with soft shadows from area lights —
//! the seed's ray tracer without its 0.1 ambient term: emitted light + direct light by N
//! stratified shadow rays + mirror recursion (glossy lobes: one sampled reflection).
//! No indirect diffuse light, so it is darker than the references by design.
use bevy_ecs::prelude::*;
use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::ecs::{Counters, Hit, Pixel, Radiance, RayCounters, RunSettings, SceneRes, StageSystem, progress_bar};
use crate::geometry::Ray;
use crate::render::{direct_light, shade_pixels};
use crate::sampling::Rng;
use crate::scene::Scene;

#[derive(Clone, Debug, Serialize, Deserialize, Resource)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Camera samples per pixel.
    pub spp: u32,
    /// Shadow rays per shading point (stratified over the lights).
    pub shadow_samples: u32,
    /// Maximum mirror bounces.
    pub max_depth: u32,
}

impl Default for Params {
    fn default() -> Self {
        Params { spp: 4, shadow_samples: 4, max_depth: 16 }
    }
}

impl StageSystem for Params {
    fn set_budget(&mut self, budget: &crate::ecs::SuiteBudget) {
        (self.spp, self.shadow_samples) = (budget.spp, 2);
    }
    fn sits_out(&self, suite: crate::ecs::Suite) -> Option<&'static str> {
        (suite == crate::ecs::Suite::Furnace).then_some("emission and direct light only: it has no answer for interreflection")
    }
    fn install(&self, world: &mut World, schedule: &mut Schedule) {
        world.insert_resource(self.clone());
        schedule.add_systems(shade_direct);
    }
}

fn shade_direct(
    q: Query<(&Pixel, &Hit, &mut Radiance)>,
    scene: Res<SceneRes>,
    settings: Res<RunSettings>,
    params: Res<Params>,
    mut counters: ResMut<Counters>,
) {
    let scene = &scene.0;
    let pb = progress_bar(settings.progress, settings.height as u64, "shade");
    let c = shade_pixels(q, scene, &settings, params.spp, pb.as_ref(), |s, rng, c| radiance(scene, &params, s.ray, s.hit.copied(), rng, c));
    c.record(&mut counters);
}

/// Radiance along a camera ray whose first hit is `hit`.
pub fn radiance(scene: &Scene, params: &Params, mut ray: Ray, mut hit: Option<crate::geometry::Hit>, rng: &mut Rng, c: &mut RayCounters) -> Vec3 {
    let mut l = Vec3::ZERO;
    let mut beta = Vec3::ONE;
    for depth in 0..=params.max_depth {
        let Some(h) = hit else {
            // Backdrop: seen directly or through mirrors only.
            l += beta * scene.background;
            break;
        };
        l += beta * scene.emitted(&h);
        let bsdf = scene.bsdf(&h);
        l += beta * direct_light(scene, h.p, h.ng, &bsdf, params.shadow_samples, rng, c);
        if !bsdf.has_specular() || depth == params.max_depth {
            break;
        }
        // Follow the mirror / glossy lobe only (the diffuse lobe is estimated above).
        let Some(next) = crate::render::specular::specular_bounce(&ray, &h, &bsdf, &mut beta, rng) else { break };
        ray = next;
        hit = crate::render::specular::trace_counted(scene, &ray, c);
    }
    l
}
