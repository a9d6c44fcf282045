//! Geometry at its edges: grazing rays, a camera inside closed objects, degenerate
//! triangles (skipped with a warning) and non-finite coordinates (a load error naming
//! file, line and column), for every variant.
mod common;
use common::extreme::*;
use common::*;
use glam::{Vec2, Vec3};
use photonlab::scene::{CameraDesc, Projection, Scene, SceneDesc, SphereDesc, TriangleDesc};
use std::path::PathBuf;

/// A fresh directory for this test's files (removed first if a crashed run left it).
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("photonlab-extreme-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap_or_else(|e| panic!("creating {}: {e}", d.display()));
    d
}

fn write(dir: &std::path::Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap_or_else(|e| panic!("writing {}: {e}", p.display()));
    p
}

fn cam(position: Vec3, look_at: Vec3, fov: f32) -> CameraDesc {
    CameraDesc { position, look_at, up: Vec3::Y, projection: Projection::Perspective { fov_deg: fov } }
}

/// A 20×20 floor at y = 0 (albedo 0.5) lit by a 0.5×0.5 light standing almost upright at
/// x = −1, tilted so its normal is 0.01 rad from horizontal (light at grazing incidence
/// on the floor, which it touches along an edge).
fn grazing_scene(camera: CameraDesc) -> SceneDesc {
    let c = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
    let mut tris = quad_facing([c(-10., 0., -10.), c(10., 0., -10.), c(10., 0., 10.), c(-10., 0., 10.)], c(0., 1., 0.), 0);
    let tilt = 0.01f32;
    let (dx, dy) = (0.5 * tilt.sin(), 0.5 * tilt.cos());
    tris.extend(quad_facing([c(-1., 0., -0.25), c(-1. + dx, dy, -0.25), c(-1. + dx, dy, 0.25), c(-1., 0., 0.25)], c(5., 0.05, 0.), 1));
    SceneDesc { name: "grazing".into(), materials: vec![grey("floor", 0.5, 0.0), grey("light", 0.0, 10.0)], triangles: tris, camera, ..Default::default() }
}

/// Rays along the floor's plane (camera at y = 0 and at y = 1e-6 looking along it) and a
/// light at grazing incidence: finite everywhere, and every variant's image mean equal to
/// a 64-spp path tracer's within the bound below; a camera exactly in the plane sees the
/// floor edge-on (zero projected area) and must not see light leak through.
#[test]
fn grazing_rays_and_grazing_light() {
    for (what, camera) in [
        ("camera in the floor plane", cam(Vec3::new(2.0, 0.0, -3.0), Vec3::new(2.0, 0.0, 3.0), 60.0)),
        ("camera 1e-6 above the floor", cam(Vec3::new(2.0, 1e-6, -3.0), Vec3::new(2.0, 1e-6, 3.0), 60.0)),
        ("camera looking down", cam(Vec3::new(0.5, 2.0, 0.0), Vec3::new(-0.5, 0.0, 0.0), 60.0)),
    ] {
        let mut reference = None;
        for v in all_variants(3000, 2, 1.0) {
            let out = render_scene(&experiment("unused.obj", 16, 16, &v.stages, &v.extra), Scene::build(grazing_scene(camera.clone())));
            assert_sane(&out, &format!("{what}, {}", v.name));
            let m = mean(&out);
            // Every variant renders the same scene: its image mean agrees with the path
            // tracer's within 25 % (the photon variants' density estimates are biased at
            // the light's contact edge; measured ≤ 17 %), plus 1e-3 for the in-plane views,
            // whose means are ~1e-4 (the floor seen edge-on, the light out of view).
            let path = *reference.get_or_insert_with(|| {
                let p = render_scene(&experiment("unused.obj", 16, 16, "shade: path(spp: 64)", ""), Scene::build(grazing_scene(camera.clone())));
                mean(&p)
            });
            assert!((m - path).abs() <= 0.25 * path + 1e-3, "{what}, {}: mean {m} vs the path tracer's {path}", v.name);
        }
    }
}

/// Inside a closed box with no light (the closed box with its light turned off) every
/// variant renders black: nothing emits and nothing leaks in.
#[test]
fn camera_inside_closed_box_without_light_is_black() {
    for v in all_variants(2000, 1, 1.0) {
        let out = render_scene(&experiment("unused.obj", 12, 12, &v.stages, &v.extra), Scene::build(closed_box(0.7, 0.0)));
        assert_sane(&out, &v.name);
        assert_eq!(max_pixel(&out), 0.0, "{}: a closed unlit box is not black", v.name);
        // The photon variants do not differ here for a reason the report must give: with
        // nothing emitting, the plan leaves photon casting out.
        if v.photon_based {
            let skipped = out.report.skipped.iter().find(|s| s.stage == "photons");
            assert!(skipped.is_some_and(|s| s.reason.contains("no light")), "{}: {:?}", v.name, out.report.skipped);
        }
    }
}

/// Inside a closed, unlit shell the answer is black. The camera-only shaders (`direct`,
/// `path`) must give exactly 0. Density estimation leaks: the k nearest photons of a
/// point on the inner wall include photons on *other* surfaces within the gather radius
/// whose normal happens to agree (the box wall facing the shell's inside across a 0.25
/// gap; Jensen 2001 §7.2 names this the photon map's leak). That is a bias of the
/// radius, so it must shrink as photons are added (the automatic radius falls like
/// 1/√n): the leaked mean at 32 000 photons must be at most half of that at 4 000, or below 1e-4 (0.02 % of the box's
/// mean radiance, 0.45).
fn assert_black_inside(desc: &SceneDesc, what: &str) {
    for v in camera_only(1) {
        let out = render_scene(&experiment("unused.obj", 12, 12, &v.stages, &v.extra), Scene::build(desc.clone()));
        assert_sane(&out, &v.name);
        assert_eq!(max_pixel(&out), 0.0, "{what}, {}: light leaked in (mean {})", v.name, mean(&out));
    }
    for (small, large) in photon_variants(4000, 1, 1.0).into_iter().zip(photon_variants(32_000, 1, 1.0)) {
        let a = render_scene(&experiment("unused.obj", 12, 12, &small.stages, &small.extra), Scene::build(desc.clone()));
        let b = render_scene(&experiment("unused.obj", 12, 12, &large.stages, &large.extra), Scene::build(desc.clone()));
        assert_sane(&a, &small.name);
        assert_sane(&b, &large.name);
        let (la, lb) = (mean(&a), mean(&b));
        eprintln!("{what}, {:40} leak mean {la:.5} at 4000, {lb:.5} at 32000", small.name);
        assert!(lb <= (0.5 * la).max(1e-4), "{what}, {}: the leak does not shrink with photons: {la} at 4000, {lb} at 32000", small.name);
    }
}

/// A camera at the centre of a closed, two-sided analytic sphere floating in the lit
/// Cornell box: the inside of the shell is never lit ([`assert_black_inside`]). Photons
/// on the outside of the shell lie within any gather radius of the inside, so this is
/// also the normal filter's test.
///
/// Known limitation, not tested here: the box's own sphere *touches* the floor, and from
/// inside it, near the contact point, floor photons (normal +y, like the inner wall's
/// there) pass the normal filter and leak in (mean 0.014, max pixel 0.12 at 4000
/// photons; docs/extreme.md).
#[test]
fn camera_inside_closed_sphere_in_a_lit_box_is_black() {
    let mut desc = photonlab::scene::load_scene(&repo().join("scenes/cornell_box_diffuse_sphere.obj")).unwrap_or_else(|e| panic!("{e:#}"));
    let s = SphereDesc { center: Vec3::new(-0.45, 0.35, 0.2), radius: 0.3, material: 1 };
    desc.spheres.push(s.clone());
    desc.camera = cam(s.center, s.center + Vec3::new(0.3, 0.1, 1.0), 90.0);
    assert_black_inside(&desc, "closed sphere");
}

/// A camera inside a closed two-sided icosphere mesh floating in the lit Cornell box:
/// black too. (One-sided faces would be right to show the box: seed-dialect faces let
/// rays through from behind.)
#[test]
fn camera_inside_closed_mesh_is_black() {
    let mut desc = photonlab::scene::load_scene(&repo().join("scenes/cornell_box_diffuse_sphere.obj")).unwrap_or_else(|e| panic!("{e:#}"));
    let m = desc.materials.len() as u32;
    desc.materials.push(grey("white shell", 0.8, 0.0));
    let c = Vec3::new(-0.5, 0.3, 0.2);
    let shell = icosphere_outward(c, 0.3, 2, m).into_iter().map(|t| TriangleDesc { two_sided: true, ..t });
    desc.triangles.extend(shell);
    desc.camera = cam(c, c + Vec3::new(0.0, -0.2, 1.0), 90.0);
    assert_black_inside(&desc, "closed mesh");
}

const SEED_BOX: &str =
    "material\ndiffuse 0.8 0.8 0.8\nreflective 0 0 0\nemitted 1.27 1.27 1.27\n\nmaterial\ndiffuse 0.5 0.5 0.5\nreflective 0 0 0\nemitted 0 0 0\n\n";

/// A seed-dialect Cornell-like box (light wall in front) plus `extra` lines.
fn seed_box(extra: &str) -> String {
    format!(
        "{SEED_BOX}PerspectiveCamera {{\n camera_position <0,0,5>\n point_of_interest <0,0,0>\n up <0,1,0>\n angle 30\n}}\n\
v -1 -1 -1\nv 1 -1 -1\nv -1 1 -1\nv 1 1 -1\nv -1 -1 1\nv 1 -1 1\nv -1 1 1\nv 1 1 1\n\
m 0\nf 5 7 8 6\nm 1\nf 1 2 4 3\nf 3 4 8 7\nf 1 5 6 2\nf 1 3 7 5\nf 2 6 8 4\n{extra}"
    )
}

/// Zero-area, repeated-vertex and collinear triangles are skipped with a warning in
/// every format (seed, OBJ, RON), the warning reaches `report.json`'s `warnings`, and
/// the scene renders like the one without them.
#[test]
fn degenerate_triangles_are_skipped_with_a_warning() {
    let dir = scratch("degenerate");
    // Vertices 9..=11: collinear; face 1 1 2 repeats a vertex; 9 9 9 is a point.
    let extra = "v 0 0 0\nv 0.5 0 0\nv 1 0 0\nf3 9 10 11\nf3 1 1 2\nf3 9 9 9\n";
    let clean = write(&dir, "clean.obj", &seed_box(""));
    let seed = write(&dir, "degenerate_seed.obj", &seed_box(extra));
    let obj =
        write(&dir, "degenerate.obj", "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nv 0 0 0\nv 0.5 0 0\nv 1 0 0\nf 1 3 2\nf 1 4 3\nf 5 6 7\nf 1 1 2\nf 5 5 5\n");
    let ron = write(
        &dir,
        "degenerate.ron",
        "(camera: (position: (0, 3, 3), look_at: (0, 0, 0), up: (0, 1, 0), fov: 40),\n materials: {\"w\": (diffuse: (0.5, 0.5, 0.5)), \"l\": (emitted: (5, 5, 5))},\n shapes: [\n  quad(corner: (-1, 0, -1), u: (0, 0, 2), v: (2, 0, 0), material: \"w\"),\n  quad(corner: (-0.2, 1, -0.2), u: (0.4, 0, 0), v: (0, 0, 0.4), material: \"l\"),\n  triangle(p: [(0, 0.5, 0), (0.5, 0.5, 0), (1, 0.5, 0)], material: \"w\"),\n  triangle(p: [(0, 0.5, 0), (0, 0.5, 0), (1, 0.5, 1)], material: \"w\"),\n ],\n)\n",
    );
    let base = photonlab::scene::load_scene(&clean).unwrap_or_else(|e| panic!("{e:#}"));
    // Good faces: the seed box's 12; the OBJ's two (`f 1 3 2`, `f 1 4 3`); the RON's two
    // quads (two triangles each).
    let kept = std::collections::HashMap::from([(&seed, base.triangles.len()), (&obj, 2), (&ron, 4)]);
    assert_eq!(base.triangles.len(), 12);
    for (path, skipped) in [(&seed, 3usize), (&obj, 3), (&ron, 2)] {
        let desc = photonlab::scene::load_scene(path).unwrap_or_else(|e| panic!("{}: {e:#}", path.display()));
        let warned: Vec<&String> = desc.warnings.iter().filter(|w| w.contains("degenerate")).collect();
        assert!(!warned.is_empty(), "{}: no warning for the degenerate faces: {:?}", path.display(), desc.warnings);
        // Each warning names the file.
        assert!(warned.iter().all(|w| w.contains(path.file_name().and_then(|f| f.to_str()).unwrap_or("?"))), "{warned:?}");
        assert!(desc.triangles.iter().all(|t| !t.is_degenerate()), "{}: a degenerate face was kept", path.display());
        // Exactly the degenerate faces are gone: every good face is kept.
        assert_eq!(desc.triangles.len(), kept[path], "{}: {skipped} degenerate faces skipped, the rest kept", path.display());
        for v in all_variants(2000, 1, 1.0) {
            let exp = experiment(&path.display().to_string(), 12, 12, &v.stages, &v.extra);
            let out = render(&exp);
            assert_sane(&out, &format!("{} {}", path.display(), v.name));
            assert!(out.report.warnings.iter().any(|w| w.contains("degenerate")), "{}: the report lost the warning", v.name);
            if path == &seed {
                let want = render(&experiment(&clean.display().to_string(), 12, 12, &v.stages, &v.extra));
                assert_eq!(out.film.pixels, want.film.pixels, "{}: skipped faces changed the image", v.name);
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Degenerate triangles handed to `Scene::build` directly (no loader to skip them) must
/// not reach the BVH as NaN-normal faces: they are dropped with a warning.
#[test]
fn degenerate_triangles_built_programmatically_are_dropped() {
    let mut desc = closed_box(0.5, 2.0);
    let z = Vec2::ZERO;
    for p in [
        [Vec3::ZERO, Vec3::ZERO, Vec3::ZERO],
        [Vec3::ZERO, Vec3::X * 0.5, Vec3::X],
        [Vec3::ZERO, Vec3::ZERO, Vec3::Y],
        [Vec3::new(f32::NAN, 0.0, 0.0), Vec3::X, Vec3::Y],
        [Vec3::new(f32::INFINITY, 0.0, 0.0), Vec3::X, Vec3::Y],
    ] {
        desc.triangles.push(TriangleDesc { p, uv: [z; 3], material: 0, two_sided: true, normals: None });
        desc.triangles.push(TriangleDesc { p, uv: [z; 3], material: 1, two_sided: false, normals: None });
    }
    desc.spheres.push(SphereDesc { center: Vec3::new(0.5, -0.5, 0.0), radius: 0.0, material: 0 });
    desc.spheres.push(SphereDesc { center: Vec3::new(f32::NAN, 0.0, 0.0), radius: 0.2, material: 0 });
    let clean = Scene::build(closed_box(0.5, 2.0));
    let scene = Scene::build(desc.clone());
    assert!(scene.warnings.iter().any(|w| w.contains("degenerate")), "{:?}", scene.warnings);
    assert_eq!(scene.features.primitives, clean.features.primitives, "every degenerate primitive dropped");
    assert_eq!(scene.lights.total_power, clean.lights.total_power, "degenerate emitters add no power");
    for v in all_variants(2000, 1, 1.0) {
        let out = render_scene(&experiment("unused.obj", 12, 12, &v.stages, &v.extra), Scene::build(desc.clone()));
        assert_sane(&out, &v.name);
        let want = render_scene(&experiment("unused.obj", 12, 12, &v.stages, &v.extra), Scene::build(closed_box(0.5, 2.0)));
        assert_eq!(out.film.pixels, want.film.pixels, "{}: dropped primitives changed the image", v.name);
    }
}

/// NaN and Inf coordinates are load errors naming the file, the line and the column of
/// the bad number, in every format.
#[test]
fn non_finite_coordinates_are_load_errors_with_file_line_column() {
    let dir = scratch("nonfinite");
    let cases: Vec<(PathBuf, &str)> = vec![
        (write(&dir, "nan_seed.obj", &seed_box("v 0 nan 0\n")), ":33:5:"),
        (write(&dir, "inf_seed.obj", &seed_box("v inf 0 0\n")), ":33:3:"),
        (write(&dir, "nan.obj", "v 0 0 0\nv 1 0 0\nv 0 NaN 1\nf 1 2 3\n"), ":3:5:"),
        (write(&dir, "inf.obj", "v 0 0 0\nv 1 0 0\nv 0 1 -inf\nf 1 2 3\n"), ":3:7:"),
        (
            write(
                &dir,
                "nan.ron",
                "(\n materials: {\"w\": (diffuse: (0.5, 0.5, 0.5))},\n shapes: [\n  triangle(p: [(0, 0, 0), (1, NaN, 0), (0, 1, 0)], material: \"w\"),\n ],\n)\n",
            ),
            ":4:",
        ),
        (write(&dir, "inf_camera.ron", "(\n camera: (position: (0, inf, 5), look_at: (0, 0, 0)),\n materials: {},\n shapes: [],\n)\n"), ":2:"),
    ];
    for (path, at) in cases {
        let err = match photonlab::scene::load_scene(&path) {
            Ok(d) => panic!("{}: loaded with {} triangles", path.display(), d.triangles.len()),
            Err(e) => format!("{e:#}"),
        };
        let file = path.display().to_string();
        assert!(err.contains(&format!("{file}{at}")), "{file}: error should point at {at}: {err}");
        assert!(err.contains("finite") || err.contains("NaN") || err.contains("inf"), "{file}: error should say what is wrong: {err}");
        // Through a run too: the experiment refuses to start.
        let exp = experiment(&file, 8, 8, "shade: direct(spp: 1)", "");
        assert!(photonlab::run::load_scene(&exp).is_err(), "{file}: the run loaded it");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
