//! Mitsuba 3's conventions, pinned against Mitsuba itself: the fixtures in
//! tests/fixtures/mitsuba/*.json were made by Mitsuba 3.9.1 (`scalar_rgb`) with
//! `python scripts/mitsuba_fixtures/make_fixtures.py` from the XML files beside them, and
//! each test loads the same XML with photonlab and compares (docs/mitsuba_scenes.md).
use std::path::PathBuf;

use glam::{Vec2, Vec3};
use photonlab::scene::mitsuba::parse_mitsuba;
use photonlab::scene::{Albedo, Camera, SceneDesc};
use serde_json::Value;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/mitsuba").join(name)
}

fn json(name: &str) -> Value {
    let v: Value = serde_json::from_str(&std::fs::read_to_string(fixture(name)).unwrap()).unwrap();
    v["data"].clone()
}

fn v3(v: &Value) -> Vec3 {
    Vec3::new(v[0].as_f64().unwrap() as f32, v[1].as_f64().unwrap() as f32, v[2].as_f64().unwrap() as f32)
}

fn load(name: &str, defines: &[(&str, String)]) -> SceneDesc {
    let d: Vec<(String, String)> = defines.iter().map(|(k, v)| (k.to_string(), v.clone())).collect();
    parse_mitsuba(&fixture(name), &d).unwrap_or_else(|e| panic!("{e:#}"))
}

/// Every fov axis on a landscape and a portrait film, an off-axis look-at followed by a
/// rotation and a translation, a near clip plane: photonlab's camera rays are Mitsuba's
/// (direction and origin) at the corner and centre pixels. A left-right or up-down flip,
/// a swapped axis or a wrong fov conversion moves them.
#[test]
fn camera_rays_are_mitsubas() {
    for case in json("camera.json").as_array().unwrap() {
        let (w, h) = (case["w"].as_u64().unwrap() as u32, case["h"].as_u64().unwrap() as u32);
        let axis = case["axis"].as_str().unwrap();
        let s = load("camera.xml", &[("axis", axis.into()), ("w", w.to_string()), ("h", h.to_string())]);
        assert_eq!(s.hints.resolution, Some((w, h)));
        let cam = Camera::new(&s.camera, w, h);
        for r in case["rays"].as_array().unwrap() {
            let (x, y) = (r["x"].as_u64().unwrap() as u32, r["y"].as_u64().unwrap() as u32);
            let ray = cam.generate_ray(x, y, Vec2::splat(0.5));
            let (o, d) = (v3(&r["o"]), v3(&r["d"]));
            assert!(ray.d.dot(d) > 1.0 - 1e-6, "{axis} {w}x{h} pixel ({x}, {y}): direction {:?}, Mitsuba {d:?}", ray.d);
            assert!((ray.o - o).length() < 1e-4, "{axis} {w}x{h} pixel ({x}, {y}): origin {:?}, Mitsuba {o:?}", ray.o);
        }
    }
}

/// The closest hit of a ray among the scene's triangles (two-sided), with the
/// barycentric weights of its vertices.
fn hit(s: &SceneDesc, o: Vec3, d: Vec3) -> Option<(usize, f32, [f32; 3])> {
    let mut best: Option<(usize, f32, [f32; 3])> = None;
    for (i, t) in s.triangles.iter().enumerate() {
        let [a, b, c] = t.p;
        let (e1, e2) = (b - a, c - a);
        let p = d.cross(e2);
        let det = e1.dot(p);
        if det.abs() < 1e-12 {
            continue;
        }
        let tv = o - a;
        let u = tv.dot(p) / det;
        let q = tv.cross(e1);
        let v = d.dot(q) / det;
        let tt = e2.dot(q) / det;
        if u >= 0.0 && v >= 0.0 && u + v <= 1.0 && tt > 1e-6 && best.is_none_or(|b| tt < b.1) {
            best = Some((i, tt, [1.0 - u - v, u, v]));
        }
    }
    best
}

/// A shape group placed by a rotated, non-uniformly scaled and translated instance:
/// every ray Mitsuba shot at it hits photonlab's flattened copy at the same point (and
/// every miss misses).
#[test]
fn instances_land_where_mitsuba_puts_them() {
    let s = load("instance.xml", &[]);
    let rays = json("instance.json")["rays"].as_array().unwrap().clone();
    let hits = rays.iter().filter(|r| r["hit"].as_bool().unwrap()).count();
    assert!(hits >= 10, "the fixture hits the instance ({hits} rays)");
    for r in &rays {
        let (o, d) = (v3(&r["o"]), v3(&r["d"]));
        match (r["hit"].as_bool().unwrap(), hit(&s, o, d)) {
            (true, Some((_, t, _))) => {
                let p = v3(&r["p"]);
                assert!((o + d * t - p).length() < 1e-3, "ray from {o:?}: hit {:?}, Mitsuba {p:?}", o + d * t);
            }
            (false, None) => {}
            (m, p) => panic!("ray from {o:?}: Mitsuba hit = {m}, photonlab hit = {}", p.is_some()),
        }
    }
}

/// Winding, normals, texture coordinates and bitmap orientation of every shape kind:
/// at each of Mitsuba's hits photonlab's triangle has the same geometric normal (the
/// sign is the winding), the same interpolated shading normal, and its texture lookup
/// gives the reflectance Mitsuba's BSDF reports there (so uv and the bitmap's v are
/// Mitsuba's).
#[test]
fn surfaces_have_mitsubas_normals_and_texture_coordinates() {
    let s = load("surfaces.xml", &[]);
    let data = json("surfaces.json");
    // Tolerances: point, geometric normal (1 − cos), shading normal (1 − cos). The sphere,
    // cylinder and disk are photonlab tessellations: their facets sit up to a sagitta
    // inside the exact surface and tilt by up to half a facet's angle.
    for (name, tol_p, tol_ng, tol_sh) in [
        ("obj_smooth", 1e-4, 1e-5, 1e-5),
        ("obj_flat", 1e-4, 1e-5, 1e-5),
        ("ply", 1e-4, 1e-5, 1e-5),
        ("sphere", 3e-3, 2e-3, 2e-3),
        ("rect_flipped", 1e-4, 1e-5, 1e-5),
        ("cylinder", 1e-3, 1e-4, 1e-4),
        ("disk", 1e-3, 1e-5, 1e-5),
    ] {
        let rays = data[name].as_array().unwrap();
        let mut checked = 0;
        for r in rays {
            let (o, d) = (v3(&r["o"]), v3(&r["d"]));
            let Some((i, t, bary)) = hit(&s, o, d) else {
                assert!(!r["hit"].as_bool().unwrap(), "{name}: Mitsuba hits at {:?}, photonlab misses", r["p"]);
                continue;
            };
            assert!(r["hit"].as_bool().unwrap(), "{name}: photonlab hits at {:?}, Mitsuba misses", o + d * t);
            let tri = &s.triangles[i];
            // A tessellation's offset from the exact surface grows along a grazing ray by
            // 1 / cos; grazing hits of those are compared for their point only.
            let cos = d.dot(v3(&r["n"])).abs();
            assert!((o + d * t - v3(&r["p"])).length() < tol_p / cos.max(0.05), "{name}: point {:?} vs {:?}", o + d * t, r["p"]);
            if tol_p > 1e-4 && cos < 0.3 {
                continue;
            }
            let ng = (tri.p[1] - tri.p[0]).cross(tri.p[2] - tri.p[0]).normalize();
            assert!(ng.dot(v3(&r["n"])) > 1.0 - tol_ng, "{name}: geometric normal {ng:?} vs Mitsuba {:?}", r["n"]);
            let sh = tri.normals.map_or(ng, |n| (n[0] * bary[0] + n[1] * bary[1] + n[2] * bary[2]).normalize());
            assert!(sh.dot(v3(&r["sh_n"])) > 1.0 - tol_sh, "{name}: shading normal {sh:?} vs Mitsuba {:?}", r["sh_n"]);
            let m = &s.materials[tri.material as usize];
            let uv = tri.uv[0] * bary[0] + tri.uv[1] * bary[1] + tri.uv[2] * bary[2];
            let albedo = match m.diffuse {
                Albedo::Constant(c) => c,
                Albedo::Texture(k) => s.textures[k as usize].lookup(uv),
            };
            let want = v3(&r["reflectance"]);
            assert!(
                (albedo - want).abs().max_element() < 2e-3,
                "{name}: reflectance {albedo:?} vs Mitsuba {want:?} (photonlab uv {uv:?}, Mitsuba uv {:?})",
                r["uv"]
            );
            checked += 1;
        }
        assert!(checked >= 5, "{name}: only {checked} hits compared");
    }
    // One-sided diffuse: Mitsuba's diffuse is black from behind, its twosided wrapper not.
    let behind = &data["eval_behind"];
    let material_at = |x: f32, y: f32| {
        let (i, _, _) = hit(&s, Vec3::new(x, y, -10.0), Vec3::Z).unwrap();
        &s.materials[s.triangles[i].material as usize]
    };
    assert_eq!(v3(&behind["obj_smooth"]), Vec3::ZERO);
    assert!(material_at(-3.2, 0.1).front_only);
    assert!(v3(&behind["disk"]).min_element() > 0.0);
    assert!(!material_at(-3.1, -3.1).front_only);
}

/// The asymmetric scene rendered by photonlab's path tracer: the red panel's pixels lie
/// where Mitsuba's render has them (left half, lower), the blue one's top right.
#[test]
fn an_asymmetric_scene_renders_the_right_way_round() {
    use photonlab::experiment::Experiment;
    let path = fixture("asymmetric.xml");
    let exp =
        Experiment::from_str(&format!("(scene: {:?}, resolution: (32, 24), threads: 2, stages: (shade: path(spp: 16)))", path.display().to_string()), &path)
            .unwrap();
    let (scene, _) = photonlab::run::load_scene(&exp).unwrap_or_else(|e| panic!("{e:#}"));
    let film = photonlab::run::execute(&exp, scene, 0.0, &Default::default()).unwrap().film;
    let want = json("asymmetric.json");
    for (name, ch) in [("red", 0usize), ("blue", 2usize)] {
        let (mut sx, mut sy, mut sw) = (0.0f64, 0.0f64, 0.0f64);
        for y in 0..film.height {
            for x in 0..film.width {
                let w = film.get(x, y)[ch] as f64;
                sx += w * (x as f64 + 0.5);
                sy += w * (y as f64 + 0.5);
                sw += w;
            }
        }
        let (cx, cy) = (sx / sw, sy / sw);
        let (mx, my) = (want[name][0].as_f64().unwrap(), want[name][1].as_f64().unwrap());
        assert!((cx - mx).abs() < 0.5 && (cy - my).abs() < 0.5, "{name}: centroid ({cx:.2}, {cy:.2}), Mitsuba ({mx:.2}, {my:.2})");
    }
}

/// A PLY as Mitsuba writes one (`mesh.write_ply`: binary, `s`/`t` coordinates) reads
/// back as the shape it was written from: Mitsuba's cube.
#[test]
fn a_ply_written_by_mitsuba_reads_back_as_its_shape() {
    let dir = std::env::temp_dir().join(format!("photonlab-mitsuba-ply-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let sensor = r#"<sensor type="perspective"><float name="fov" value="40"/></sensor>"#;
    let ply = fixture("meshes/cube_mitsuba.ply");
    let scene = |shape: &str| {
        std::fs::write(dir.join("s.xml"), format!("<scene version=\"3.0.0\">{sensor}{shape}</scene>")).unwrap();
        parse_mitsuba(&dir.join("s.xml"), &[]).unwrap_or_else(|e| panic!("{e:#}"))
    };
    let (a, b) = (scene(&format!("<shape type=\"ply\"><string name=\"filename\" value=\"{}\"/></shape>", ply.display())), scene("<shape type=\"cube\"/>"));
    assert_eq!(a.triangles.len(), 12);
    for (x, y) in a.triangles.iter().zip(&b.triangles) {
        assert_eq!((x.p, x.uv), (y.p, y.uv));
        let ng = (x.p[1] - x.p[0]).cross(x.p[2] - x.p[0]).normalize();
        assert!(x.normals.unwrap().iter().all(|n| n.dot(ng) > 0.9999), "its written normals are the faces'");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
