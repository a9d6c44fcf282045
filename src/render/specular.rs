//! The mirror/glossy continuation every Whitted-style shader shares, and a closest-hit
//! trace that counts its work.
use crate::ecs::RayCounters;
use crate::geometry::{Hit, Ray, TraversalStats, offset_ray_origin};
use crate::material::Bsdf;
use crate::sampling::Rng;
use crate::scene::Scene;
use glam::Vec3;

/// Samples the specular (mirror or glossy) lobe of `bsdf` at `h` only — the diffuse lobe
/// is estimated by the caller — scales `beta` by its weight, and returns the reflected
/// ray, or `None` when the path ends (absorbed, or black throughput).
pub fn specular_bounce(ray: &Ray, h: &Hit, bsdf: &Bsdf, beta: &mut Vec3, rng: &mut Rng) -> Option<Ray> {
    let spec = Bsdf { kd: Vec3::ZERO, ..*bsdf };
    let s = spec.sample(-ray.d, h.ng, 1.0, rng.vec2())?;
    *beta *= s.weight;
    if beta.max_element() <= 0.0 {
        return None;
    }
    Some(Ray::new(offset_ray_origin(h.p, h.ng), s.wi))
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
