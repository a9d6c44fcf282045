//! Direct light from the lights that are not emissive triangles: delta lights (point,
//! spot, directional) and the environment.
//!
//! A delta light is reached by exactly one shadow ray and no BSDF sample can find it, so
//! its estimator has no MIS and evaluates every non-delta lobe — the Lambertian one and a
//! glossy one (Phong, GGX) — since nothing else would ever light a glossy lobe from it
//! (pbrt-v4 §13.4 "the light's contribution when it is a delta distribution"). Every delta
//! light is taken at each point (their count is small), which is deterministic and needs
//! no light choice.
//!
//! The environment lights the Lambertian lobe by multiple importance sampling of its
//! luminance-importance distribution and of cosine-weighted directions (Veach 1997
//! §9.2.4, power heuristic); the glossy and delta lobes see it by the shaders' own
//! continuation rays that leave the scene ([`crate::scene::Scene::miss_radiance`]).
//! Each kind is an estimator of its own light's contribution, so they add to the area
//! lights' estimator without double counting.
use super::shadow_classify::{LightClass, LightClasses, MAX_CLASSIFIED_LIGHTS, ShadowClassifier};
use crate::ecs::RayCounters;
use crate::geometry::{Ray, offset_ray_origin};
use crate::material::{Bsdf, Transport};
use crate::sampling::{Frame, Rng, cosine_hemisphere, power_heuristic};
use crate::scene::Scene;
use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;

/// [`delta_direct`] plus [`environment_direct`]: what the lights other than triangles
/// add to a shading point's direct light (nothing, drawing no numbers, when there are
/// none).
#[allow(clippy::too_many_arguments)]
pub fn other_direct(
    scene: &Scene,
    p: Vec3,
    n: Vec3,
    wo: Vec3,
    bsdf: &Bsdf,
    samples: u32,
    shadow: &ShadowClassifier,
    rng: &mut Rng,
    c: &mut RayCounters,
) -> Vec3 {
    if scene.sources.area_only() {
        return Vec3::ZERO;
    }
    delta_direct(scene, p, n, wo, bsdf, shadow, c) + environment_direct(scene, p, n, bsdf, samples, rng, c)
}

/// Whether nothing blocks the ray from `p` (normal `n`, on the side of `wi`) along `wi`
/// for `dist` (infinite: to the scene's edge).
pub fn unoccluded(scene: &Scene, p: Vec3, n: Vec3, wi: Vec3, dist: f32, c: &mut RayCounters) -> bool {
    let o = offset_ray_origin(p, n);
    c.shadow_rays += 1;
    let mut st = Default::default();
    let t_max = if dist.is_finite() { dist * (1.0 - 1e-4) } else { f32::INFINITY };
    let blocked = scene.bvh.any_hit(&Ray::new(o, wi), t_max, &mut st);
    c.bvh_nodes_visited += st.nodes_visited;
    c.prim_tests += st.prim_tests;
    !blocked
}

/// The BSDF's non-delta value f(ωo, ωi) for a light sample: Lambertian plus glossy.
#[inline]
fn f_nondelta(bsdf: &Bsdf, wo: Vec3, wi: Vec3, n: Vec3) -> Vec3 {
    let glossy = if bsdf.has_glossy() { bsdf.eval_glossy(wo, wi, n, Transport::Radiance).0 } else { Vec3::ZERO };
    bsdf.f_diffuse() + glossy
}

/// Direct light at `p` (normal `n` facing `wo`) from every delta light: Σ f · E · cos θ,
/// one shadow ray each, unless the shadow-photon test classifies the light.
pub fn delta_direct(scene: &Scene, p: Vec3, n: Vec3, wo: Vec3, bsdf: &Bsdf, shadow: &ShadowClassifier, c: &mut RayCounters) -> Vec3 {
    let deltas = &scene.sources.deltas;
    if deltas.is_empty() || !(bsdf.has_diffuse() || bsdf.has_glossy()) {
        return Vec3::ZERO;
    }
    let mut classes: LightClasses = [LightClass::Penumbra; MAX_CLASSIFIED_LIGHTS];
    if !shadow.is_off() {
        shadow.classify(p, n, c, &mut classes);
    }
    let mut sum = Vec3::ZERO;
    for light in deltas {
        let Some(inc) = light.incidence(p) else { continue };
        let cos = n.dot(inc.wi);
        if !(cos > 0.0) {
            continue;
        }
        let f = f_nondelta(bsdf, wo, inc.wi, n);
        if f.max_element() <= 0.0 {
            continue;
        }
        let visible = match classes.get(light.light_id as usize).copied().unwrap_or(LightClass::Penumbra) {
            LightClass::Lit => true,
            LightClass::Shadowed => false,
            LightClass::Penumbra => unoccluded(scene, p, n, inc.wi, inc.dist, c),
        };
        if visible {
            sum += f * inc.irradiance * cos;
        }
    }
    sum
}

/// Direct light at `p` from the environment through the Lambertian lobe, with `samples`
/// environment samples and `samples` cosine samples combined by the power heuristic.
pub fn environment_direct(scene: &Scene, p: Vec3, n: Vec3, bsdf: &Bsdf, samples: u32, rng: &mut Rng, c: &mut RayCounters) -> Vec3 {
    let Some(env) = &scene.sources.environment else { return Vec3::ZERO };
    if !bsdf.has_diffuse() || samples == 0 {
        return Vec3::ZERO;
    }
    let frame = Frame::from_normal(n);
    let mut sum = Vec3::ZERO;
    for _ in 0..samples {
        if let Some(s) = env.sample(rng.vec2()) {
            let cos = n.dot(s.dir);
            if cos > 0.0 && unoccluded(scene, p, n, s.dir, f32::INFINITY, c) {
                let w = power_heuristic(s.pdf, cos * FRAC_1_PI);
                sum += bsdf.f_diffuse() * s.radiance * (cos * w / s.pdf);
            }
        }
        let local = cosine_hemisphere(rng.vec2());
        if local.z <= 0.0 {
            continue;
        }
        let wi = frame.to_world(local).normalize_or(n);
        if unoccluded(scene, p, n, wi, f32::INFINITY, c) {
            // f·L·cos/pdf = (kd/π)·L·cos/(cos/π) = kd·L
            let w = power_heuristic(local.z * FRAC_1_PI, env.pdf(wi));
            sum += bsdf.kd * env.radiance(wi) * w;
        }
    }
    sum / samples as f32
}

/// One environment sample for the path tracer, weighted by the power heuristic against
/// its BSDF sampling of the Lambertian lobe (chosen with probability `pd`); the path's
/// own ray that leaves the scene after a diffuse bounce carries the other weight
/// ([`environment_mis_weight`]).
pub fn environment_direct_mis(scene: &Scene, p: Vec3, n: Vec3, bsdf: &Bsdf, u: Vec2, c: &mut RayCounters) -> Vec3 {
    let Some(env) = &scene.sources.environment else { return Vec3::ZERO };
    if !bsdf.has_diffuse() {
        return Vec3::ZERO;
    }
    let Some(s) = env.sample(u) else { return Vec3::ZERO };
    let cos = n.dot(s.dir);
    if !(cos > 0.0) || !unoccluded(scene, p, n, s.dir, f32::INFINITY, c) {
        return Vec3::ZERO;
    }
    let pdf_bsdf = bsdf.diffuse_probability() * cos * FRAC_1_PI;
    bsdf.f_diffuse() * s.radiance * (cos * power_heuristic(s.pdf, pdf_bsdf) / s.pdf)
}

/// The MIS weight of a diffuse BSDF sample (solid-angle pdf `pdf_bsdf`) that left the
/// scene in direction `d`, against [`environment_direct_mis`].
pub fn environment_mis_weight(scene: &Scene, pdf_bsdf: f32, d: Vec3) -> f32 {
    match &scene.sources.environment {
        Some(env) => power_heuristic(pdf_bsdf, env.pdf(d)),
        None => 1.0,
    }
}
