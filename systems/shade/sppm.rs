//! `sppm`: stochastic progressive photon mapping (Hachisuka & Jensen 2009, after
//! Hachisuka, Ogaki & Jensen 2008; pbrt-v4's `SPPMIntegrator` is the public reference
//! design this follows in outline). Each pass casts a fresh set of photons and traces
//! one jittered camera path per pixel to its first diffuse vertex (the visible point);
//! every photon landing within a pixel's radius of its visible point adds to the
//! pixel's flux, found through a hash grid over the landings (each point gathers) or
//! over the visible points (each landing scatters): the `grid` parameter, the same image
//! either way. After the pass every pixel shrinks its radius with α (2/3 by default), so
//! the bias and the noise both fall as passes go on: a consistent method, unlike a fixed
//! photon map whose error stops at its bias.
//!
//! Direct light at the visible point is estimated by the framework's
//! [`direct_light`](crate::render::direct_light) (light + cosine sampling with MIS) in
//! every pass; photons carry only light that bounced at least once (see
//! [`crate::render::sppm`]). The photon stages are not used (they skip themselves).
//!
//! At passes 1, 2, 4, 8, … and at the last pass (unless the run has only one) the
//! current image goes into `DebugImages` as `sppm_pass_NNNN` and into [`Snapshots`], so a
//! run with a reference reports its whole error-against-time curve (`report.json` →
//! `error_curve`).
use bevy_ecs::prelude::*;
use glam::Vec3;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use crate::ecs::{
    Counters, DebugImages, Hit, MemoryUsage, Notes, Pixel, Radiance, RayCounters, RunSettings, SceneRes, StageErrors, StageSystem, is_row_major,
    par_row_iter,
};
use crate::film::Film;
use crate::metrics::report::{Snapshot, Snapshots};
use crate::render::camera_sample;
use crate::render::sppm::grid::VisiblePointGrid;
use crate::render::sppm::landing_grid::{LandingGrid, SppmLanding};
use crate::render::sppm::pixel::PixelStats;
use crate::render::sppm::{CameraPoint, VisiblePoint, auto_initial_radius, camera_path, cast_landings, gather_landings, scatter_landings};
use crate::scene::Camera;
use crate::viz::RadiusMap;
use rayon::prelude::*;

#[derive(Clone, Debug, Serialize, Deserialize, Resource)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Passes (camera pass + photon pass) to run; 0 = until `seconds` is up.
    pub passes: u32,
    /// Photons emitted per pass.
    pub photons_per_pass: u64,
    /// Initial gather radius in scene units; 0 = automatic (about 8 photons of one pass
    /// per gather if photons spread evenly over the scene's surface area, at most a
    /// tenth of the scene's diagonal: [`auto_initial_radius`]).
    pub initial_radius: f32,
    /// Fraction of each pass's photons kept (Hachisuka et al. 2008, Eq. 6); in (0, 1).
    pub alpha: f32,
    /// Time budget for the passes in seconds (checked after each pass); 0 = off.
    pub seconds: f64,
    /// Shadow samples (light + cosine, MIS) for direct light per visible point and pass.
    pub shadow_samples: u32,
    /// Maximum mirror/glossy bounces of a camera path.
    pub max_depth: u32,
    /// Bounces after which a photon path is cut (Russian roulette ends most earlier).
    pub max_bounces: u32,
    /// Which side is hashed to pair photons with visible points; the image is the same
    /// bit for bit, only the cost differs. `visible_points`: the pass's visible points
    /// are hashed and every photon landing looks itself up (Hachisuka & Jensen 2009,
    /// pbrt-v4). `photons`: the landings are hashed and every visible point gathers
    /// them as soon as its camera path finds it (`render/sppm/landing_grid.rs`: no
    /// per-pixel visible-point arrays, no serial scatter). `auto`: `photons`.
    pub grid: Grid,
}

/// The side of the photon / visible-point pairing that is hashed (see [`Params::grid`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Grid {
    #[default]
    Auto,
    Photons,
    VisiblePoints,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            passes: 64,
            photons_per_pass: 100_000,
            initial_radius: 0.0,
            alpha: 2.0 / 3.0,
            seconds: 0.0,
            shadow_samples: 1,
            max_depth: 16,
            max_bounces: 16,
            grid: Grid::Auto,
        }
    }
}

impl StageSystem for Params {
    fn capabilities(&self, _scene: &crate::scene::Scene) -> crate::ecs::Capabilities {
        crate::ecs::Capabilities { casts_own_photons: true, ..Default::default() }
    }
    /// The suite's photons over 4 passes.
    fn set_budget(&mut self, budget: &crate::ecs::SuiteBudget) {
        (self.passes, self.photons_per_pass, self.shadow_samples) = (4, budget.photons.div_ceil(4), 2);
    }
    fn install(&self, world: &mut World, schedule: &mut Schedule) {
        world.insert_resource(self.clone());
        schedule.add_systems(shade);
    }
}

/// The name of the intermediate image after `pass` passes.
pub fn snapshot_name(pass: u32) -> String {
    format!("sppm_pass_{pass:04}")
}

#[allow(clippy::too_many_arguments)]
fn shade(
    mut q: Query<(&Pixel, &Hit, &mut Radiance)>,
    scene: Res<SceneRes>,
    settings: Res<RunSettings>,
    params: Res<Params>,
    mut counters: ResMut<Counters>,
    mut debug: ResMut<DebugImages>,
    mut memory: ResMut<MemoryUsage>,
    mut notes: ResMut<Notes>,
    mut errors: ResMut<StageErrors>,
    mut commands: Commands,
) {
    if params.passes == 0 && !(params.seconds > 0.0) {
        errors.0.push("sppm: passes is 0 and no time budget (seconds) is set: nothing to run".into());
        return;
    }
    if !(params.alpha > 0.0 && params.alpha < 1.0) {
        errors.0.push(format!("sppm: alpha must be in (0, 1), got {}", params.alpha));
        return;
    }
    // 0 is allowed: no photon is found, each pixel's statistics stay at their initial
    // radius (`PixelStats::update` ignores passes without photons) and the image is the
    // camera paths' own radiance (emitted + direct), like a photon map with no photons.
    if params.photons_per_pass > u32::MAX as u64 {
        errors.0.push(format!("sppm: photons_per_pass must be in 0..=2^32-1, got {}", params.photons_per_pass));
        return;
    }
    let scene = &scene.0;
    // A pass keeps its landings (and, while the grid is built, their chunks' lists
    // beside them) and a grid entry per landing: refuse before tracing a pass that would
    // not fit. Landings per photon as the photon stage estimates its stores.
    let estimate =
        (params.photons_per_pass as f64 * crate::render::photon_casting::expected_stores(scene, params.max_bounces) * BYTES_PER_LANDING as f64) as u64;
    if estimate > settings.memory_budget_bytes {
        errors.0.push(format!(
            "sppm: {} photons per pass would need about {:.1} MiB for their landings, over the memory budget of {:.1} MiB (raise memory_budget_mib or cast fewer per pass)",
            params.photons_per_pass,
            estimate as f64 / 1048576.0,
            settings.memory_budget_bytes as f64 / 1048576.0
        ));
        return;
    }
    let t0 = Instant::now();
    let (w, h) = (settings.width as usize, settings.height as usize);
    let r0 = if params.initial_radius > 0.0 { params.initial_radius } else { auto_initial_radius(scene, params.photons_per_pass) };
    notes.0.push(format!("sppm: initial radius {r0:.4} ({})", if params.initial_radius > 0.0 { "given" } else { "automatic" }));
    // The camera-hits stage's first ray and hit of each pixel, reused in pass 0 (it is
    // the same jittered sample 0): the pixels' own `Hit` column when they form one
    // row-major table (as spawned), else gathered by pixel index. Either way the passes
    // see the same hits, so the image does not depend on the table layout.
    let mut tables: Vec<_> = q.contiguous_iter_mut().map(|t| t.collect()).unwrap_or_default();
    let out = if let [(pixels, hits, radiance)] = tables.as_mut_slice()
        && is_row_major(pixels, settings.width, settings.height)
    {
        let hits: &[Hit] = hits;
        let out = run_passes(scene, &settings, &params, r0, t0, &|i| hits.get(i));
        let radiance: &mut [Radiance] = radiance;
        radiance.par_iter_mut().zip(&out.stats).for_each(|(r, s)| r.0 = s.radiance(out.passes));
        out
    } else {
        drop(tables);
        let mut first: Vec<Option<&Hit>> = vec![None; w * h];
        for (p, hit, _) in q.iter() {
            if let Some(slot) = first.get_mut(p.y as usize * w + p.x as usize) {
                *slot = Some(hit);
            }
        }
        let out = run_passes(scene, &settings, &params, r0, t0, &|i| first.get(i).copied().flatten());
        drop(first);
        for (p, _, mut rad) in q.iter_mut() {
            if let Some(s) = out.stats.get(p.y as usize * w + p.x as usize) {
                rad.0 = s.radiance(out.passes);
            }
        }
        out
    };
    let Outcome { stats, passes: pass, rays, landings, contributions, pixel_bytes, grid_bytes, landing_bytes, snapshots, images } = out;
    debug.0.extend(images);
    let radii = stats.iter().map(|s| if s.seen { s.radius } else { f32::NAN }).collect();
    commands.insert_resource(RadiusMap { width: settings.width, height: settings.height, radius: radii, what: "sppm final per-pixel radius".into() });
    commands.insert_resource(Snapshots(snapshots));
    rays.record(&mut counters);
    counters.add("sppm_passes", pass as u64);
    counters.add("photons_emitted_sppm", pass as u64 * params.photons_per_pass);
    counters.add("sppm_photon_landings", landings);
    counters.add("sppm_photon_contributions", contributions);
    memory.set("sppm_pixels", pixel_bytes as u64);
    memory.set("sppm_grid", grid_bytes as u64);
    memory.set("sppm_landings", landing_bytes as u64);
    let r_final: Vec<f32> = stats.iter().filter(|s| s.seen).map(|s| s.radius).collect();
    if !r_final.is_empty() {
        let mean = r_final.iter().sum::<f32>() / r_final.len() as f32;
        notes.0.push(format!("sppm: {pass} passes, mean final radius {mean:.4} (from {r0:.4})"));
    }
}

/// What the passes leave: each pixel's statistics and the run's totals.
struct Outcome {
    stats: Vec<PixelStats>,
    passes: u32,
    rays: RayCounters,
    landings: u64,
    contributions: u64,
    /// Bytes of the per-pixel working arrays, of the largest grid and of the largest
    /// pass's landings.
    pixel_bytes: usize,
    grid_bytes: usize,
    landing_bytes: usize,
    snapshots: Vec<Snapshot>,
    images: Vec<(String, Film)>,
}

/// Bytes a pass holds per photon landing: the landing, its copy in its chunk's list while
/// the pass joins them, and a grid entry.
const BYTES_PER_LANDING: usize = 2 * size_of::<SppmLanding>() + size_of::<(Vec3, u32)>();

/// Extra bytes per pixel of the scatter side's working arrays (this pass's visible
/// point, the photon pass's flux and count), beside the statistics both sides keep.
const SCATTER_BYTES_PER_PIXEL: usize = size_of::<Option<VisiblePoint>>() + size_of::<Vec3>() + size_of::<u32>();

/// Pixel `(x, y)`'s camera path of pass `pass`, non-finite results dropped (and counted).
#[allow(clippy::too_many_arguments)]
#[inline]
fn camera_point<'h>(
    scene: &crate::scene::Scene,
    camera: &Camera,
    settings: &RunSettings,
    params: &Params,
    first: &(dyn Fn(usize) -> Option<&'h Hit> + Sync),
    (x, y, pass): (usize, usize, u32),
    c: &mut RayCounters,
) -> CameraPoint {
    let index = (y * settings.width as usize + x) as u64;
    let (mut rng, jitter) = camera_sample(settings.seed, index, pass);
    let (ray, hit) = match first(index as usize) {
        Some(h) if pass == 0 => (h.ray, h.hit),
        _ => {
            let ray = camera.generate_ray(x as u32, y as u32, jitter);
            c.camera_rays += 1;
            let mut st = crate::geometry::TraversalStats::default();
            let hit = scene.bvh.closest_hit(&ray, f32::INFINITY, &mut st);
            c.bvh_nodes_visited += st.nodes_visited;
            c.prim_tests += st.prim_tests;
            (ray, hit)
        }
    };
    let mut point = camera_path(scene, ray, hit, params.max_depth, params.shadow_samples, &mut rng, c);
    if !point.ld.is_finite() {
        c.nonfinite_samples += 1;
        point.ld = Vec3::ZERO;
    }
    if point.vp.is_some_and(|v| !v.weight.is_finite() || !v.p.is_finite()) {
        c.nonfinite_samples += 1;
        point.vp = None;
    }
    point
}

/// Runs the passes. `first(i)` is pixel `i`'s camera-hits `Hit` (row-major index).
/// Each pass casts its photons first (they do not depend on the camera paths), then
/// pairs them with the camera pass's visible points on the side [`Params::grid`] picks.
/// Every per-pixel step runs in parallel over the pixels (the arrays are also first
/// touched there, so the kernel's page faults are shared by the threads).
fn run_passes<'h>(
    scene: &crate::scene::Scene,
    settings: &RunSettings,
    params: &Params,
    r0: f32,
    t0: Instant,
    first: &(dyn Fn(usize) -> Option<&'h Hit> + Sync),
) -> Outcome {
    let (w, h) = (settings.width as usize, settings.height as usize);
    let npix = w * h;
    let scatter = params.grid == Grid::VisiblePoints;
    let mut stats: Vec<PixelStats> = (0..npix).into_par_iter().map(|_| PixelStats::new(r0)).collect();
    // The scatter side's arrays: this pass's visible points (what the landings look up),
    // and the flux and count they collect. The gather side needs none of them.
    let scatter_len = if scatter { npix } else { 0 };
    let mut vps: Vec<Option<VisiblePoint>> = (0..scatter_len).into_par_iter().map(|_| None).collect();
    let mut phi: Vec<Vec3> = (0..scatter_len).into_par_iter().map(|_| Vec3::ZERO).collect();
    let mut m: Vec<u32> = vec![0u32; scatter_len];
    let camera = Camera::new(&scene.camera, settings.width, settings.height);
    let mut out = Outcome {
        stats: Vec::new(),
        passes: 0,
        rays: RayCounters::default(),
        landings: 0,
        contributions: 0,
        pixel_bytes: npix * (size_of::<PixelStats>() + if scatter { SCATTER_BYTES_PER_PIXEL } else { 0 }),
        grid_bytes: 0,
        landing_bytes: 0,
        snapshots: Vec::new(),
        images: Vec::new(),
    };
    let mut pass = 0u32;
    loop {
        let _span = tracing::info_span!("sppm_pass", pass).entered();
        let (landings, photon_rays) = cast_landings(scene, settings.seed, pass as u64, params.photons_per_pass, params.max_bounces);
        out.rays += photon_rays;
        out.landings += landings.len() as u64;
        out.landing_bytes = out.landing_bytes.max(landings.len() * size_of::<SppmLanding>());
        if scatter {
            // Camera pass: one jittered path per pixel, in parallel by row.
            let rows = vps.par_chunks_mut(w.max(1)).zip(stats.par_chunks_mut(w.max(1)));
            out.rays += par_row_iter(rows, "sppm_camera", None, |y, (vp_row, stats_row), c| {
                for (x, (vp_out, st)) in vp_row.iter_mut().zip(stats_row).enumerate() {
                    let point = camera_point(scene, &camera, settings, params, first, (x, y, pass), c);
                    *vp_out = point.vp;
                    st.ld += point.ld;
                    st.seen |= point.vp.is_some();
                }
            });
            let grid = {
                let _s = tracing::info_span!("sppm_grid", pass).entered();
                // Straight from the visible points and the radii (no gathered copy of both).
                VisiblePointGrid::build_from(npix, |i| vps[i].map(|v| (v.p, stats[i].radius)))
            };
            out.grid_bytes = out.grid_bytes.max(grid.memory_bytes());
            out.contributions += scatter_landings(&grid, &vps, &landings, &mut phi, &mut m);
            (stats.par_iter_mut(), phi.par_iter_mut(), m.par_iter_mut()).into_par_iter().for_each(|(s, phi, m)| {
                s.update(*m, *phi, params.alpha);
                *phi = Vec3::ZERO;
                *m = 0;
            });
        } else {
            let grid = {
                let _s = tracing::info_span!("sppm_grid", pass).entered();
                // Radii only shrink, but the largest one now bounds the cells tighter than r0.
                let r_max = stats.par_iter().map(|s| s.radius).reduce(|| 0.0, f32::max);
                // Few landings: list each in every cell it reaches, so a point reads one
                // bucket; the table then has at most 8 entries per landing, ≤ one per pixel.
                LandingGrid::build(&landings, r_max, 8 * landings.len() <= npix)
            };
            out.grid_bytes = out.grid_bytes.max(grid.memory_bytes());
            let contributions = AtomicU64::new(0);
            // Camera pass, gather and update in one parallel loop over the rows.
            out.rays += par_row_iter(stats.par_chunks_mut(w.max(1)), "sppm_camera", None, |y, stats_row, c| {
                let (mut scratch, mut row_contributions) = (Vec::new(), 0u64);
                for (x, st) in stats_row.iter_mut().enumerate() {
                    let point = camera_point(scene, &camera, settings, params, first, (x, y, pass), c);
                    st.ld += point.ld;
                    if let Some(vp) = &point.vp {
                        st.seen = true;
                        let (phi, m) = gather_landings(&grid, &landings, vp, st.radius, &mut scratch, c);
                        row_contributions += m as u64;
                        st.update(m, phi, params.alpha);
                    }
                }
                contributions.fetch_add(row_contributions, Ordering::Relaxed);
            });
            out.contributions += contributions.into_inner();
        }
        pass += 1;
        let out_of_time = params.seconds > 0.0 && t0.elapsed().as_secs_f64() >= params.seconds;
        let done = out_of_time || (params.passes > 0 && pass >= params.passes) || crate::ecs::cancel::requested();
        // A one-pass run records no snapshot: it would be the final image, written twice
        // (its error is the report's own).
        if (pass.is_power_of_two() || done) && !(done && pass == 1) {
            let mut img = Film::new(settings.width, settings.height);
            img.pixels.par_iter_mut().zip(&stats).for_each(|(o, s)| *o = s.radiance(pass));
            let name = snapshot_name(pass);
            out.snapshots.push(Snapshot { image: name.clone(), pass, photons: pass as u64 * params.photons_per_pass, seconds: t0.elapsed().as_secs_f64() });
            out.images.push((name, img));
        }
        if done {
            break;
        }
    }
    out.stats = stats;
    out.passes = pass;
    out
}
