//! `all_hits`: the seed's proposed O(n) shadow photons (§3.2): one BVH traversal per
//! light ray collects every intersection ([`Bvh::all_hits`](crate::geometry::Bvh::all_hits));
//! the first is the direct photon, the rest get shadow photons.
use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};

use crate::render::shadow_photon_cast::{HitsAlongRay, MAX_HITS_PER_RAY};
use crate::ecs::{PlanContext, RayCounters, StageSystem};
use crate::geometry::{Hit, Ray, TraversalStats};
use crate::scene::Scene;

#[derive(Clone, Debug, Default, Serialize, Deserialize, Resource)]
#[serde(deny_unknown_fields, default)]
pub struct Params {}

/// Hits closer than this (relative to their distance) to the previous one are the same
/// surface crossing found twice (a ray through the edge two triangles share).
const SAME_CROSSING: f32 = 1e-5;

impl HitsAlongRay for Params {
    fn hits(&self, scene: &Scene, ray: &Ray, c: &mut RayCounters, out: &mut Vec<Hit>) {
        let mut st = TraversalStats::default();
        scene.bvh.all_hits(ray, f32::INFINITY, &mut st, out);
        c.secondary_rays += 1;
        c.bvh_nodes_visited += st.nodes_visited;
        c.prim_tests += st.prim_tests;
        out.dedup_by(|b, a| (b.t - a.t).abs() <= SAME_CROSSING * a.t.max(1.0) && b.ng.dot(a.ng) > 0.0);
        out.truncate(MAX_HITS_PER_RAY);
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
