//! Round trips: a scene exported to Mitsuba 3 XML and read back by photonlab's own Mitsuba
//! loader ([`crate::scene::mitsuba`]) is the scene written ([`equivalent::differences`]),
//! for every surface and light kind, the shipped RON scenes and the seed's scenes; what
//! Mitsuba cannot express is approximated with a note naming the difference.
use std::path::{Path, PathBuf};

use glam::Vec3;

use super::equivalent::{Tolerance, differences};
use super::*;
use crate::scene::desc::{Albedo, MaterialDesc};
use crate::scene::surface::{ConductorDesc, Surface};

const TOL: Tolerance = Tolerance { rel: 1e-5, sidedness: false };

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh temporary directory for one test.
fn tmp(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("photonlab-export-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Exports `desc` into `dir` and loads the XML back.
fn round_trip(desc: &SceneDesc, dir: &Path, name: &str) -> (SceneDesc, Exported) {
    let xml = dir.join(format!("{name}.xml"));
    let e = export(desc, name, &xml, &ExportOptions { resolution: Some((32, 24)), spp: Some(16) }).unwrap_or_else(|err| panic!("{name}: {err:#}"));
    let back = crate::scene::load::load_scene(&xml).unwrap_or_else(|err| panic!("{name}: reading back {}: {err:#}", xml.display()));
    (back, e)
}

fn ron(text: &str) -> SceneDesc {
    crate::scene::ron_scene::parse_ron_scene(text, Path::new("t.ron"), &repo().join("scenes")).unwrap()
}

/// Every lobe photonlab has (alone and over a diffuse or textured base, both-sided and
/// front-only) and every light kind comes back as written.
#[test]
fn every_surface_and_light_round_trips() {
    let text = r#"(
      camera: (position: (0, 1, 6), look_at: (0, 0, 0), fov: 35),
      materials: {
        "matte": (diffuse: (0.5, 0.4, 0.3)),
        "wood": (texture: "wood.ppm"),
        "front": (diffuse: (0.2, 0.3, 0.4), one_sided: true),
        "glass": (dielectric: (ior: 1.5)),
        "water": (dielectric: (ior: 1.33, ext_ior: 1.1, transmittance: (0.9, 0.95, 1))),
        "frosted": (dielectric: (ior: 1.45, roughness: 0.2)),
        "pane": (thin_dielectric: (ior: 1.52, reflectance: (0.5, 0.5, 0.5))),
        "gold": (conductor: (preset: "Au", roughness: 0.15)),
        "copper": (conductor: (preset: "Cu"), one_sided: true),
        "custom": (conductor: (eta: (0.2, 0.9, 1.1), k: (3.9, 2.5, 2.1), roughness: 0.3)),
        "mirror": (conductor: ()),
        "seed mirror": (diffuse: (0.1, 0.1, 0.1), reflective: (0.6, 0.4, 0.2)),
        "coated": (diffuse: (0.3, 0.3, 0.3), conductor: (preset: "Ag", reflectance: (0.5, 0.5, 0.5))),
        "lamp": (emitted: (5, 4, 3)),
      },
      shapes: [
        quad(corner: (-3, -1, -3), u: (0, 0, 6), v: (6, 0, 0), material: "wood", two_sided: true),
        quad(corner: (-3, -1, -3), u: (6, 0, 0), v: (0, 4, 0), material: "matte", two_sided: true),
        quad(corner: (-3, -1, -2.9), u: (1, 0, 0), v: (0, 1, 0), material: "front", two_sided: true),
        quad(corner: (-1, 2.9, -1), u: (0.5, 0, 0), v: (0, 0, 0.5), material: "lamp", two_sided: true),
        quad(corner: (2, -1, 1), u: (0, 1, 0), v: (0, 0, 1), material: "pane", two_sided: true),
        sphere(center: (-2, 0, 0), radius: 0.4, material: "glass"),
        sphere(center: (-1, 0, 0), radius: 0.4, material: "water"),
        sphere(center: (0, 0, 0), radius: 0.4, material: "frosted"),
        sphere(center: (1, 0, 0), radius: 0.4, material: "gold"),
        sphere(center: (2, 0, 0), radius: 0.4, material: "copper"),
        sphere(center: (-2, 1, 0), radius: 0.4, material: "custom"),
        sphere(center: (-1, 1, 0), radius: 0.4, material: "mirror"),
        sphere(center: (0, 1, 0), radius: 0.4, material: "seed mirror"),
        sphere(center: (1, 1, 0), radius: 0.4, material: "coated"),
      ],
      lights: [
        point(position: (0, 2, 1), intensity: (10, 9, 8)),
        spot(position: (1, 2, 2), look_at: (0, 0, 0), intensity: (50, 40, 30), cutoff: 30, beam_width: 10),
        spot(position: (0, 2.5, 0), look_at: (0, 0, 0), intensity: (5, 5, 5)),
        directional(direction: (0.3, -1, -0.2), irradiance: (2, 2, 2)),
        environment(radiance: (0.1, 0.2, 0.3)),
        environment(map: "sky_textures/sky.exr", scale: 2.0, transform: (rotate_y_deg: 60, rotate_x_deg: 10)),
      ],
    )"#;
    let desc = ron(text);
    let dir = tmp("every");
    let (back, e) = round_trip(&desc, &dir, "every");
    let diff = differences(&desc, &back, TOL);
    assert!(diff.is_empty(), "{}", diff.join("\n"));
    assert_eq!(back.lights.len(), 6);
    assert!(e.notes.is_empty(), "an exact export notes nothing: {:?}", e.notes);
    let xml = std::fs::read_to_string(&e.xml).unwrap();
    for plugin in ["dielectric", "roughdielectric", "thindielectric", "roughconductor", "blendbsdf", "point", "spot", "directional", "constant", "envmap"] {
        assert!(xml.contains(&format!("type=\"{plugin}\"")), "no {plugin} in\n{xml}");
    }
    // The comparison can fail: a changed index is a difference.
    let mut other = back.clone();
    let glass = other.materials.iter_mut().find(|m| m.name == "glass").unwrap();
    glass.surface = Surface::Dielectric(crate::scene::surface::DielectricDesc { ior: 1.6, ..Default::default() });
    assert!(!differences(&desc, &other, TOL).is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

/// The scenes shipped in RON export exactly (their Mitsuba references are rendered from
/// these files) and read back as written.
#[test]
fn shipped_ron_scenes_round_trip() {
    let dir = tmp("shipped");
    for name in ["cornell_glass", "point_lens", "metal_ring", "sds", "environment_constant", "environment_map"] {
        let desc = crate::scene::load::load_scene(&repo().join(format!("scenes/{name}.ron"))).unwrap();
        assert!(desc.warnings.is_empty(), "{name}: {:?}", desc.warnings);
        let (back, e) = round_trip(&desc, &dir, name);
        assert!(e.notes.is_empty(), "{name}: {:?}", e.notes);
        // Rings become Mitsuba cylinders and meshed annuli: compared by `ring_surfaces`.
        let (desc, back) = if desc.rings.is_empty() { (desc, back) } else { strip_rings(&desc, back) };
        let diff = differences(&desc, &back, TOL);
        assert!(diff.is_empty(), "{name}:\n{}", diff.join("\n"));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `desc` without its rings, and `back` without the triangles of the rings' materials,
/// after checking that those triangles are the rings' surfaces.
fn strip_rings(desc: &SceneDesc, mut back: SceneDesc) -> (SceneDesc, SceneDesc) {
    let mut original = desc.clone();
    let rings = std::mem::take(&mut original.rings);
    let ring_ids: Vec<String> = rings.iter().map(|r| unique_id(&desc.materials[r.material as usize].name, r.material as usize, &[])).collect();
    let (ring_tris, rest): (Vec<_>, Vec<_>) = back.triangles.into_iter().partition(|t| ring_ids.contains(&back.materials[t.material as usize].name));
    back.triangles = rest;
    for r in &rings {
        ring_surfaces(r, &ring_tris);
    }
    (original, back)
}

/// Every vertex lies on the ring's walls or end annuli, and the triangles' total area is
/// the ring's (2π (r_in + r_out) h + 2π (r_out² − r_in²)) within the tessellation's error.
fn ring_surfaces(r: &crate::scene::desc::RingDesc, tris: &[TriangleDesc]) {
    let half = r.height * 0.5;
    for p in tris.iter().flat_map(|t| t.p) {
        let (d, y) = (Vec3::new(p.x - r.center.x, 0.0, p.z - r.center.z).length(), p.y - r.center.y);
        let on_wall = ((d - r.r_in).abs() < 1e-3 || (d - r.r_out).abs() < 1e-3) && y.abs() <= half + 1e-4;
        let on_end = (y.abs() - half).abs() < 1e-4 && d >= r.r_in - 1e-3 && d <= r.r_out * 1.001;
        assert!(on_wall || on_end, "vertex {p:?} is off the ring {r:?}");
    }
    let area: f32 = tris.iter().map(|t| 0.5 * (t.p[1] - t.p[0]).cross(t.p[2] - t.p[0]).length()).sum();
    let tau = std::f32::consts::TAU;
    let expected = tau * (r.r_in + r.r_out) * r.height + tau * (r.r_out * r.r_out - r.r_in * r.r_in);
    assert!((area / expected - 1.0).abs() < 5e-3, "ring area {area} vs {expected}");
}

/// The seed's scenes export; their backdrop (seen, never lighting) is left out with a
/// warning, and with it set to black the file reads back as the scene.
#[test]
fn seed_scenes_export_naming_what_differs() {
    let dir = tmp("seed");
    let scenes = [
        "cornell_box.obj",
        "cornell_box_diffuse_sphere.obj",
        "cornell_box_reflective_sphere.obj",
        "reflective_ring.obj",
        "two_lights.obj",
        "bunny_1k_test.obj",
    ];
    for name in scenes {
        let desc = crate::scene::load::load_scene(&repo().join("scenes").join(name)).unwrap();
        let stem = name.trim_end_matches(".obj");
        let (back, e) = round_trip(&desc, &dir, stem);
        let backdrop = e.notes.iter().any(|n| n.starts_with("warning: the scene's background") && n.contains("Mitsuba shows black"));
        assert_eq!(backdrop, desc.background != Vec3::ZERO, "{name}: {:?}", e.notes);
        let mut black = desc.clone();
        black.background = Vec3::ZERO;
        let (black, back) = if black.rings.is_empty() { (black, back) } else { strip_rings(&black, back) };
        let diff = differences(&black, &back, TOL);
        assert!(diff.is_empty(), "{name}:\n{}", diff.join("\n"));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The seed's Phong lobe has no Mitsuba BSDF: written as a Beckmann `none` conductor of
/// alpha = roughness tinted by `reflective`, with a note naming the difference.
#[test]
fn the_seed_phong_lobe_is_approximated_with_a_note() {
    let desc = ron(r#"(
      camera: (position: (0, 0, 5), look_at: (0, 0, 0), fov: 30),
      background: (0, 0, 0),
      materials: { "glossy": (diffuse: (0.2, 0.2, 0.2), reflective: (0.5, 0.4, 0.3), roughness: 0.2), "lamp": (emitted: (1, 1, 1)) },
      shapes: [
        sphere(center: (0, 0, 0), radius: 1, material: "glossy"),
        quad(corner: (-1, 2, -1), u: (2, 0, 0), v: (0, 0, 2), material: "lamp", two_sided: true),
      ],
    )"#);
    let dir = tmp("phong");
    let (back, e) = round_trip(&desc, &dir, "phong");
    let note = e.notes.iter().find(|n| n.contains("`glossy`")).unwrap_or_else(|| panic!("{:?}", e.notes));
    assert!(note.contains("Phong") && note.contains("Beckmann") && note.contains("alpha 0.2"), "{note}");
    let xml = std::fs::read_to_string(&e.xml).unwrap();
    assert!(xml.contains("value=\"beckmann\"") && !xml.contains("value=\"ggx\""), "{xml}");
    // Read back: the conductor the note describes (the loader draws Beckmann as GGX).
    let m: &MaterialDesc = &back.materials[back.spheres[0].material as usize];
    assert_eq!(m.diffuse, Albedo::Constant(Vec3::splat(0.2)));
    let Surface::Conductor(ConductorDesc { eta, k, alpha, reflectance }) = m.surface else { panic!("{:?}", m.surface) };
    assert_eq!((eta, k), (ConductorDesc::default().eta, ConductorDesc::default().k));
    assert!((alpha - 0.2).abs() < 1e-6 && reflectance.abs_diff_eq(Vec3::new(0.5, 0.4, 0.3), 1e-5), "{alpha} {reflectance:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// What Mitsuba cannot express is refused with the reason.
#[test]
fn inexpressible_scenes_are_refused() {
    let dir = tmp("refused");
    let out = dir.join("x.xml");
    let opts = ExportOptions { resolution: Some((16, 16)), spp: None };
    let ortho = ron(r#"(camera: (position: (0, 0, 5), look_at: (0, 0, 0), size: 2), background: (0, 0, 0),
        materials: { "m": (diffuse: (1, 1, 1), emitted: (1, 1, 1)) },
        shapes: [ quad(corner: (0, 0, 0), u: (1, 0, 0), v: (0, 1, 0), material: "m", two_sided: true) ])"#);
    let err = format!("{:#}", export(&ortho, "o", &out, &opts).unwrap_err());
    assert!(err.contains("orthographic"), "{err}");
    // A one-sided face lit from behind by an environment.
    let one_sided = ron(r#"(camera: (position: (0, 0, 5), look_at: (0, 0, 0), fov: 30),
        materials: { "m": (diffuse: (1, 1, 1)) },
        shapes: [ quad(corner: (0, 0, 0), u: (1, 0, 0), v: (0, 1, 0), material: "m") ],
        lights: [ environment(radiance: (1, 1, 1)) ])"#);
    let err = format!("{:#}", export(&one_sided, "s", &out, &opts).unwrap_err());
    assert!(err.contains("one-sided") && err.contains("two_sided: true"), "{err}");
    // A closed one-sided box is met from the front only, unless a ray starts inside it.
    let cube = |light: &str| {
        ron(&format!(
            r#"(camera: (position: (0, 0, 5), look_at: (0, 0, 0), fov: 30), background: (0, 0, 0),
            materials: {{ "m": (diffuse: (1, 1, 1)) }},
            shapes: [ mesh(obj: "{}", material: "m", two_sided: false) ],
            lights: [ point(position: {light}, intensity: (1, 1, 1)) ])"#,
            dir.join("cube.obj").display()
        ))
    };
    let v = "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n";
    let f = "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 4 8 7 3\nf 1 5 8 4\nf 2 3 7 6\n";
    std::fs::write(dir.join("cube.obj"), format!("{v}{f}")).unwrap();
    export(&cube("(0, 3, 0)"), "c", &out, &opts).unwrap();
    let err = format!("{:#}", export(&cube("(0, 0.5, 0)"), "c", &out, &opts).unwrap_err());
    assert!(err.contains("from behind"), "a light inside the box: {err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Each shipped scene's Mitsuba reference is there with its metadata: the scene it was
/// rendered from, a size the EXR has, its measured noise (two renders of half the
/// samples with different seeds) well below its signal, and the command that remakes it.
#[test]
fn shipped_scenes_have_mitsuba_references() {
    for name in ["cornell_glass", "point_lens", "metal_ring", "sds", "environment_constant", "environment_map", "reflective_ring"] {
        let meta_path = repo().join(format!("refs/{name}_mitsuba_ref_meta.json"));
        let text = std::fs::read_to_string(&meta_path).unwrap_or_else(|e| panic!("{}: {e}", meta_path.display()));
        let meta: serde_json::Value = serde_json::from_str(&text).unwrap();
        let scene = meta["scene"].as_str().unwrap();
        assert!(repo().join(scene).exists() && scene.contains(name), "{name}: {scene}");
        assert!(meta["integrator"].as_str().unwrap().starts_with("mitsuba 3."), "{name}: {}", meta["integrator"]);
        assert!(meta["command"].as_str().unwrap().starts_with("python scripts/mitsuba_reference/"), "{name}");
        let film = crate::film::read_exr(&repo().join(format!("refs/{name}_mitsuba_ref.exr"))).unwrap();
        let size = [meta["resolution"][0].as_u64().unwrap(), meta["resolution"][1].as_u64().unwrap()];
        assert_eq!([film.width as u64, film.height as u64], size, "{name}");
        let mean = film.pixels.iter().map(|p| (p.x + p.y + p.z) as f64 / 3.0).sum::<f64>() / film.pixels.len() as f64;
        let noise = meta["est_ref_rmse"].as_f64().unwrap();
        assert!(mean > 0.01 && noise > 0.0 && noise < 0.02 * mean.max(0.25), "{name}: mean {mean}, est. noise {noise}");
    }
}
