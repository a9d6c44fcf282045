//! "Leave out what a scene does not need" (docs/needs.md): scenes built to need and not to need
//! each stage, asserting on the report's `skipped` list and that the image does not
//! change when the skipped work is forced back in (by overriding the scene's features:
//! the forced work must find nothing — no caustic or shadow photons, zero indirect light).
mod common;
use common::*;
use glam::Vec3;
use photonlab::film::Film;
use photonlab::metrics::report::{Report, SkipRow};
use photonlab::run::{RunOptions, run_to_dir};
use photonlab::scene::{Albedo, CameraDesc, MaterialDesc, Projection, Scene, SceneDesc, SphereDesc};

fn mat(name: &str, kd: f32, ks: f32, le: f32) -> MaterialDesc {
    MaterialDesc {
        name: name.into(),
        diffuse: Albedo::Constant(Vec3::splat(kd)),
        reflective: Vec3::splat(ks),
        roughness: 0.0,
        emitted: Vec3::splat(le),
        ..MaterialDesc::default()
    }
}

/// A floor (y = 0, facing up) under a light (y = 1, facing down, black diffuse), seen
/// from above at an angle; optionally a mirror sphere at `mirror`.
fn plane_and_light(mirror: Option<Vec3>) -> SceneDesc {
    let c = Vec3::new;
    let mut triangles = quad_facing([c(-2., 0., -2.), c(2., 0., -2.), c(2., 0., 2.), c(-2., 0., 2.)], Vec3::Y, 0);
    triangles.extend(quad_facing([c(-0.5, 1., -0.5), c(0.5, 1., -0.5), c(0.5, 1., 0.5), c(-0.5, 1., 0.5)], Vec3::ZERO, 1));
    let spheres = mirror.map(|center| SphereDesc { center, radius: 0.3, material: 2 }).into_iter().collect();
    SceneDesc {
        name: "plane_and_light".into(),
        materials: vec![mat("floor", 0.6, 0.0, 0.0), mat("light", 0.0, 0.0, 8.0), mat("mirror", 0.0, 0.9, 0.0)],
        triangles,
        spheres,
        camera: CameraDesc { position: c(0.0, 3.0, 3.0), look_at: c(0.0, 0.0, 0.0), up: Vec3::Y, projection: Projection::Perspective { fov_deg: 50.0 } },
        background: Vec3::ZERO,
        ..Default::default()
    }
}

fn reason<'a>(r: &'a Report, system: &str) -> Option<&'a str> {
    r.skipped.iter().find(|s: &&SkipRow| s.system == system || s.stage == system).map(|s| s.reason.as_str())
}

/// Mean relative difference of the images' means, and their RMSE.
fn diff(a: &Film, b: &Film) -> (f32, f32) {
    let (ma, mb) = (a.mean().element_sum(), b.mean().element_sum());
    let mse: f32 = a.pixels.iter().zip(&b.pixels).map(|(x, y)| (*x - *y).length_squared()).sum::<f32>() / a.pixels.len() as f32;
    ((ma - mb).abs() / mb.max(1e-6), mse.sqrt())
}

/// RMSE between renders with seeds 1 and 2: the noise two equally good images differ by.
fn seed_noise(exp: &photonlab::experiment::Experiment, scene: impl Fn() -> Scene) -> f32 {
    let a = render_scene(exp, scene());
    let mut e2 = exp.clone();
    e2.seed = 2;
    let b = render_scene(&e2, scene());
    diff(&a.film, &b.film).1
}

const FG: &str = "photons: standard(count: 20000, caustic_count: 20000), shade: final_gather(spp: 4, gather_rays: 16, shadow_samples: 2)";

#[test]
fn a_plane_under_a_light_needs_no_photons_no_gather_no_shadow_photons() {
    let exp = experiment("inline", 32, 32, FG, "");
    let scene = Scene::build(plane_and_light(None));
    let out = render_scene(&exp, scene);
    let r = &out.report;
    assert_eq!(reason(r, "photons"), Some("shade variant `final_gather` reads no photon map for this scene and shadow_test `off` reads no shadow photons"));
    assert!(reason(r, "gather rays").is_some_and(|s| s.contains("indirect diffuse term is zero")), "{:?}", r.skipped);
    assert!(reason(r, "textures").is_some_and(|s| s.contains("no material is textured")), "{:?}", r.skipped);
    assert!(!r.counters.contains_key("photons_emitted_global"), "no photons cast: {:?}", r.counters);
    // Force the indirect term back in: the gather rays find nothing, the image is the same
    // within noise (the two runs consume their random streams differently).
    let mut forced = Scene::build(plane_and_light(None));
    forced.features.diffuse_interreflection = true;
    let full = render_scene(&exp, forced);
    assert!(reason(&full.report, "gather rays").is_none());
    assert!(full.report.counters.get("photons_emitted_global").copied().unwrap_or(0) > 0);
    assert!(out.film.mean().element_sum() > 0.01, "the floor is lit");
    let noise = seed_noise(&exp, || Scene::build(plane_and_light(None)));
    let (rel, rmse) = diff(&out.film, &full.film);
    assert!(rel < 0.03 && rmse < 1.5 * noise, "skipping changed the image: mean differs by {rel}, rmse {rmse} (seed-to-seed noise {noise})");
}

#[test]
fn shadow_photons_need_an_occluder() {
    let stages = "photons: standard(count: 20000, caustic_count: 0), shadow_test: full(), shade: final_gather(spp: 2, gather_rays: 8, shadow_samples: 2)";
    let exp = experiment("inline", 32, 32, stages, "");
    // A closed convex box lit by its ceiling: nothing can shadow anything.
    let out = render_scene(&exp, Scene::build(closed_box(0.5, 2.0)));
    let r = &out.report;
    assert_eq!(reason(r, "shadow_photons"), Some("no surface can shadow another (every face bounds the scene's convex hull): no shadow photons to cast"));
    assert!(reason(r, "shadow_test").is_some(), "nothing to test against: {:?}", r.skipped);
    assert!(reason(r, "gather rays").is_none(), "the box interreflects");
    // Forced: shadow photons are cast and none is stored (no light ray crosses two faces).
    let mut forced = Scene::build(closed_box(0.5, 2.0));
    forced.features.has_occluder = true;
    let full = render_scene(&exp, forced);
    assert_eq!(full.report.counters.get("shadow_photons_stored").copied(), Some(0), "{:?}", full.report.counters);
    let noise = seed_noise(&exp, || Scene::build(closed_box(0.5, 2.0)));
    let (rel, rmse) = diff(&out.film, &full.film);
    assert!(rel < 0.03 && rmse < 1.5 * noise, "mean differs by {rel}, rmse {rmse} (seed-to-seed noise {noise})");
    // A sphere in the box is an occluder: the stage runs and stores shadow photons.
    let mut desc = closed_box(0.5, 2.0);
    desc.spheres.push(SphereDesc { center: Vec3::new(0.0, -0.5, 0.0), radius: 0.3, material: 0 });
    let with = render_scene(&exp, Scene::build(desc));
    assert!(reason(&with.report, "shadow_photons").is_none(), "{:?}", with.report.skipped);
    assert!(with.report.counters.get("shadow_photons_stored").copied().unwrap_or(0) > 0);
}

#[test]
fn the_caustic_map_needs_a_mirror_in_front_of_a_light() {
    let stages = "photons: standard(count: 20000, caustic_count: 20000), shade: photon_direct_vis(spp: 2, shadow_samples: 2)";
    let exp = experiment("inline", 32, 32, stages, "");
    // A mirror above the downward-facing light: no light ray reaches it.
    let behind = render_scene(&exp, Scene::build(plane_and_light(Some(Vec3::new(0.0, 2.0, 0.0)))));
    let why = reason(&behind.report, "caustic map");
    assert!(why.is_some_and(|s| s.contains("behind all one-sided lights")), "{:?}", behind.report.skipped);
    assert_eq!(behind.report.counters.get("photons_emitted_caustic").copied(), Some(0));
    let mut forced = Scene::build(plane_and_light(Some(Vec3::new(0.0, 2.0, 0.0))));
    forced.features.caustic_reachable = true;
    let full = render_scene(&exp, forced);
    assert!(full.report.counters["photons_emitted_caustic"] > 0);
    assert_eq!(full.report.counters.get("photons_stored_caustic").copied(), Some(0), "no caustic path exists");
    assert_eq!(behind.film, full.film, "the caustic pass has its own random streams: the image is identical");
    // The same mirror below the light: caustics on the floor, the map is built.
    let front = render_scene(&exp, Scene::build(plane_and_light(Some(Vec3::new(0.0, 0.5, 0.0)))));
    assert!(reason(&front.report, "caustic map").is_none());
    assert!(front.report.counters["photons_stored_caustic"] > 0);
}

#[test]
fn the_cornell_box_with_a_mirror_needs_every_stage() {
    let stages = "photons: standard(count: 20000, caustic_count: 10000), shadow_test: full(), shade: final_gather(spp: 1, gather_rays: 4, shadow_samples: 1)";
    let exp = experiment(&seed_scene("cornell_box_reflective_sphere.obj"), 24, 24, stages, "");
    let r = render(&exp).report;
    for s in ["photons", "caustic map", "shadow_photons", "shadow_test", "gather rays", "global map lookups"] {
        assert!(reason(&r, s).is_none(), "{s} skipped: {:?}", r.skipped);
    }
    assert!(reason(&r, "textures").is_some());
    // The textured ring needs its texture.
    let exp = experiment(&seed_scene("reflective_ring.obj"), 16, 16, "shade: direct(spp: 1)", "");
    assert!(reason(&render(&exp).report, "textures").is_none());
}

#[test]
fn unused_textures_are_dropped_and_reported() {
    let mut desc = plane_and_light(None);
    desc.textures.push(photonlab::scene::Texture::new("t", 1, 1, vec![Vec3::ONE]));
    desc.materials.push(MaterialDesc { diffuse: Albedo::Texture(0), ..mat("unused", 0.0, 0.0, 0.0) });
    let scene = Scene::build(desc);
    assert!(scene.textures.is_empty());
    let out = render_scene(&experiment("inline", 8, 8, "shade: direct(spp: 1)", ""), scene);
    let why = reason(&out.report, "textures");
    assert_eq!(why, Some("1 texture(s) loaded but no primitive uses a textured material: dropped, no texture lookups"));
}

#[test]
fn a_scene_without_lights_is_black_with_a_note_in_report_json() {
    let dir = std::env::temp_dir().join(format!("photonlab-needs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("dark.ron");
    std::fs::write(
        &scene,
        "(camera: (position: (0, 3, 3), look_at: (0, 0, 0), up: (0, 1, 0), fov: 50), background: (0, 0, 0),\n\
         materials: {\"floor\": (diffuse: (0.6, 0.6, 0.6))},\n\
         shapes: [quad(corner: (-2, 0, -2), u: (0, 0, 4), v: (4, 0, 0), material: \"floor\")])",
    )
    .unwrap();
    let exp = experiment(&scene.display().to_string(), 16, 16, FG, "");
    let (run, out) = run_to_dir(&exp, &dir.join("runs"), None, None, &RunOptions::default()).unwrap();
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(run.join("report.json")).unwrap()).unwrap();
    let skipped = json["skipped"].as_array().unwrap();
    let photons = skipped.iter().find(|s| s["stage"] == "photons").expect("photons skipped");
    assert_eq!(photons["reason"], "the scene has no light: no photons to cast");
    assert!(json["notes"].as_array().unwrap().iter().any(|n| n == photonlab::run::NO_LIGHTS_NOTE), "{}", json["notes"]);
    assert!(out.film.pixels.iter().all(|p| *p == Vec3::ZERO), "an unlit scene on a black backdrop is black");
    let _ = std::fs::remove_dir_all(&dir);
}
