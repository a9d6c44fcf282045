//! Direct light by the ratio estimator (Heitz, Hill & McGuire 2018, "Combining Analytic
//! Direct Illumination and Stochastic Shadows", eq. 5): the unshadowed direct light in
//! closed form ([`super::polygon_irradiance`], Lambert's formula) times the fraction of it
//! that the shadow rays find unblocked,
//!
//! ```text
//! L_d ≈ (kd/π) · Σ_l Le_l · ∫_l cos θ dω  ·  Σ_i f_i V_i / p_i  /  Σ_i f_i / p_i.
//! ```
//!
//! The samples `i` are light samples only: a polygon (a triangle, or a split quad merged
//! back, [`crate::material::light_polygon`]) chosen in proportion to its own closed-form
//! contribution at the point (so a light that is bright *here* gets the rays, not one
//! that is bright overall), one of its triangles by area, then a point on it as
//! [`Lights::sample_triangle_from`](crate::material::light::Lights::sample_triangle_from)
//! draws it (with `light_sampling: solid_angle`, uniform in solid angle for triangles
//! that subtend ≥ 0.1 sr; otherwise by area, which the fast settings use: the bounded
//! ratio gains little from the spherical sampler and pays its trigonometry).
//! Where all of a point's shadow rays reach the light the ratio is 1 and the point gets
//! the exact unshadowed value: the noise of *where* on the light the samples landed
//! (1/r², the cosines: the Cornell box's light wall meets four walls) is gone, and only
//! the noise of *whether* they were blocked is left. The ratio lies in [0, 1] whatever
//! the weights, so the cosine samples the MIS estimator needs next to a large light (its
//! 1/r² weights are unbounded there) are not needed: one ray per sample. The estimator
//! is consistent, not unbiased: at a penumbra point the ratio of sums is
//! self-normalised importance sampling, biased by O(1/N) (measured in a scene that is
//! nearly all penumbra: the image mean 2.5 % low at 2 samples, 0.5 % at 8;
//! `tests/light_sampling.rs`, docs/direct_light.md).
//!
//! With a shadow-photon test (Jensen & Christensen 1995) a light classified *lit* takes
//! its closed-form value with no sample and no ray, and a *shadowed* one adds nothing;
//! only penumbra lights are sampled. Their ratio is pooled over all penumbra lights
//! (`E[num] / E[den]` over their union), so a light that drew no sample in a many-light
//! scene is not dropped.
use super::direct_light::{light_contribution, light_path, visible};
use super::polygon_irradiance::projected_solid_angle_polygon;
use super::shadow_classify::{LightClass, LightClasses, MAX_CLASSIFIED_LIGHTS, ShadowClassifier};
use crate::ecs::RayCounters;
use crate::material::{Bsdf, luminance};
use crate::sampling::Rng;
use crate::scene::Scene;
use glam::Vec3;

/// Emitting triangles up to which the closed form is used: it is a loop over every
/// emitter at every shading point. Above this the MIS estimator runs instead.
pub const RATIO_MAX_TRIS: usize = 64;

/// Whether [`direct_light_ratio`] applies to this scene's lights.
pub fn ratio_applies(scene: &Scene) -> bool {
    scene.lights.ratio && !scene.lights.tris.is_empty() && scene.lights.tris.len() <= RATIO_MAX_TRIS
}

/// The ratio estimator's pieces at one shading point: what is known exactly (`lit`: the
/// lights the shadow test found lit, in closed form) and the penumbra lights' closed form
/// `pen`, to be scaled by the visible fraction `num / den` of the shadow rays. Kept apart
/// so that the fraction can be filtered over neighbouring pixels before it is applied
/// (Heitz et al. 2018 §5; [`super::ratio_filter`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RatioParts {
    pub lit: Vec3,
    pub pen: Vec3,
    pub num: f32,
    pub den: f32,
}

impl RatioParts {
    /// The visible fraction the shadow rays found (0 when none reached a penumbra light).
    pub fn ratio(&self) -> f32 {
        if self.den > 0.0 { (self.num / self.den).clamp(0.0, 1.0) } else { 0.0 }
    }

    /// The estimate: `lit + pen · num / den`.
    pub fn value(&self) -> Vec3 {
        self.lit + self.pen * self.ratio()
    }
}

/// Direct light through the diffuse lobe at `p` (normal `n`) by the ratio estimator,
/// with `samples` shadow rays toward the penumbra lights. Call only when
/// [`ratio_applies`].
#[allow(clippy::too_many_arguments)]
pub fn direct_light_ratio(scene: &Scene, p: Vec3, n: Vec3, bsdf: &Bsdf, samples: u32, shadow: &ShadowClassifier, rng: &mut Rng, c: &mut RayCounters) -> Vec3 {
    direct_light_ratio_parts(scene, p, n, bsdf, samples, shadow, rng, c).value()
}

/// [`direct_light_ratio`] in its parts (the BRDF applied to both closed forms).
#[allow(clippy::too_many_arguments)]
pub fn direct_light_ratio_parts(
    scene: &Scene,
    p: Vec3,
    n: Vec3,
    bsdf: &Bsdf,
    samples: u32,
    shadow: &ShadowClassifier,
    rng: &mut Rng,
    c: &mut RayCounters,
) -> RatioParts {
    let mut classes: LightClasses = [LightClass::Penumbra; MAX_CLASSIFIED_LIGHTS];
    shadow.classify(p, n, c, &mut classes);
    let num_lights = scene.lights.num_lights;
    // Lights past the classifier's table are always sampled.
    let class_of =
        |id: u16| if num_lights <= MAX_CLASSIFIED_LIGHTS { classes.get(id as usize).copied().unwrap_or(LightClass::Penumbra) } else { LightClass::Penumbra };
    // Closed-form unshadowed irradiance, split by what the test said of each light; the
    // penumbra polygons' shares (luminance) are the sampling weights. Polygons: the
    // emitting triangles with split quads merged back (`material::light_polygon`), the
    // same integral for fewer edges.
    let polys = &scene.lights.polygons;
    let mut share = [0.0f32; RATIO_MAX_TRIS];
    let (mut e_lit, mut e_pen, mut total) = (Vec3::ZERO, Vec3::ZERO, 0.0f32);
    for (i, poly) in polys.iter().enumerate().take(RATIO_MAX_TRIS) {
        let class = class_of(poly.light_id);
        if class == LightClass::Shadowed {
            continue;
        }
        let e = poly.le * projected_solid_angle_polygon(poly.vertices(), poly.n, p, n);
        if class == LightClass::Lit {
            e_lit += e;
        } else {
            e_pen += e;
            share[i] = luminance(e).max(0.0);
            total += share[i];
        }
    }
    let f = bsdf.f_diffuse();
    if !(total > 0.0) || !total.is_finite() {
        return RatioParts { lit: f * e_lit, ..Default::default() };
    }
    if samples == 0 {
        // No rays: the visible fraction is unknown (0 in `value`; a filter may borrow it).
        return RatioParts { lit: f * e_lit, pen: f * e_pen, num: 0.0, den: 0.0 };
    }
    // The penumbra lights' visible fraction: Σ w·V / Σ w over the samples, w = the
    // sample's unshadowed contribution over its density.
    let (mut num, mut den) = (0.0f32, 0.0f32);
    for s in 0..samples {
        // Stratified over the polygons' cumulative shares.
        let u_sel = ((s as f32 + rng.f32()) / samples as f32).min(0.999_999_94) * total;
        let u = rng.vec2();
        // The first polygon whose cumulative share passes u_sel (the last positive one
        // if rounding runs past the end), and where in its share u_sel fell.
        let (mut chosen, mut acc) = (None, 0.0f32);
        for (i, &w) in share.iter().enumerate().take(polys.len()) {
            if w > 0.0 {
                chosen = Some((i, w, ((u_sel - acc) / w).clamp(0.0, 1.0)));
                acc += w;
                if u_sel < acc {
                    break;
                }
            }
        }
        let Some((i, w_i, u_in)) = chosen else { continue };
        // Within a merged quad, a triangle in proportion to its area (the rest of u_sel).
        let poly = &polys[i];
        let (tri, tri_sel) = if poly.tris[1] == usize::MAX || u_in < poly.first_area_fraction {
            (poly.tris[0], poly.first_area_fraction)
        } else {
            (poly.tris[1], 1.0 - poly.first_area_fraction)
        };
        let Some(ls) = scene.lights.sample_triangle_from(tri, w_i / total * tri_sel, p, u) else { continue };
        let Some(lp) = light_path(p, n, &ls) else { continue };
        let w = channel_sum(light_contribution(bsdf, &lp, &ls));
        if !(w > 0.0) || !w.is_finite() {
            continue;
        }
        den += w;
        if visible(scene, p, n, &ls, c) {
            num += w;
        }
    }
    // No sample reached a penumbra light (it lies nearly edge-on): its visibility is
    // unknown and it is left out; as the samples grow this happens with vanishing
    // probability.
    RatioParts { lit: f * e_lit, pen: f * e_pen, num, den }
}

fn channel_sum(v: Vec3) -> f32 {
    v.x + v.y + v.z
}
