//! The mirror/glossy continuation every Whitted-style shader shares, and a closest-hit
//! trace that counts its work.
use crate::ecs::RayCounters;
use crate::geometry::{Hit, Ray, TraversalStats, offset_ray_origin};
use crate::material::{Bsdf, BsdfSample, SpecularLobe, Transport};
use crate::sampling::Rng;
use crate::scene::Scene;
use glam::Vec3;

/// Samples the non-Lambertian lobe of `bsdf` at `h` only — the diffuse lobe is estimated
/// by the caller — scales `beta` by its weight (a camera path: radiance), and returns the
/// reflected or refracted ray, or `None` when the path ends (absorbed, or black
/// throughput).
pub fn specular_bounce(ray: &Ray, h: &Hit, bsdf: &Bsdf, beta: &mut Vec3, rng: &mut Rng) -> Option<Ray> {
    let spec = bsdf.specular_part();
    let s = spec.sample(-ray.d, h.ng, choice_number(&spec, rng), rng.vec2(), Transport::Radiance)?;
    *beta *= s.weight;
    if beta.max_element() <= 0.0 {
        return None;
    }
    Some(next_ray(h, &s))
}

/// The number that chooses between a lobe's reflection and transmission: the seed's lobe
/// has no such choice and draws none, so seed scenes consume the same random numbers as
/// before glass existed (and render the same images).
#[inline]
pub fn choice_number(spec: &Bsdf, rng: &mut Rng) -> f32 {
    if matches!(spec.specular, SpecularLobe::Seed) { 1.0 } else { rng.f32() }
}

/// The ray leaving `h` along a sampled direction, started on the side it leaves to
/// (behind the surface for a transmission).
#[inline]
pub fn next_ray(h: &Hit, s: &BsdfSample) -> Ray {
    let side = if s.transmitted { -h.ng } else { h.ng };
    Ray::new(offset_ray_origin(h.p, side), s.wi)
}

/// Closest hit of a secondary ray, counted in `c`.
pub fn trace_counted(scene: &Scene, ray: &Ray, c: &mut RayCounters) -> Option<Hit> {
    c.secondary_rays += 1;
    let mut st = TraversalStats::default();
    let h = scene.bvh.closest_hit(ray, f32::INFINITY, &mut st);
    c.bvh_nodes_visited += st.nodes_visited;
    c.prim_tests += st.prim_tests;
    h
}
