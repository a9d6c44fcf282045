//! `final_gather`: photon mapping with a final gather (Jensen 1996 §3; Jensen 2001 §9.3;
//! after Reichert's and Ward's gathering). At the first diffuse hit: emitted + direct
//! light by shadow rays + caustic map + indirect light from N cosine-distributed gather
//! rays, each reading the global map (and caustic map) where it lands. Mirror and glossy
//! lobes are followed by ray tracing, both from the camera and from gather rays.
use bevy_ecs::prelude::*;
use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::ecs::{Counters, Hit, Pixel, Radiance, RayCounters, RunSettings, SceneRes, StageSystem, progress_bar};
use crate::geometry::{Ray, offset_ray_origin};
use crate::photon_map::GatherScratch;
use crate::render::photon_lookup::PhotonLookup;
use crate::render::photon_maps::{GatherRes, Kernel, PhotonMaps};
use crate::render::shadow_classify::ShadowClassifier;
use crate::render::shadow_rays_image::ShadowShading;
use crate::render::{direct_light_tested, shade_pixels};
use crate::sampling::{Frame, Rng, cosine_hemisphere};
use crate::scene::Scene;

/// Why gather rays are left out of a scene without diffuse interreflection.
pub const NO_INTERREFLECTION: &str =
    "no diffuse surface can light another (no specular surface, all diffuse faces in one plane): the indirect diffuse term is zero";

#[derive(Clone, Debug, Serialize, Deserialize, Resource)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Camera samples per pixel.
    pub spp: u32,
    /// Shadow rays per shading point (first hit).
    pub shadow_samples: u32,
    /// Gather rays per first diffuse hit.
    pub gather_rays: u32,
    /// Maximum mirror/glossy bounces from the camera.
    pub max_depth: u32,
    /// Mirror bounces a gather ray may take before it must land on a diffuse surface.
    pub gather_specular_depth: u32,
    /// Density-estimation kernel.
    pub kernel: Kernel,
    /// Set by the plan, never by the experiment: the scene has no diffuse
    /// interreflection ([`crate::scene::needs`]), so the indirect diffuse term (gather
    /// rays, global map) is exactly zero and is not computed.
    #[serde(skip)]
    pub skip_indirect: bool,
}

impl Default for Params {
    fn default() -> Self {
        Params { spp: 4, shadow_samples: 2, gather_rays: 16, max_depth: 16, gather_specular_depth: 4, kernel: Kernel::Box, skip_indirect: false }
    }
}

impl StageSystem for Params {
    /// Gather rays read the global map's full estimate wherever they land, which holds
    /// light only where diffuse surfaces light each other or specular surfaces are lit
    /// (caustic paths); the first hit reads the caustic map; the shadow rays of the first
    /// hit consult the shadow test.
    fn capabilities(&self, scene: &crate::scene::Scene) -> crate::ecs::Capabilities {
        let f = &scene.features;
        let reads_maps = crate::ecs::MapReads { global: f.diffuse_interreflection || f.caustic_reachable, global_first_hit_only: false, caustic: f.caustic_reachable };
        crate::ecs::Capabilities { reads_maps, consults_shadow_test: true, ..Default::default() }
    }
    fn set_budget(&mut self, budget: &crate::ecs::SuiteBudget) {
        (self.spp, self.shadow_samples, self.gather_rays) = (budget.spp, 2, 16);
    }
    fn partial_skips(&self, ctx: &crate::ecs::PlanContext) -> Vec<(String, String)> {
        if ctx.scene.features.diffuse_interreflection {
            return Vec::new();
        }
        let what = if self.gather_rays > 0 { "gather rays" } else { "global map lookups" };
        vec![(what.into(), NO_INTERREFLECTION.into())]
    }
    fn install(&self, world: &mut World, schedule: &mut Schedule) {
        let mut p = self.clone();
        p.skip_indirect = !world.resource::<SceneRes>().0.features.diffuse_interreflection;
        world.insert_resource(p);
        schedule.add_systems(shade);
    }
}

#[allow(clippy::too_many_arguments)]
fn shade(
    mut q: Query<(&Pixel, &Hit, &mut Radiance)>,
    scene: Res<SceneRes>,
    settings: Res<RunSettings>,
    params: Res<Params>,
    maps: Option<Res<PhotonMaps>>,
    gather: Option<Res<GatherRes>>,
    mut counters: ResMut<Counters>,
    mut shadow: ShadowShading,
) {
    let lookup = PhotonLookup::new(maps.as_deref(), gather.as_deref(), params.kernel);
    let scene = &scene.0;
    let classifier = shadow.classifier(maps.as_deref(), gather.as_deref(), scene.lights.num_lights);
    let marks = shadow.marks(&settings);
    let pb = progress_bar(settings.progress, settings.height as u64, "shade");
    let c = shade_pixels(q.reborrow(), scene, &settings, params.spp, pb.as_ref(), |s, rng, c| {
        thread_local!(static SCRATCH: std::cell::RefCell<GatherScratch> = std::cell::RefCell::new(GatherScratch::new()));
        let before = c.shadow_rays;
        let l = SCRATCH.with(|sc| radiance(scene, &params, &lookup, &classifier, s.ray, s.hit.copied(), rng, &mut sc.borrow_mut(), c));
        if let Some(m) = marks.as_ref() {
            m.mark(s.pixel, c.shadow_rays > before);
        }
        l
    });
    c.record(&mut counters);
    shadow.finish(marks, q.iter().map(|(p, _, r)| (p, r)));
}

/// Outgoing diffuse radiance where a gather ray lands, from the maps (following up to
/// `gather_specular_depth` mirror bounces first). Emission is not counted: the direct
/// light of the gathering point was already computed with shadow rays.
#[allow(clippy::too_many_arguments)]
fn gathered(
    scene: &Scene,
    params: &Params,
    lookup: &PhotonLookup,
    shadow: &ShadowClassifier,
    mut ray: Ray,
    rng: &mut Rng,
    scratch: &mut GatherScratch,
    c: &mut RayCounters,
) -> Vec3 {
    let mut beta = Vec3::ONE;
    let mut l = Vec3::ZERO;
    for depth in 0..=params.gather_specular_depth {
        let Some(h) = crate::render::specular::trace_counted(scene, &ray, c) else { break };
        let bsdf = scene.bsdf(&h);
        if bsdf.has_diffuse() {
            // The global map holds all light that landed here, caustic paths included
            // (one lookup per gather ray, as in Jensen 2001 §9.3).
            l += beta * lookup.global(h.p, h.ng, bsdf.kd, false, scratch, c);
            if !lookup.global_has_direct {
                l += beta * direct_light_tested(scene, h.p, h.ng, &bsdf, 1, shadow, rng, c);
            }
        }
        if !bsdf.has_specular() || depth == params.gather_specular_depth {
            break;
        }
        // Follow the mirror / glossy lobe only (the diffuse lobe is estimated above).
        let Some(next) = crate::render::specular::specular_bounce(&ray, &h, &bsdf, &mut beta, rng) else { break };
        ray = next;
    }
    l
}

#[allow(clippy::too_many_arguments)]
pub fn radiance(
    scene: &Scene,
    params: &Params,
    lookup: &PhotonLookup,
    shadow: &ShadowClassifier,
    mut ray: Ray,
    mut hit: Option<crate::geometry::Hit>,
    rng: &mut Rng,
    scratch: &mut GatherScratch,
    c: &mut RayCounters,
) -> Vec3 {
    let mut l = Vec3::ZERO;
    let mut beta = Vec3::ONE;
    for depth in 0..=params.max_depth {
        let Some(h) = hit else {
            l += beta * scene.background;
            break;
        };
        l += beta * scene.emitted(&h);
        let bsdf = scene.bsdf(&h);
        if bsdf.has_diffuse() {
            l += beta * direct_light_tested(scene, h.p, h.ng, &bsdf, params.shadow_samples, shadow, rng, c);
            if params.skip_indirect {
                // No diffuse point sees another: the indirect diffuse term is zero.
                l += beta * lookup.caustic(h.p, h.ng, bsdf.kd, scratch, c);
            } else if params.gather_rays > 0 {
                l += beta * lookup.caustic(h.p, h.ng, bsdf.kd, scratch, c);
                // Cosine-distributed gather rays: f·cos/pdf = kd for each, so the
                // indirect estimate is kd · mean(L_gathered); strata over the square
                // keep the gather rays spread out.
                let frame = Frame::from_normal(h.ng);
                let o = offset_ray_origin(h.p, h.ng);
                let n = params.gather_rays;
                let side = (n as f32).sqrt().ceil() as u32;
                let mut sum = Vec3::ZERO;
                for i in 0..n {
                    let (sx, sy) = ((i % side) as f32, (i / side) as f32);
                    let rows = n.div_ceil(side) as f32;
                    let u = glam::Vec2::new((sx + rng.f32()) / side as f32, (sy + rng.f32()) / rows);
                    let wi = frame.to_world(cosine_hemisphere(u)).normalize_or(h.ng);
                    sum += gathered(scene, params, lookup, shadow, Ray::new(o, wi), rng, scratch, c);
                }
                l += beta * bsdf.kd * sum / n as f32;
            } else {
                l += beta * lookup.first_hit(h.p, h.ng, bsdf.kd, scratch, c);
            }
        }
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
