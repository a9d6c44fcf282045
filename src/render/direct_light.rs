//! Direct illumination from the area lights by next-event estimation (shadow rays),
//! optionally guided by shadow photons (see [`super::shadow_classify`]).
use super::shadow_classify::{LightClass, LightClasses, MAX_CLASSIFIED_LIGHTS, ShadowClassifier};
use crate::ecs::RayCounters;
use crate::geometry::triangle::{WatertightRay, intersect_triangle};
use crate::geometry::{Ray, offset_ray_origin};
use crate::material::light::LightTriangle;
use crate::material::{Bsdf, LightSample};
use crate::sampling::{Rng, power_heuristic};
use crate::scene::Scene;
use glam::Vec3;
use std::f32::consts::FRAC_1_PI;

/// A light sample seen from `p` with normal `n`: direction, distance, cosines.
pub struct LightPath {
    pub wi: Vec3,
    pub dist: f32,
    pub cos_surface: f32,
    pub cos_light: f32,
}

/// Geometry between `p` and a light sample; `None` if the light faces away (one-sided
/// emitters) or lies below the surface.
pub fn light_path(p: Vec3, n: Vec3, ls: &LightSample) -> Option<LightPath> {
    let d = ls.p - p;
    let dist2 = d.length_squared();
    if !(dist2 > 0.0) || !dist2.is_finite() {
        return None;
    }
    let dist = dist2.sqrt();
    let wi = d / dist;
    let cos_surface = n.dot(wi);
    let cos_light = -ls.n.dot(wi);
    if cos_surface <= 0.0 || cos_light <= 0.0 {
        return None;
    }
    Some(LightPath { wi, dist, cos_surface, cos_light })
}

/// Is the segment from surface point `p` (normal `n`) to light point `ls` unblocked?
pub fn visible(scene: &Scene, p: Vec3, n: Vec3, ls: &LightSample, c: &mut RayCounters) -> bool {
    let o = offset_ray_origin(p, n);
    let target = offset_ray_origin(ls.p, ls.n);
    let d = target - o;
    let len = d.length();
    if !(len > 0.0) || !len.is_finite() {
        return false;
    }
    c.shadow_rays += 1;
    let mut st = Default::default();
    // The light's own face is one-sided and we aim at its front, so stopping just short
    // of the (offset) target never counts the light itself as an occluder.
    let occluded = scene.bvh.any_hit(&Ray::new(o, d / len), len * (1.0 - 1e-4), &mut st);
    c.bvh_nodes_visited += st.nodes_visited;
    c.prim_tests += st.prim_tests;
    !occluded
}

/// Unoccluded direct light at `p` from light `ls` through the diffuse lobe, divided by
/// the sample's area pdf: f_d · Le · cos θs · cos θl / (r² · pdf_A).
pub fn light_contribution(bsdf: &Bsdf, lp: &LightPath, ls: &LightSample) -> Vec3 {
    bsdf.f_diffuse() * ls.le * (lp.cos_surface * lp.cos_light / (lp.dist * lp.dist * ls.pdf_area))
}

/// Direct light through the diffuse lobe at `p` with `samples` stratified light samples
/// *and* `samples` stratified cosine-distributed samples, combined by multiple importance
/// sampling with the power heuristic (Veach 1997, §9.2.4). Light sampling alone has
/// unbounded variance next to a light that touches the surface (the 1/r² singularity at a
/// wall meeting the Cornell box's light wall); the cosine samples cover it. Both kinds of
/// ray count as shadow rays. Mirror and glossy lobes are followed by the shading variant,
/// except toward delta lights, which only a light sample reaches
/// ([`super::direct_light_sources`]). `wo` points from `p` toward the viewer.
#[allow(clippy::too_many_arguments)]
pub fn direct_light(scene: &Scene, p: Vec3, n: Vec3, wo: Vec3, bsdf: &Bsdf, samples: u32, rng: &mut Rng, c: &mut RayCounters) -> Vec3 {
    direct_light_tested(scene, p, n, wo, bsdf, samples, &ShadowClassifier::off(), rng, c)
}

/// [`direct_light`] with a shadow-photon test (Jensen & Christensen 1995; seed §3.2)
/// consulted per light before any ray is cast. A light classified *lit* is added with its
/// samples taken as visible (no shadow ray), a *shadowed* one contributes nothing, and
/// the *penumbra* gets the usual shadow rays. The random numbers drawn are the same in
/// every case, so a correctly classified point gets exactly the value the test-free
/// estimator would give it.
///
/// The cosine (BSDF) half of the MIS estimator also traces rays to find the lights: each
/// one is first intersected with the emitters alone (a handful of triangles, no BVH). If
/// the emitter it would reach belongs to a lit light, that emitter is taken as visible;
/// to a shadowed light, the sample is dropped; otherwise the ray is traced as before. When
/// every light is classified (no penumbra), a direction that reaches no emitter needs no
/// ray either; with some penumbra it is traced as in the baseline, so the shadow-ray
/// counts of `off` stay the seed's.
///
/// Delta lights and the environment add their own estimators
/// ([`super::direct_light_sources`]), which draw no numbers in a scene lit by triangles
/// alone.
#[allow(clippy::too_many_arguments)]
pub fn direct_light_tested(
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
    area_direct_light(scene, p, n, bsdf, samples, shadow, rng, c) + super::direct_light_sources::other_direct(scene, p, n, wo, bsdf, samples, shadow, rng, c)
}

/// [`direct_light_tested`] for the emissive triangles alone.
#[allow(clippy::too_many_arguments)]
fn area_direct_light(scene: &Scene, p: Vec3, n: Vec3, bsdf: &Bsdf, samples: u32, shadow: &ShadowClassifier, rng: &mut Rng, c: &mut RayCounters) -> Vec3 {
    if !bsdf.has_diffuse() || scene.lights.is_empty() || samples == 0 {
        return Vec3::ZERO;
    }
    if super::direct_light_ratio::ratio_applies(scene) {
        return super::direct_light_ratio::direct_light_ratio(scene, p, n, bsdf, samples, shadow, rng, c);
    }
    let mut classes: LightClasses = [LightClass::Penumbra; MAX_CLASSIFIED_LIGHTS];
    shadow.classify(p, n, c, &mut classes);
    let class_of = |id: u16| classes.get(id as usize).copied().unwrap_or(LightClass::Penumbra);
    let num_lights = scene.lights.num_lights;
    let any_penumbra = num_lights > MAX_CLASSIFIED_LIGHTS || classes[..num_lights.min(MAX_CLASSIFIED_LIGHTS)].contains(&LightClass::Penumbra);
    let mut sum = Vec3::ZERO;
    // Lights that all look small from here: light samples alone (weight 1), no cosine
    // samples. Both estimators are unbiased; MIS would give a cosine sample a weight
    // below (1/π ÷ 1/Ω)² ≈ 3·10⁻⁴ at Ω = 0.05 sr, for a cosine sample, an emitter test and
    // often a ray (the ring's light, ~0.02 sr from the scene). Decided per point, before
    // any sample, so the choice itself biases nothing.
    let light_only = scene.lights.all_small_from(p, LIGHT_ONLY_MAX_SOLID_ANGLE);
    // The cosine samples' frame and strata: none when the light samples go alone.
    let cosine = (!light_only).then(|| {
        let side = (samples as f32).sqrt().ceil() as u32;
        (crate::sampling::Frame::from_normal(n), side, samples.div_ceil(side))
    });
    for i in 0..samples {
        // Light sampling, the light choice and the point sharing one stratified number.
        let u_sel = ((i as f32 + rng.f32()) / samples as f32).min(0.999_999_94);
        if let Some(ls) = scene.lights.sample_from(p, u_sel, rng.vec2()) {
            if let Some(lp) = light_path(p, n, &ls) {
                let unblocked = match class_of(ls.light_id) {
                    LightClass::Lit => true,
                    LightClass::Shadowed => false,
                    LightClass::Penumbra => visible(scene, p, n, &ls, c),
                };
                if unblocked {
                    let pdf_light = ls.pdf_area * lp.dist * lp.dist / lp.cos_light;
                    let pdf_cos = lp.cos_surface * FRAC_1_PI;
                    let w = if light_only { 1.0 } else { power_heuristic(pdf_light, pdf_cos) };
                    sum += light_contribution(bsdf, &lp, &ls) * w;
                }
            }
        }
        let Some((frame, side, rows)) = &cosine else { continue };
        let (side, rows) = (*side, *rows);
        // Cosine sampling of the diffuse lobe, stratified over the square.
        let u = glam::Vec2::new(((i % side) as f32 + rng.f32()) / side as f32, ((i / side) as f32 + rng.f32()) / rows as f32);
        let local = crate::sampling::cosine_hemisphere(u);
        if local.z <= 0.0 {
            continue;
        }
        let wi = frame.to_world(local).normalize_or(n);
        let o = offset_ray_origin(p, n);
        // Only an emitter the ray ends on adds anything: a direction whose line meets no
        // light needs no ray, whatever lies in the way. Exact (the BVH's own triangle
        // test on the same vertices), and nearly every cosine sample toward a small
        // light is such a direction: this halves the rays of the shadow-ray shaders.
        if scene.lights.tris.len() <= EMITTER_TEST_MAX_TRIS && !emitter_on_line(scene, o, wi) {
            continue;
        }
        if !shadow.is_off() {
            match nearest_emitter(scene, o, wi) {
                Some((tri, t)) => match class_of(tri.light_id) {
                    LightClass::Lit => {
                        let pdf_light = scene.lights.pdf_solid_angle_from(tri.prim, p, o + wi * t);
                        sum += bsdf.kd * tri.le * power_heuristic(local.z * FRAC_1_PI, pdf_light);
                        continue;
                    }
                    LightClass::Shadowed => continue,
                    LightClass::Penumbra => {}
                },
                None if !any_penumbra => continue,
                None => {}
            }
        }
        let ray = Ray::new(o, wi);
        c.shadow_rays += 1;
        let mut st = Default::default();
        let hit = scene.bvh.closest_hit(&ray, f32::INFINITY, &mut st);
        c.bvh_nodes_visited += st.nodes_visited;
        c.prim_tests += st.prim_tests;
        if let Some(h) = hit {
            let le = scene.emitted(&h);
            if le.max_element() > 0.0 {
                let pdf_light = scene.lights.pdf_solid_angle_from(h.prim, p, h.p);
                let pdf_cos = local.z * FRAC_1_PI;
                // f·Le·cos/pdf = (kd/π)·Le·cos/(cos/π) = kd·Le
                sum += bsdf.kd * le * power_heuristic(pdf_cos, pdf_light);
            }
        }
    }
    sum / samples as f32
}

/// Solid angle (sr) below which every light must appear, bounded by its triangles'
/// bounding spheres, for [`direct_light_tested`] to use light samples alone.
pub const LIGHT_ONLY_MAX_SOLID_ANGLE: f32 = 0.05;

/// Emitting triangles up to which a cosine sample is first tested against the lights
/// alone: the test is a loop over them, so with an emissive mesh of thousands of
/// triangles it would cost more than the BVH traversal it saves.
const EMITTER_TEST_MAX_TRIS: usize = 32;

/// Whether any emitting triangle meets the ray `o + t·d`, t > 0, by the test the BVH
/// applies to it (its own vertices and sidedness): when none does, the ray's closest hit
/// is not an emitter.
fn emitter_on_line(scene: &Scene, o: Vec3, d: Vec3) -> bool {
    let wt = WatertightRay::new(o, d);
    let prims = scene.bvh.prims();
    scene.lights.tris.iter().any(|tri| match prims.get(tri.prim as usize).map(|p| &p.shape) {
        Some(crate::geometry::Shape::Triangle { p, two_sided, .. }) => intersect_triangle(p, *two_sided, &wt, f32::INFINITY).is_some(),
        // Not a triangle: cannot happen (lights are made from triangles); trace the ray.
        _ => true,
    })
}

/// The nearest emitting triangle (front side) along `o + t·d`, ignoring every other
/// surface: where a cosine sample would reach a light if nothing were in the way. Lights
/// are few triangles, so this is a short loop and no BVH traversal.
fn nearest_emitter(scene: &Scene, o: Vec3, d: Vec3) -> Option<(&LightTriangle, f32)> {
    let wt = WatertightRay::new(o, d);
    let mut best: Option<(&LightTriangle, f32)> = None;
    for tri in &scene.lights.tris {
        if tri.n.dot(d) >= 0.0 {
            continue; // one-sided emitters: seen from behind they emit nothing
        }
        let t_max = best.map_or(f32::INFINITY, |b| b.1);
        if let Some(h) = intersect_triangle(&[tri.p0, tri.p0 + tri.e1, tri.p0 + tri.e2], true, &wt, t_max) {
            best = Some((tri, h.t));
        }
    }
    best
}

/// One light sample weighted by the power heuristic against BSDF sampling of the
/// diffuse lobe (Veach 1997 §9.2), for the path tracer. `pd` is the probability the
/// BSDF sampler picks the diffuse lobe. Delta lights: one shadow ray each; the
/// environment: one sample, MIS-weighted against the path's own diffuse bounce.
pub fn direct_light_mis(scene: &Scene, p: Vec3, n: Vec3, wo: Vec3, bsdf: &Bsdf, rng: &mut Rng, c: &mut RayCounters) -> Vec3 {
    let mut l = area_direct_light_mis(scene, p, n, bsdf, rng, c);
    if !scene.sources.area_only() {
        l += super::direct_light_sources::delta_direct(scene, p, n, wo, bsdf, &ShadowClassifier::off(), c);
        l += super::direct_light_sources::environment_direct_mis(scene, p, n, bsdf, rng.vec2(), c);
    }
    l
}

/// [`direct_light_mis`] for the emissive triangles alone.
fn area_direct_light_mis(scene: &Scene, p: Vec3, n: Vec3, bsdf: &Bsdf, rng: &mut Rng, c: &mut RayCounters) -> Vec3 {
    if !bsdf.has_diffuse() || scene.lights.is_empty() {
        return Vec3::ZERO;
    }
    let u_sel = rng.f32();
    let u = rng.vec2();
    let Some(ls) = scene.lights.sample_from(p, u_sel, u) else { return Vec3::ZERO };
    let Some(lp) = light_path(p, n, &ls) else { return Vec3::ZERO };
    if !visible(scene, p, n, &ls, c) {
        return Vec3::ZERO;
    }
    let pdf_light = ls.pdf_area * lp.dist * lp.dist / lp.cos_light;
    let pdf_bsdf = bsdf.diffuse_probability() * lp.cos_surface * FRAC_1_PI;
    light_contribution(bsdf, &lp, &ls) * power_heuristic(pdf_light, pdf_bsdf)
}
