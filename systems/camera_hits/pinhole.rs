//! `pinhole`: one jittered primary ray per pixel through the scene's camera (box filter
//! over the pixel), closest hit by the BVH. Writes each pixel's `Hit`.
use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ecs::{Counters, Hit, Pixel, RayCounters, RunSettings, SceneRes, StageSystem, is_row_major, par_row_iter, par_rows};
use crate::geometry::TraversalStats;
use crate::render::camera_sample;
use crate::scene::Camera;
use rayon::prelude::*;

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {}

impl StageSystem for Params {
    fn install(&self, _world: &mut World, schedule: &mut Schedule) {
        schedule.add_systems(trace_camera_rays);
    }
}

pub fn trace_camera_rays(mut q: Query<(&Pixel, &mut Hit)>, scene: Res<SceneRes>, settings: Res<RunSettings>, mut counters: ResMut<Counters>) {
    let scene = &scene.0;
    let camera = Camera::new(&scene.camera, settings.width, settings.height);
    let trace = |pixel: &Pixel, hit: &mut Hit, c: &mut RayCounters| {
        let index = pixel.y as u64 * settings.width as u64 + pixel.x as u64;
        let (_, jitter) = camera_sample(settings.seed, index, 0);
        let ray = camera.generate_ray(pixel.x, pixel.y, jitter);
        let mut st = TraversalStats::default();
        hit.hit = scene.bvh.closest_hit(&ray, f32::INFINITY, &mut st);
        hit.ray = ray;
        c.camera_rays += 1;
        c.bvh_nodes_visited += st.nodes_visited;
        c.prim_tests += st.prim_tests;
    };
    let w = settings.width as usize;
    // The pixels' own columns, split into rows, when they form one row-major table (as
    // spawned); else a gathered, sorted array of references.
    let mut tables: Vec<_> = q.contiguous_iter_mut().map(|t| t.collect()).unwrap_or_default();
    let c = match tables.as_mut_slice() {
        [(pixels, hits)] if is_row_major(pixels, settings.width, settings.height) => {
            let hits: &mut [Hit] = hits;
            par_row_iter(pixels.par_chunks(w.max(1)).zip(hits.par_chunks_mut(w.max(1))), "camera_hits", None, |_, (p, h), c| {
                for (pixel, hit) in p.iter().zip(h) {
                    trace(pixel, hit, c);
                }
            })
        }
        _ => {
            drop(tables);
            let mut items: Vec<(&Pixel, Mut<Hit>)> = q.iter_mut().collect();
            if !items.windows(2).all(|w| w[0].0 <= w[1].0) {
                items.sort_unstable_by_key(|i| *i.0);
            }
            par_rows(&mut items, w, "camera_hits", None, |_, row, c| {
                for (pixel, hit) in row.iter_mut() {
                    trace(pixel, hit, c);
                }
            })
        }
    };
    c.record(&mut counters);
}
