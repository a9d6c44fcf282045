//! Direct light by the ratio estimator (Heitz, Hill & McGuire 2018, "Combining Analytic
//! Direct Illumination and Stochastic Shadows", eq. 5): the unshadowed direct light in
//! closed form ([`super::polygon_irradiance`], Lambert's formula) times the fraction of it
//! that the shadow rays find unblocked,
//!
//! ```text
//! L_d ≈ (kd/π) · Σ_l Le_l · ∫_l cos θ dω  ·  Σ_i f_i V_i / p_i  /  Σ_i f_i / p_i.
//! ```
//!
//! The samples `i` are exactly those of the MIS estimator in [`super::direct_light`]
//! (light and cosine samples, power heuristic), so the denominator is that estimator with
//! every visibility set to 1. Where all of a point's shadow rays reach the light the
//! ratio is 1 and the point gets the exact unshadowed value: the noise of *where* on the
//! light the samples landed (1/r², the cosines: the Cornell box's light wall meets four
//! walls) is gone, and only the noise of *whether* they were blocked is left. The
//! estimator is consistent, not unbiased: at a penumbra point the ratio of sums is not
//! the sum's expectation ratio for finitely many samples; Heitz et al. measure that
//! bias as far below the noise it removes.
//!
//! With a shadow-photon test (Jensen & Christensen 1995) a light classified *lit* takes
//! its closed-form value with no sample and no ray, and a *shadowed* one adds nothing;
//! only penumbra lights are sampled. Their ratio is pooled over all penumbra lights
//! (`E[num] / E[den]` over their union), so a light that drew no sample in a many-light
//! scene is not dropped.
use super::direct_light::{light_contribution, light_path, nearest_emitter, visible};
use super::polygon_irradiance::projected_solid_angle;
use super::shadow_classify::{LightClass, LightClasses, MAX_CLASSIFIED_LIGHTS, ShadowClassifier};
use crate::ecs::RayCounters;
use crate::geometry::{Ray, offset_ray_origin};
use crate::material::Bsdf;
use crate::sampling::{Rng, power_heuristic};
use crate::scene::Scene;
use glam::Vec3;
use std::f32::consts::FRAC_1_PI;

/// Emitting triangles up to which the closed form is used: it is a loop over every
/// emitter at every shading point. Above this the MIS estimator runs instead.
pub const RATIO_MAX_TRIS: usize = 64;

/// Whether [`direct_light_ratio`] applies to this scene's lights.
pub fn ratio_applies(scene: &Scene) -> bool {
    scene.lights.ratio && !scene.lights.tris.is_empty() && scene.lights.tris.len() <= RATIO_MAX_TRIS
}

/// Direct light through the diffuse lobe at `p` (normal `n`) by the ratio estimator,
/// with `samples` light and `samples` cosine samples at penumbra lights. Call only when
/// [`ratio_applies`].
#[allow(clippy::too_many_arguments)]
pub fn direct_light_ratio(scene: &Scene, p: Vec3, n: Vec3, bsdf: &Bsdf, samples: u32, shadow: &ShadowClassifier, rng: &mut Rng, c: &mut RayCounters) -> Vec3 {
    let mut classes: LightClasses = [LightClass::Penumbra; MAX_CLASSIFIED_LIGHTS];
    shadow.classify(p, n, c, &mut classes);
    let num_lights = scene.lights.num_lights;
    // Lights past the classifier's table are always sampled.
    let class_of =
        |id: u16| if num_lights <= MAX_CLASSIFIED_LIGHTS { classes.get(id as usize).copied().unwrap_or(LightClass::Penumbra) } else { LightClass::Penumbra };
    // Closed-form unshadowed irradiance, split by what the test said of each light.
    let (mut e_lit, mut e_pen) = (Vec3::ZERO, Vec3::ZERO);
    for tri in &scene.lights.tris {
        match class_of(tri.light_id) {
            LightClass::Lit => e_lit += tri.le * projected_solid_angle(tri, p, n),
            LightClass::Shadowed => {}
            LightClass::Penumbra => e_pen += tri.le * projected_solid_angle(tri, p, n),
        }
    }
    let f = bsdf.f_diffuse();
    if !(e_pen.max_element() > 0.0) {
        return f * e_lit;
    }
    // The penumbra lights' visible fraction, from the MIS estimator's own samples.
    let (mut num, mut den) = (0.0f32, 0.0f32);
    let frame = crate::sampling::Frame::from_normal(n);
    let side = (samples as f32).sqrt().ceil() as u32;
    let rows = samples.div_ceil(side);
    let o = offset_ray_origin(p, n);
    for i in 0..samples {
        let u_sel = ((i as f32 + rng.f32()) / samples as f32).min(0.999_999_94);
        if let Some(ls) = scene.lights.sample_from(p, u_sel, rng.vec2())
            && class_of(ls.light_id) == LightClass::Penumbra
            && let Some(lp) = light_path(p, n, &ls)
        {
            let pdf_light = ls.pdf_area * lp.dist * lp.dist / lp.cos_light;
            let pdf_cos = lp.cos_surface * FRAC_1_PI;
            let w = channel_sum(light_contribution(bsdf, &lp, &ls)) * power_heuristic(pdf_light, pdf_cos);
            if w > 0.0 && w.is_finite() {
                den += w;
                if visible(scene, p, n, &ls, c) {
                    num += w;
                }
            }
        }
        let u = glam::Vec2::new(((i % side) as f32 + rng.f32()) / side as f32, ((i / side) as f32 + rng.f32()) / rows as f32);
        let local = crate::sampling::cosine_hemisphere(u);
        if local.z <= 0.0 {
            continue;
        }
        let wi = frame.to_world(local).normalize_or(n);
        // The emitter this direction would reach if nothing were in the way; a direction
        // that meets none adds to neither sum and needs no ray.
        let Some((tri, t)) = nearest_emitter(scene, o, wi) else { continue };
        if class_of(tri.light_id) != LightClass::Penumbra {
            continue;
        }
        let pdf_light = scene.lights.pdf_solid_angle_from(tri.prim, p, o + wi * t);
        let w = channel_sum(bsdf.kd * tri.le) * power_heuristic(local.z * FRAC_1_PI, pdf_light);
        if !(w > 0.0) || !w.is_finite() {
            continue;
        }
        den += w;
        c.shadow_rays += 1;
        let mut st = Default::default();
        // Stop short of the emitter itself (one-sided, aimed at its front).
        let blocked = scene.bvh.any_hit(&Ray::new(o, wi), t * (1.0 - 1e-4), &mut st);
        c.bvh_nodes_visited += st.nodes_visited;
        c.prim_tests += st.prim_tests;
        if !blocked {
            num += w;
        }
    }
    // No sample reached a penumbra light (it lies nearly edge-on or, among many lights,
    // drew none): its visibility is unknown and it is left out; as the samples grow this
    // happens with vanishing probability.
    let ratio = if den > 0.0 { (num / den).clamp(0.0, 1.0) } else { 0.0 };
    f * (e_lit + e_pen * ratio)
}

fn channel_sum(v: Vec3) -> f32 {
    v.x + v.y + v.z
}
