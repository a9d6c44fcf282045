//! `pinhole`: one jittered primary ray per pixel through the scene's camera (box filter
//! over the pixel), closest hit by the BVH. Writes each pixel's `Hit`.
use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ecs::{Counters, Hit, Pixel, RunSettings, SceneRes, Stage, StageSystem, par_rows};
use crate::geometry::TraversalStats;
use crate::render::camera_sample;
use crate::scene::Camera;

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {}

impl StageSystem for Params {
    fn install(&self, _world: &mut World, schedule: &mut Schedule) {
        schedule.add_systems(trace_camera_rays.in_set(Stage::CameraHits));
    }
}

pub fn trace_camera_rays(mut q: Query<(&Pixel, &mut Hit)>, scene: Res<SceneRes>, settings: Res<RunSettings>, mut counters: ResMut<Counters>) {
    let scene = &scene.0;
    let camera = Camera::new(&scene.camera, settings.width, settings.height);
    let mut items: Vec<(&Pixel, Mut<Hit>)> = q.iter_mut().collect();
    if !items.windows(2).all(|w| w[0].0 <= w[1].0) {
        items.sort_unstable_by_key(|i| *i.0);
    }
    let c = par_rows(&mut items, settings.width as usize, "camera_hits", None, |_, row, c| {
        for (pixel, hit) in row.iter_mut() {
            let index = pixel.y as u64 * settings.width as u64 + pixel.x as u64;
            let (_, jitter) = camera_sample(settings.seed, index, 0);
            let ray = camera.generate_ray(pixel.x, pixel.y, jitter);
            let mut st = TraversalStats::default();
            hit.hit = scene.bvh.closest_hit(&ray, f32::INFINITY, &mut st);
            hit.ray = ray;
            c.camera_rays += 1;
            c.bvh_nodes_visited += st.nodes_visited;
            c.prim_tests += st.prim_tests;
        }
    });
    c.record(&mut counters);
}
