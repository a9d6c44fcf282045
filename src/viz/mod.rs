//! Pictures of the photon map, written beside the render when the experiment asks for
//! them with `output: (debug: [...])`:
//! - `photons`: every stored photon of every map projected through the camera as one
//!   point (global: the colour of its power; caustic: yellow; shadow photons blue;
//!   antiphotons red);
//! - `kdtree`: the leaf cells of the global map's tree (`PhotonTree::leaf_boxes`) as box
//!   edges over the render dimmed to a quarter: the seed's Figure 1;
//! - `radius`: the gather radius per pixel as false colour, blue (0) to red (largest):
//!   `sppm`'s final per-pixel radius, or for the photon-map shaders the kNN radius of
//!   the global map at the first hit;
//! - `albedo`: the diffuse reflectance seen through mirrors ([`albedo`]), with the error
//!   the seed's 0.1 ambient term would add, in the run's notes.
//!
//! One output-stage system draws them after the film is assembled
//! ([`install`] adds it only when one of these names is requested).
pub mod albedo;
pub mod pictures;
pub mod raster;

use bevy_ecs::prelude::*;
use rayon::prelude::*;

use crate::ecs::builtin::assemble_film;
use crate::ecs::{Counters, DebugImages, DebugRequests, FilmRes, Hit, Notes, Pipeline, Pixel, RunSettings, SceneRes, Stage};
use crate::photon_map::{GatherScratch, PhotonFilter, PhotonTree, QueryStats};
use crate::render::photon_maps::{GatherRes, PhotonMaps};
use crate::scene::{Camera, Scene};

/// The debug picture names this module draws.
pub const PICTURES: [&str; 4] = ["photons", "kdtree", "radius", "albedo"];

/// A gather radius per pixel (row-major; NaN where there is none), left by a shading
/// variant that has one (`sppm`) for the `radius` picture.
#[derive(Resource, Clone, Debug)]
pub struct RadiusMap {
    pub width: u32,
    pub height: u32,
    pub radius: Vec<f32>,
    /// What the radius is, for the run's notes.
    pub what: String,
}

/// Adds the picture system to the output stage if the experiment asks for a picture.
pub fn install(p: &mut Pipeline, debug: &[String]) {
    if debug.iter().any(|d| PICTURES.contains(&d.as_str())) {
        p.schedule(Stage::Output, "debug_pictures").1.add_systems(debug_pictures.after(assemble_film));
    }
}

fn debug_pictures(world: &mut World) {
    let req = world.resource::<DebugRequests>().clone();
    let scene = world.resource::<SceneRes>().0.clone();
    let settings = world.resource::<RunSettings>().clone();
    let (w, h) = (settings.width, settings.height);
    let camera = Camera::new(&scene.camera, w, h);
    let maps = world.get_resource::<PhotonMaps>().cloned();
    let mut images = Vec::new();
    let mut notes = Vec::new();
    if req.wants("photons") {
        let mut list: Vec<(&dyn PhotonTree, bool)> = Vec::new();
        if let Some(m) = &maps {
            list.extend(m.global.as_deref().map(|t| (t, false)));
            list.extend(m.caustic.as_deref().map(|t| (t, true)));
        }
        if list.is_empty() {
            notes.push("debug picture `photons`: no photon map was built (an empty picture is written)".to_string());
        }
        let (film, counts) = pictures::photons_picture(&camera, w, h, &list);
        let mut c = world.resource_mut::<Counters>();
        c.add("debug_photons_drawn", counts.drawn);
        c.add("debug_photons_offscreen", counts.offscreen);
        images.push(("photons".to_string(), film));
    }
    if req.wants("kdtree") {
        let boxes = maps.as_ref().and_then(|m| m.global.as_ref()).map(|t| t.leaf_boxes()).unwrap_or_default();
        if boxes.is_empty() {
            notes.push("debug picture `kdtree`: no global photon map, so no cells (the dimmed render is written)".to_string());
        }
        let background = world.get_resource::<FilmRes>().map(|f| f.0.clone());
        images.push(("kdtree".to_string(), pictures::kdtree_picture(&camera, w, h, &boxes, background.as_ref())));
        world.resource_mut::<Counters>().add("debug_kdtree_cells", boxes.len() as u64);
    }
    if req.wants("radius") {
        let map = match world.get_resource::<RadiusMap>() {
            Some(m) => Some(m.clone()),
            None => knn_radius_map(world, &scene),
        };
        match map {
            Some(map) if (map.width, map.height) == (w, h) => {
                let (film, r_max) = pictures::radius_picture(&map);
                notes.push(format!("debug picture `radius`: {}, blue = 0 to red = {r_max:.5} scene units, black = none", map.what));
                images.push(("radius".to_string(), film));
            }
            _ => {
                notes.push("debug picture `radius`: this run has no gather radius (no photon map and no sppm); an empty picture is written".to_string());
                images.push(("radius".to_string(), crate::film::Film::new(w, h)));
            }
        }
    }
    if req.wants("albedo") {
        let hits: Vec<(crate::geometry::Ray, Option<crate::geometry::Hit>)> = camera_hits(world, w, h).iter().map(|h| (h.ray, h.hit)).collect();
        let film = albedo::albedo_film(&scene, &hits, w, h, settings.seed);
        let k = albedo::SEED_AMBIENT;
        notes.push(format!(
            "debug picture `albedo`: k_d through mirrors; an ambient term {k}·k_d (the seed's) added to a perfect image would give RMSE {:.5}",
            albedo::ambient_rmse(&film, k)
        ));
        images.push(("albedo".to_string(), film));
    }
    world.resource_mut::<DebugImages>().0.extend(images);
    world.resource_mut::<Notes>().0.extend(notes);
}

/// The kNN radius of the global map at each pixel's first hit, when the hit surface is
/// diffuse (the radius the photon-map shaders' density estimate uses there).
fn knn_radius_map(world: &mut World, scene: &Scene) -> Option<RadiusMap> {
    let maps = world.get_resource::<PhotonMaps>()?;
    let (tree, density) = (maps.global.clone()?, maps.global_density);
    // The gatherer with its automatic radii resolved, as the shaders use it.
    let gather = GatherRes(world.get_resource::<GatherRes>()?.0.resolved(density));
    let settings = world.resource::<RunSettings>().clone();
    let (w, h) = (settings.width as usize, settings.height as usize);
    let hits = camera_hits(world, settings.width, settings.height);
    let radius: Vec<f32> = hits
        .par_iter()
        .map_init(GatherScratch::new, |scratch, hit| {
            let Some(hit) = &hit.hit else { return f32::NAN };
            if !scene.bsdf(hit).has_diffuse() {
                return f32::NAN;
            }
            let filter = PhotonFilter::ALL.with_normal(hit.ng, PhotonFilter::DEFAULT_MIN_COS);
            let mut st = QueryStats::default();
            let g = gather.0.gather(tree.as_ref(), hit.p, &filter, scratch, &mut st);
            if g.r2.is_finite() && g.r2 > 0.0 { g.r2.sqrt() } else { f32::NAN }
        })
        .collect();
    Some(RadiusMap { width: w as u32, height: h as u32, radius, what: format!("{} radius of the global map at the first diffuse hit", tree.name()) })
}

/// Each pixel's camera ray and first hit (the `Hit` components) in row-major order; a
/// pixel without an entity gets a ray that hit nothing.
fn camera_hits(world: &mut World, width: u32, height: u32) -> Vec<Hit> {
    let w = width as usize;
    let mut hits = vec![Hit { ray: crate::geometry::Ray::new(glam::Vec3::ZERO, glam::Vec3::Z), hit: None }; w * height as usize];
    let mut q = world.query::<(&Pixel, &Hit)>();
    for (p, hit) in q.iter(world) {
        if let Some(slot) = hits.get_mut(p.y as usize * w + p.x as usize) {
            *slot = *hit;
        }
    }
    hits
}
