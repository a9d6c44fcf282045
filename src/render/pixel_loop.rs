//! The per-pixel sample loop every shading variant shares: pixels in parallel by row,
//! `spp` jittered camera samples each (sample 0 reuses the camera-hits stage's `Hit`),
//! box-filtered into `Radiance`.
use crate::ecs::{Hit, Pixel, Radiance, RayCounters, RunSettings, is_row_major, par_row_iter, par_rows};
use crate::geometry::{self, Ray};
use crate::sampling::{Rng, StreamKey};
use crate::scene::{Camera, Scene};
use bevy_ecs::prelude::*;
use glam::{Vec2, Vec3};
use indicatif::ProgressBar;
use rayon::prelude::*;

/// The random stream of sample `s` of pixel `index`, and the sub-pixel jitter drawn
/// first from it (camera hits and shading agree on this).
pub fn camera_sample(seed: u64, index: u64, s: u32) -> (Rng, Vec2) {
    let mut rng = Rng::new(seed, StreamKey::Pixel { index, sample: s as u64 });
    let jitter = rng.vec2();
    (rng, jitter)
}

/// What a shading function gets for one camera sample.
pub struct PixelSample<'a> {
    pub pixel: Pixel,
    pub ray: Ray,
    pub hit: Option<&'a geometry::Hit>,
    pub sample: u32,
}

/// Shades every pixel: `f` returns the radiance of one camera sample.
pub fn shade_pixels<F>(
    q: Query<(&Pixel, &Hit, &mut Radiance)>,
    scene: &Scene,
    settings: &RunSettings,
    spp: u32,
    progress: Option<&ProgressBar>,
    f: F,
) -> RayCounters
where
    F: Fn(&PixelSample, &mut Rng, &mut RayCounters) -> Vec3 + Sync,
{
    shade_pixels_with::<(), _>(q, scene, settings, spp, progress, &mut [], |s, rng, c, _| f(s, rng, c))
}

/// [`shade_pixels`] with a per-pixel side record a shader fills beside the radiance
/// (e.g. [`super::ratio_filter::PixelSplit`]): `side` is the film's pixels in row-major
/// order, and `f` gets pixel `(x, y)`'s record for each of its samples. `f` gets `None`
/// when `side` does not cover the film or the pixels are not one complete row-major set;
/// it must then put all of its estimate into the radiance.
pub fn shade_pixels_with<T, F>(
    mut q: Query<(&Pixel, &Hit, &mut Radiance)>,
    scene: &Scene,
    settings: &RunSettings,
    spp: u32,
    progress: Option<&ProgressBar>,
    side: &mut [T],
    f: F,
) -> RayCounters
where
    T: Send,
    F: Fn(&PixelSample, &mut Rng, &mut RayCounters, Option<&mut T>) -> Vec3 + Sync,
{
    let camera = Camera::new(&scene.camera, settings.width, settings.height);
    let spp = spp.max(1);
    let width = settings.width as usize;
    let shade = |pixel: &Pixel, hit: &Hit, radiance: &mut Radiance, mut slot: Option<&mut T>, c: &mut RayCounters| {
        let index = pixel.y as u64 * settings.width as u64 + pixel.x as u64;
        let mut sum = Vec3::ZERO;
        for s in 0..spp {
            let (mut rng, jitter) = camera_sample(settings.seed, index, s);
            let traced;
            let (ray, h) = if s == 0 {
                (hit.ray, hit.hit.as_ref())
            } else {
                let ray = camera.generate_ray(pixel.x, pixel.y, jitter);
                c.camera_rays += 1;
                let mut st = geometry::TraversalStats::default();
                traced = scene.bvh.closest_hit(&ray, f32::INFINITY, &mut st);
                c.bvh_nodes_visited += st.nodes_visited;
                c.prim_tests += st.prim_tests;
                (ray, traced.as_ref())
            };
            let l = f(&PixelSample { pixel: *pixel, ray, hit: h, sample: s }, &mut rng, c, slot.as_deref_mut());
            // A non-finite sample would poison the pixel: it is dropped (and counted).
            // Signed estimates (antiphotons) may come out negative: they are clamped to
            // 0 here, at the very end of the sample, and counted.
            if !l.is_finite() {
                c.nonfinite_samples += 1;
            } else if l.min_element() < 0.0 {
                c.clamped_estimates += 1;
                sum += l.max(Vec3::ZERO);
            } else {
                sum += l;
            }
        }
        radiance.0 = sum / spp as f32;
    };
    let has_side = side.len() == width * settings.height as usize && width > 0;
    // The pixels' own columns split into rows when they form one row-major table (as
    // spawned), else a gathered, sorted array of references.
    let mut tables: Vec<_> = q.contiguous_iter_mut().map(|t| t.collect()).unwrap_or_default();
    if let [(pixels, hits, radiance)] = tables.as_mut_slice() {
        if is_row_major(pixels, settings.width, settings.height) {
            let radiance: &mut [Radiance] = radiance;
            let rows = pixels.par_chunks(width.max(1)).zip(hits.par_chunks(width.max(1))).zip(radiance.par_chunks_mut(width.max(1)));
            if has_side {
                return par_row_iter(rows.zip(side.par_chunks_mut(width)), "shade", progress, |_, (((p, h), r), sd), c| {
                    for (((pixel, hit), radiance), slot) in p.iter().zip(h).zip(r).zip(sd) {
                        shade(pixel, hit, radiance, Some(slot), c);
                    }
                });
            }
            return par_row_iter(rows, "shade", progress, |_, ((p, h), r), c| {
                for ((pixel, hit), radiance) in p.iter().zip(h).zip(r) {
                    shade(pixel, hit, radiance, None, c);
                }
            });
        }
    }
    drop(tables);
    let mut items: Vec<(&Pixel, &Hit, Mut<Radiance>)> = q.iter_mut().collect();
    if !items.windows(2).all(|w| w[0].0 <= w[1].0) {
        items.sort_unstable_by_key(|i| *i.0);
    }
    // Sorted, inside the film and as many as it has: row-major exactly when no pixel
    // repeats.
    let complete =
        items.len() == side.len() && items.iter().all(|i| i.0.x < settings.width && i.0.y < settings.height) && items.windows(2).all(|w| w[0].0 < w[1].0);
    if has_side && complete {
        return par_row_iter(items.par_chunks_mut(width).zip(side.par_chunks_mut(width)), "shade", progress, |_, (row, sd), c| {
            for ((pixel, hit, radiance), slot) in row.iter_mut().zip(sd) {
                shade(pixel, hit, radiance, Some(slot), c);
            }
        });
    }
    par_rows(&mut items, width, "shade", progress, |_, row, c| {
        for (pixel, hit, radiance) in row.iter_mut() {
            shade(pixel, hit, radiance, None, c);
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::SceneDesc;
    use bevy_ecs::system::SystemState;

    /// What the film cannot show, the counters must: a camera sample that comes out NaN or
    /// infinite is dropped and counted in `nonfinite_samples`, a negative one is clamped to
    /// 0 and counted in `clamped_estimates` (the extreme-case suite's `assert_sane` reads
    /// both, because the film alone stays finite and non-negative whatever a shader does).
    #[test]
    fn nonfinite_samples_are_dropped_and_negative_ones_clamped_and_counted() {
        let scene = Scene::build(SceneDesc::default());
        let settings = RunSettings { width: 4, height: 3, seed: 1, threads: 1, memory_budget_bytes: u64::MAX, progress: false };
        let mut world = World::new();
        let ray = Ray::new(Vec3::ZERO, Vec3::Z);
        for y in 0..settings.height {
            for x in 0..settings.width {
                world.spawn((Pixel { y, x }, Hit { ray, hit: None }, Radiance::default()));
            }
        }
        let mut state = SystemState::<Query<(&Pixel, &Hit, &mut Radiance)>>::new(&mut world);
        // x = 0: every sample NaN; 1: negative; 2: the first of two samples infinite; 3: fine.
        let q = state.get_mut(&mut world).expect("a plain query is always valid");
        let c = shade_pixels(q, &scene, &settings, 2, None, |s, _, _| match (s.pixel.x, s.sample) {
            (0, _) => Vec3::NAN,
            (1, _) => Vec3::new(-1.0, 0.5, 2.0),
            (2, 0) => Vec3::new(f32::INFINITY, 0.0, 0.0),
            _ => Vec3::ONE,
        });
        assert_eq!(c.nonfinite_samples, 3 * (2 + 1));
        assert_eq!(c.clamped_estimates, 3 * 2);
        let mut q = world.query::<(&Pixel, &Radiance)>();
        for (p, r) in q.iter(&world) {
            let want = [Vec3::ZERO, Vec3::new(0.0, 0.5, 2.0), Vec3::splat(0.5), Vec3::ONE][p.x as usize];
            assert_eq!(r.0, want, "pixel {p:?}");
        }
    }
}
