//! `recursive`: the seed's shadow photons (§3.2): after a light ray's closest hit, a new
//! zero-power ray is traced onward from just beyond that hit, and so on until it leaves
//! the scene: one BVH traversal per surface crossed plus one that misses, O(n·h) in the
//! seed's words (n primitives tested per traversal, h hits).
use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};

use crate::render::shadow_photon_cast::{HitsAlongRay, MAX_HITS_PER_RAY};
use crate::ecs::{PlanContext, RayCounters, StageSystem};
use crate::geometry::{Hit, Ray, TraversalStats, offset_ray_origin};
use crate::scene::Scene;

#[derive(Clone, Debug, Default, Serialize, Deserialize, Resource)]
#[serde(deny_unknown_fields, default)]
pub struct Params {}

impl HitsAlongRay for Params {
    fn hits(&self, scene: &Scene, ray: &Ray, c: &mut RayCounters, out: &mut Vec<Hit>) {
        out.clear();
        let mut r = *ray;
        while out.len() < MAX_HITS_PER_RAY {
            let mut st = TraversalStats::default();
            let hit = scene.bvh.closest_hit(&r, f32::INFINITY, &mut st);
            c.secondary_rays += 1;
            c.bvh_nodes_visited += st.nodes_visited;
            c.prim_tests += st.prim_tests;
            let Some(h) = hit else { break };
            out.push(h);
            // Continue from just behind the surface (`ng` faces the incoming ray).
            r = Ray::new(offset_ray_origin(h.p, -h.ng), ray.d);
        }
    }
}

impl StageSystem for Params {
    fn skip_reason(&self, ctx: &PlanContext) -> Option<String> {
        crate::render::shadow_photon_cast::skip_reason(ctx)
    }
    fn install(&self, world: &mut World, schedule: &mut Schedule) {
        world.insert_resource(self.clone());
        schedule.add_systems(spawn);
    }
}

fn spawn(world: &mut World) {
    let p = world.resource::<Params>().clone();
    crate::render::shadow_photon_cast::run(world, &p);
}
