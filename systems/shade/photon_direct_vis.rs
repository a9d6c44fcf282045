//! `photon_direct_vis`: photon mapping with the global map visualised directly at the
//! first diffuse hit (Jensen 1996, "Global Illumination Using Photon Maps", §3 — the
//! "approximate" evaluation): emitted + direct light by shadow rays + caustic map +
//! global map (indirect photons only), plus mirror/glossy recursion. Fast, but shows
//! the global map's low-frequency noise; `final_gather` hides it.
use bevy_ecs::prelude::*;
use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::ecs::{Counters, Hit, Notes, Pixel, Radiance, RayCounters, RunSettings, SceneRes, StageSystem, progress_bar};
use crate::geometry::Ray;
use crate::photon_map::GatherScratch;
use crate::render::direct_light_ratio::direct_light_ratio_parts;
use crate::render::photon_lookup::PhotonLookup;
use crate::render::photon_maps::{GatherRes, Kernel, PhotonMaps};
use crate::render::ratio_filter::PixelSplit;
use crate::render::shadow_classify::ShadowClassifier;
use crate::render::shadow_rays_image::{PixelMarks, ShadowShading};
use crate::render::{direct_light_tested, shade_pixels_with};
use crate::sampling::Rng;
use crate::scene::Scene;

#[derive(Clone, Debug, Serialize, Deserialize, Resource)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Camera samples per pixel.
    pub spp: u32,
    /// Shadow rays per shading point.
    pub shadow_samples: u32,
    /// Maximum mirror/glossy bounces.
    pub max_depth: u32,
    /// Density-estimation kernel.
    pub kernel: Kernel,
    /// Which terms to render: `all`, or one of them alone (`emitted`, `direct`,
    /// `caustic`, `global`) to look at a map by itself.
    pub terms: Terms,
    /// With `direct_light: ratio`: filter the shadow rays' visible fraction over this many
    /// pixels each way before it scales the closed form (Heitz et al. 2018 §5,
    /// `render::ratio_filter`); 0 = off. Other direct-light estimators ignore it.
    pub ratio_filter: u32,
    /// With `ratio_filter`: trace the shadow rays at one pixel in this many (a diagonal
    /// pattern, interleaved sampling after Keller & Heidrich 2001); the filter gives the
    /// pixels between their neighbours' visible fraction, the closed form stays per pixel.
    /// 1 = every pixel. Ignored without the filter. A pixel with no alike neighbour that
    /// traced rays (an isolated pixel of a thin object) gets no penumbra light: keep the
    /// stride below the filter's radius.
    pub shadow_ray_stride: u32,
}

/// The terms of the photon-mapping estimate, to render one alone.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Terms {
    #[default]
    All,
    Emitted,
    Direct,
    Caustic,
    Global,
}

impl Terms {
    fn has(self, t: Terms) -> bool {
        self == Terms::All || self == t
    }
}

impl Default for Params {
    fn default() -> Self {
        Params { spp: 4, shadow_samples: 4, max_depth: 16, kernel: Kernel::Box, terms: Terms::All, ratio_filter: 0, shadow_ray_stride: 1 }
    }
}

impl StageSystem for Params {
    /// The global map at the first diffuse hit only (direct light comes by shadow rays),
    /// the caustic map there too, and the shadow test before the shadow rays.
    fn capabilities(&self, _scene: &crate::scene::Scene) -> crate::ecs::Capabilities {
        let reads_maps = crate::ecs::MapReads { global: true, global_first_hit_only: true, caustic: true };
        crate::ecs::Capabilities { reads_maps, consults_shadow_test: true, ..Default::default() }
    }
    fn set_budget(&mut self, budget: &crate::ecs::SuiteBudget) {
        (self.spp, self.shadow_samples) = (budget.spp, 2);
    }
    fn install(&self, world: &mut World, schedule: &mut Schedule) {
        world.insert_resource(self.clone());
        schedule.add_systems(shade);
    }
}

#[allow(clippy::too_many_arguments)]
fn shade(
    mut q: Query<(&Pixel, &Hit, &mut Radiance)>,
    scene: Res<SceneRes>,
    settings: Res<RunSettings>,
    params: Res<Params>,
    maps: Option<Res<PhotonMaps>>,
    gather: Option<Res<GatherRes>>,
    mut counters: ResMut<Counters>,
    mut notes: ResMut<Notes>,
    mut shadow: ShadowShading,
) {
    if params.shadow_ray_stride > 1 && params.ratio_filter == 0 {
        notes
            .0
            .push(format!("photon_direct_vis: shadow_ray_stride {} ignored: it needs ratio_filter > 0 to fill the pixels between", params.shadow_ray_stride));
    }
    if params.ratio_filter > 0 && !crate::render::direct_light_ratio::ratio_applies(&scene.0) {
        notes.0.push(format!(
            "photon_direct_vis: ratio_filter {} ignored: it filters the ratio estimator's visible fraction, and direct light here is not the ratio estimator (`direct_light: ratio`)",
            params.ratio_filter
        ));
    }
    let lookup = PhotonLookup::new(maps.as_deref(), gather.as_deref(), params.kernel);
    let classifier = shadow.classifier(maps.as_deref(), gather.as_deref(), scene.0.lights.num_lights);
    let marks = shadow.marks(&settings);
    run(q.reborrow(), &scene.0, &settings, &params, &lookup, &classifier, marks.as_ref(), &mut counters);
    shadow.finish(marks, q.iter().map(|(p, _, r)| (p, r)));
}

#[allow(clippy::too_many_arguments)]
fn run(
    mut q: Query<(&Pixel, &Hit, &mut Radiance)>,
    scene: &Scene,
    settings: &RunSettings,
    params: &Params,
    lookup: &PhotonLookup,
    shadow: &ShadowClassifier,
    marks: Option<&PixelMarks>,
    counters: &mut Counters,
) {
    let pb = progress_bar(settings.progress, settings.height as u64, "shade");
    // The split estimate for the ratio filter: only when the ratio estimator runs and the
    // direct term is rendered.
    let filter = params.ratio_filter > 0 && params.terms.has(Terms::Direct) && crate::render::direct_light_ratio::ratio_applies(scene);
    // Made in parallel: the first touch of its fresh pages (7 MB at 500x500) is then
    // shared by the threads instead of run serially before the shading starts.
    let n = if filter { settings.width as usize * settings.height as usize } else { 0 };
    let mut splits: Vec<PixelSplit> = {
        use rayon::prelude::*;
        (0..n).into_par_iter().map(|_| PixelSplit::default()).collect()
    };
    let c = shade_pixels_with(q.reborrow(), scene, settings, params.spp, pb.as_ref(), &mut splits, |s, rng, c, split| {
        thread_local!(static SCRATCH: std::cell::RefCell<GatherScratch> = std::cell::RefCell::new(GatherScratch::new()));
        let before = c.shadow_rays;
        // Interleaved: with a stride n, only every n-th pixel along each row (the pattern
        // shifted by one per row and per sample) traces its shadow rays; the filter gives
        // the others their neighbours' fraction.
        let stride = params.shadow_ray_stride.max(1);
        let split = split.map(|sp| (sp, if (s.pixel.x + s.pixel.y + s.sample) % stride == 0 { params.shadow_samples } else { 0 }));
        let l = SCRATCH.with(|sc| radiance_split(scene, params, lookup, shadow, s.ray, s.hit.copied(), rng, &mut sc.borrow_mut(), c, split));
        if let Some(m) = marks {
            m.mark(s.pixel, c.shadow_rays > before);
        }
        l
    });
    c.record(counters);
    if filter {
        let _span = tracing::info_span!("ratio_filter", radius = params.ratio_filter).entered();
        apply_ratio_filter(q.reborrow(), settings, &mut splits, params.ratio_filter as usize);
    }
}

/// Adds each pixel's filtered penumbra light to its `Radiance`: into the pixels' own
/// column, row by row in parallel, when they form one row-major table (as spawned; the
/// split records were filled only then), else by pixel index.
fn apply_ratio_filter(mut q: Query<(&Pixel, &Hit, &mut Radiance)>, settings: &RunSettings, splits: &mut [PixelSplit], radius: usize) {
    use crate::render::ratio_filter::{resolve, resolve_into};
    use rayon::prelude::*;
    let w = settings.width as usize;
    let mut tables: Vec<_> = q.contiguous_iter_mut().map(|t| t.collect()).unwrap_or_default();
    if let [(pixels, _, radiance)] = tables.as_mut_slice()
        && crate::ecs::is_row_major(pixels, settings.width, settings.height)
    {
        let radiance: &mut [Radiance] = radiance;
        resolve_into(splits, w, radius, radiance.par_chunks_mut(w.max(1)), |r, v| r.0 += v);
        return;
    }
    drop(tables);
    let add = resolve(splits, w, radius);
    for (p, _, mut r) in q.iter_mut() {
        if let Some(a) = add.get(p.y as usize * w + p.x as usize) {
            r.0 += *a;
        }
    }
}

/// One camera sample's radiance (see [`radiance_split`]).
#[allow(clippy::too_many_arguments)]
pub fn radiance(
    scene: &Scene,
    params: &Params,
    lookup: &PhotonLookup,
    shadow: &ShadowClassifier,
    ray: Ray,
    hit: Option<crate::geometry::Hit>,
    rng: &mut Rng,
    scratch: &mut GatherScratch,
    c: &mut RayCounters,
) -> Vec3 {
    radiance_split(scene, params, lookup, shadow, ray, hit, rng, scratch, c, None)
}

/// One camera sample's radiance. With `split = (record, rays)`, the ratio estimator's
/// penumbra part at the first diffuse vertex, estimated with `rays` shadow rays (0: none,
/// the filter lends the fraction), is left out of the result and added to the record
/// instead, for [`crate::render::ratio_filter`] to apply after filtering (the scene must
/// use the ratio estimator).
#[allow(clippy::too_many_arguments)]
fn radiance_split(
    scene: &Scene,
    params: &Params,
    lookup: &PhotonLookup,
    shadow: &ShadowClassifier,
    mut ray: Ray,
    mut hit: Option<crate::geometry::Hit>,
    rng: &mut Rng,
    scratch: &mut GatherScratch,
    c: &mut RayCounters,
    mut split: Option<(&mut PixelSplit, u32)>,
) -> Vec3 {
    let mut l = Vec3::ZERO;
    let mut beta = Vec3::ONE;
    let mut path_length = 0.0f32;
    for depth in 0..=params.max_depth {
        let t = params.terms;
        let Some(h) = hit else {
            if t.has(Terms::Emitted) {
                l += beta * scene.background;
            }
            break;
        };
        if t.has(Terms::Emitted) {
            l += beta * scene.emitted(&h);
        }
        path_length += h.t;
        let bsdf = scene.bsdf(&h);
        if bsdf.has_diffuse() {
            if t.has(Terms::Direct) {
                match split.take() {
                    Some((sp, rays)) if params.shadow_samples > 0 && !scene.lights.is_empty() => {
                        let parts = direct_light_ratio_parts(scene, h.p, h.ng, &bsdf, rays, shadow, rng, c);
                        l += beta * parts.lit;
                        sp.add(&parts, beta, params.spp, path_length, h.ng);
                    }
                    _ => l += beta * direct_light_tested(scene, h.p, h.ng, &bsdf, params.shadow_samples, shadow, rng, c),
                }
            }
            if t == Terms::All {
                // Both photon terms at once (one radiance-photon lookup when its entries
                // hold the caustic paths too).
                l += beta * lookup.first_hit(h.p, h.ng, bsdf.kd, scratch, c);
            }
            if t == Terms::Caustic {
                l += beta * lookup.caustic(h.p, h.ng, bsdf.kd, scratch, c);
            }
            if t == Terms::Global {
                l += beta * lookup.global(h.p, h.ng, bsdf.kd, true, scratch, c);
            }
        }
        if !bsdf.has_specular() || depth == params.max_depth {
            break;
        }
        // Follow the mirror / glossy lobe only (the diffuse lobe is estimated above).
        let Some(next) = crate::render::specular::specular_bounce(&ray, &h, &bsdf, &mut beta, rng) else { break };
        ray = next;
        hit = crate::render::specular::trace_counted(scene, &ray, c);
    }
    l
}
