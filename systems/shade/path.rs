//! `path`: a unidirectional path tracer (Kajiya 1986) with next-event estimation on the
//! diffuse lobe, multiple importance sampling by the power heuristic (Veach 1997, ch. 9)
//! and Russian roulette (Arvo & Kirk 1990). Unbiased for the seed's semantics: one-sided
//! emitters, a backdrop seen only directly or through specular bounces. Used to make
//! references and as the baseline every biased method is measured against.
use bevy_ecs::prelude::*;
use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::ecs::{Counters, Hit, Notes, Pixel, Radiance, RayCounters, RunSettings, SceneRes, StageSystem, par_rows, progress_bar};
use crate::geometry::{Ray, TraversalStats};
use crate::material::{Lobe, Transport};
use crate::render::direct_light_sources::environment_mis_weight;
use crate::render::{camera_sample, direct_light_mis, shade_pixels};
use crate::sampling::{Rng, power_heuristic};
use crate::scene::{Camera, Scene};

#[derive(Clone, Debug, Serialize, Deserialize, Resource)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Camera samples (paths) per pixel.
    pub spp: u32,
    /// Hard limit on path vertices (Russian roulette ends most paths far earlier).
    pub max_depth: u32,
    /// Bounces before Russian roulette starts.
    pub rr_depth: u32,
    /// Equal-time mode: when > 0, `spp` is ignored and the image is rendered in passes
    /// of one sample per pixel until this many seconds of shading have passed; the
    /// report's `spp_reached` counter says how many passes fitted (see [`progressive`]).
    pub seconds: f64,
}

impl Default for Params {
    fn default() -> Self {
        Params { spp: 64, max_depth: 256, rr_depth: 4, seconds: 0.0 }
    }
}

impl StageSystem for Params {
    fn set_budget(&mut self, budget: &crate::ecs::SuiteBudget) {
        self.spp = budget.spp;
    }
    /// A delta light is reached only by a shadow ray, and a shadow ray cannot pass a delta
    /// lobe: the caustics a point light makes through glass or in a mirror are missing.
    fn unsampled_transport(&self, scene: &Scene) -> Option<String> {
        let f = &scene.features;
        (f.has_delta_light && f.has_delta_lobe && f.has_diffuse).then(|| {
            "the caustics of the point, spot and directional lights (L S+ D paths through a mirror, smooth glass or smooth metal: no light sample passes a delta lobe and no BSDF sample reaches a delta light); those caustics are black in this image — a photon-mapping shader (sppm, final_gather) renders them".to_string()
        })
    }
    fn install(&self, world: &mut World, schedule: &mut Schedule) {
        world.insert_resource(self.clone());
        schedule.add_systems(shade_path);
    }
}

fn shade_path(
    q: Query<(&Pixel, &Hit, &mut Radiance)>,
    scene: Res<SceneRes>,
    settings: Res<RunSettings>,
    params: Res<Params>,
    mut counters: ResMut<Counters>,
    mut notes: ResMut<Notes>,
) {
    let scene = &scene.0;
    if params.seconds > 0.0 {
        let (c, passes, secs) = progressive(q, scene, &settings, &params);
        c.record(&mut counters);
        counters.add("spp_reached", passes as u64);
        notes.0.push(format!("equal-time path tracing: {passes} spp in {secs:.3} s (budget {} s)", params.seconds));
        return;
    }
    let pb = progress_bar(settings.progress, settings.height as u64, "shade");
    let c = shade_pixels(q, scene, &settings, params.spp, pb.as_ref(), |s, rng, c| radiance(scene, &params, s.ray, s.hit.copied(), rng, c));
    c.record(&mut counters);
}

/// Equal-time rendering (as in rustlight's equal-time comparisons): whole-image passes
/// of one sample per pixel, pass `s` drawing sample `s` of every pixel from the same
/// per-(pixel, sample) stream as [`shade_pixels`], summed in sample order. N passes
/// therefore give bit for bit the image of `spp: N`, only the stopping rule differs: a
/// new pass starts only if the mean pass time still fits in the budget (at least one
/// pass always runs), so runs overshoot the budget by less than one pass on average.
/// Returns the counters, the passes made and the seconds they took.
fn progressive(mut q: Query<(&Pixel, &Hit, &mut Radiance)>, scene: &Scene, settings: &RunSettings, params: &Params) -> (RayCounters, u32, f64) {
    let mut targets: Vec<(&Pixel, &Hit, Mut<Radiance>)> = q.iter_mut().collect();
    targets.sort_unstable_by_key(|t| *t.0);
    // Contiguous accumulators: (pixel, first hit, running sum).
    let mut acc: Vec<(Pixel, Hit, Vec3)> = targets.iter().map(|(p, h, _)| (**p, **h, Vec3::ZERO)).collect();
    let camera = Camera::new(&scene.camera, settings.width, settings.height);
    let width = settings.width as usize;
    let t0 = std::time::Instant::now();
    let mut total = RayCounters::default();
    let mut passes = 0u32;
    loop {
        let s = passes;
        total += par_rows(&mut acc, width, "shade", None, |_, row, c| {
            for (pixel, hit, sum) in row.iter_mut() {
                let index = pixel.y as u64 * settings.width as u64 + pixel.x as u64;
                let (mut rng, jitter) = camera_sample(settings.seed, index, s);
                let traced;
                let (ray, h) = if s == 0 {
                    (hit.ray, hit.hit)
                } else {
                    let ray = camera.generate_ray(pixel.x, pixel.y, jitter);
                    c.camera_rays += 1;
                    let mut st = TraversalStats::default();
                    traced = scene.bvh.closest_hit(&ray, f32::INFINITY, &mut st);
                    c.bvh_nodes_visited += st.nodes_visited;
                    c.prim_tests += st.prim_tests;
                    (ray, traced)
                };
                let l = radiance(scene, params, ray, h, &mut rng, c);
                if l.is_finite() {
                    *sum += l;
                } else {
                    c.nonfinite_samples += 1;
                }
            }
        });
        passes += 1;
        let elapsed = t0.elapsed().as_secs_f64();
        if passes == u32::MAX || elapsed + elapsed / passes as f64 > params.seconds || crate::ecs::cancel::requested() {
            break;
        }
    }
    for (t, a) in targets.iter_mut().zip(&acc) {
        t.2.0 = a.2 / passes as f32;
    }
    (total, passes, t0.elapsed().as_secs_f64())
}

/// Radiance along `ray`, whose closest hit is `hit`.
pub fn radiance(scene: &Scene, params: &Params, mut ray: Ray, mut hit: Option<crate::geometry::Hit>, rng: &mut Rng, c: &mut RayCounters) -> Vec3 {
    let mut l = Vec3::ZERO;
    let mut beta = Vec3::ONE;
    // Solid-angle pdf of the diffuse BSDF sample that produced `ray`, or None when the
    // last bounce was the camera, a mirror or a glossy lobe (no NEE competes with those).
    let mut prev_diffuse_pdf: Option<f32> = None;
    // The vertex `ray` left from (its shading point, before the origin offset).
    let mut prev_p = ray.o;
    let mut seen_diffuse = false;
    for depth in 0..params.max_depth {
        let Some(h) = hit else {
            if scene.has_environment() {
                // A light: after a diffuse bounce the environment's own samples competed.
                let w = prev_diffuse_pdf.map_or(1.0, |pdf| environment_mis_weight(scene, pdf, ray.d));
                l += beta * scene.miss_radiance(ray.d) * w;
            } else if !seen_diffuse {
                l += beta * scene.background;
            }
            break;
        };
        let le = scene.emitted(&h);
        if le.max_element() > 0.0 {
            let w = match prev_diffuse_pdf {
                None => 1.0,
                Some(pdf_bsdf) => {
                    // The density with which light sampling at the previous vertex
                    // (`direct_light_mis`) would have chosen this direction.
                    let pdf_light = scene.lights.pdf_solid_angle_from(h.prim, prev_p, h.p);
                    power_heuristic(pdf_bsdf, pdf_light)
                }
            };
            l += beta * le * w;
        }
        let bsdf = scene.bsdf(&h);
        if bsdf.is_black() {
            break;
        }
        l += beta * direct_light_mis(scene, h.p, h.ng, -ray.d, &bsdf, rng, c);
        let Some(s) = bsdf.sample(-ray.d, h.ng, rng.f32(), rng.vec2(), Transport::Radiance) else { break };
        beta *= s.weight;
        prev_diffuse_pdf = (s.lobe == Lobe::Diffuse).then_some(s.pdf);
        seen_diffuse |= s.lobe == Lobe::Diffuse;
        if depth + 1 >= params.rr_depth {
            // Survival probability from the throughput (pbrt-v4 §14.5.1), never above 1
            // and floored so bright paths are not cut.
            let q = beta.max_element().clamp(0.05, 1.0);
            if rng.f32() >= q {
                break;
            }
            beta /= q;
        }
        if !(beta.max_element() > 0.0) || !beta.is_finite() {
            break;
        }
        ray = crate::render::specular::next_ray(&h, &s);
        prev_p = h.p;
        c.secondary_rays += 1;
        let mut st = TraversalStats::default();
        hit = scene.bvh.closest_hit(&ray, f32::INFINITY, &mut st);
        c.bvh_nodes_visited += st.nodes_visited;
        c.prim_tests += st.prim_tests;
    }
    l
}
