//! Tests of the seed-dialect parser: the shipped scenes, the keyword semantics of
//! docs/seed_format.md, and that every malformed input is an error at the right line and column.
use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3};
use proptest::prelude::*;

use super::*;
use crate::scene::desc::Projection;
use crate::scene::texture_io::srgb_to_linear;

fn scenes_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

fn load(name: &str) -> SceneDesc {
    let path = scenes_dir().join(name);
    load_seed(&path).unwrap_or_else(|e| panic!("{name}: {e:#}"))
}

fn parse(text: &str) -> Result<SceneDesc> {
    parse_seed(text, Path::new("t.obj"), &scenes_dir())
}

/// The (line, column, message) of the error `text` must give.
fn error_of(text: &str) -> (usize, usize, String) {
    let err = match parse(text) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e,
    };
    let pe = err.downcast_ref::<ParseError>().expect("a ParseError");
    // The rendered message carries the position too.
    let shown = format!("{err:#}");
    assert!(shown.contains(&format!("t.obj:{}:{}", pe.line, pe.column)), "{shown}");
    (pe.line, pe.column, pe.message.clone())
}

const MAT: &str = "material\ndiffuse 0.5 0.5 0.5\nreflective 0 0 0\nemitted 1 1 1\n";

fn approx(a: Vec3, b: Vec3) -> bool {
    (a - b).abs().max_element() < 1e-5
}

fn cornell_walls(scene: &SceneDesc) {
    assert_eq!(scene.triangles.len(), 12, "6 quads -> 12 triangles");
    assert!(scene.triangles.iter().all(|t| !t.two_sided));
    // The light (material 0) is the front wall z = +1, facing into the box (-z).
    let light: Vec<_> = scene.triangles.iter().filter(|t| t.material == 0).collect();
    assert_eq!(light.len(), 2);
    for t in light {
        assert!(t.p.iter().all(|p| p.z == 1.0));
        let n = (t.p[1] - t.p[0]).cross(t.p[2] - t.p[1]).normalize();
        assert!(approx(n, -Vec3::Z), "{n}");
    }
    // Every wall faces the box centre.
    for t in &scene.triangles {
        let n = (t.p[1] - t.p[0]).cross(t.p[2] - t.p[1]);
        let c = (t.p[0] + t.p[1] + t.p[2]) / 3.0;
        assert!(n.dot(-c) > 0.0);
    }
    let cam = &scene.camera;
    assert_eq!((cam.position, cam.look_at, cam.up), (Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y));
    assert_eq!(cam.projection, Projection::Perspective { fov_deg: 30.0 });
    assert_eq!(scene.background, Vec3::ONE);
    assert_eq!(scene.materials[0].emitted, Vec3::splat(1.27));
    assert_eq!(scene.materials[3].diffuse, Albedo::Constant(Vec3::X));
}

#[test]
fn cornell_box_loads() {
    let s = load("cornell_box.obj");
    assert_eq!(s.materials.len(), 5);
    assert_eq!((s.spheres.len(), s.rings.len(), s.textures.len()), (0, 0, 0));
    cornell_walls(&s);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    assert_eq!(s.name, "cornell_box");
}

#[test]
fn cornell_spheres_load() {
    for (file, diffuse, reflective) in [("cornell_box_diffuse_sphere.obj", 0.8, 0.0), ("cornell_box_reflective_sphere.obj", 0.0, 0.8)] {
        let s = load(file);
        assert_eq!(s.materials.len(), 6, "{file}");
        cornell_walls(&s);
        assert_eq!(s.spheres, vec![SphereDesc { center: Vec3::new(0.2, -0.5, -0.3), radius: 0.5, material: 5 }]);
        assert_eq!(s.materials[5].diffuse, Albedo::Constant(Vec3::splat(diffuse)));
        assert_eq!(s.materials[5].reflective, Vec3::splat(reflective));
        assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    }
}

#[test]
fn reflective_ring_loads() {
    let s = load("reflective_ring.obj");
    assert_eq!(s.materials.len(), 3);
    assert_eq!(s.triangles.len(), 4);
    assert_eq!(s.rings, vec![RingDesc { center: Vec3::ZERO, height: 2.0, r_in: 4.0, r_out: 4.1, material: 2 }]);
    assert_eq!(s.materials[1].diffuse, Albedo::Texture(0));
    assert_eq!((s.textures[0].width, s.textures[0].height), (256, 256));
    assert_eq!(s.materials[2].reflective, Vec3::new(0.6, 0.4, 0.2));
    let bg = Vec3::new(srgb_to_linear(0.9), srgb_to_linear(0.8), srgb_to_linear(0.7));
    assert!(approx(s.background, bg) && approx(bg, Vec3::new(0.787_412, 0.603_827, 0.447_988)));
    assert_eq!(s.camera.position, Vec3::new(3.0, 18.0, 12.0));
    assert_eq!(s.camera.projection, Projection::Perspective { fov_deg: 25.0 });
    // The floor quad f 5 6 7 8 carries the vt of each vertex.
    let floor = &s.triangles[2];
    assert_eq!(floor.uv, [Vec2::new(0.0, 1.0), Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0)]);
    assert_eq!(floor.material, 1);
}

#[test]
fn bunny_loads() {
    let s = load("bunny_1k_test.obj");
    assert_eq!(s.materials.len(), 3);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    assert_eq!(s.triangles.len(), 1000 + 2 + 2, "1000 f3 + two quads");
    assert_eq!(s.triangles.iter().filter(|t| t.material == 1).count(), 1000);
    assert_eq!(s.textures.len(), 1);
    let bg = Vec3::new(srgb_to_linear(0.2), srgb_to_linear(0.1), srgb_to_linear(0.4));
    assert!(approx(s.background, bg));
    assert_eq!(s.camera.projection, Projection::Perspective { fov_deg: 20.0 });
    assert_eq!(s.camera.position, Vec3::new(1.3406, 1.02057, 1.92681));
}

#[test]
fn vt_binds_to_the_latest_v() {
    let text = format!("{MAT}m 0\nv 0 0 0\nv 1 0 0\nvt 0.5 0.25\nv 0 1 0\nf3 1 2 3\nv 0 0 1\nf3 1 2 4\nvt 0.75 1\n");
    let s = parse(&text).unwrap();
    assert_eq!(s.triangles[0].uv, [Vec2::ZERO, Vec2::new(0.5, 0.25), Vec2::ZERO]);
    // A vt read after a face still belongs to its vertex (faces resolve at the end).
    assert_eq!(s.triangles[1].uv, [Vec2::ZERO, Vec2::new(0.5, 0.25), Vec2::new(0.75, 1.0)]);
}

#[test]
fn quads_split_abc_acd_and_degenerates_are_skipped() {
    let text = format!("{MAT}v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nm 0\nf 1 2 3 4\nf 1 2 3 3\nf3 1 2 5\n");
    let s = parse(&text).unwrap();
    let v = [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y];
    assert_eq!(s.triangles[0].p, [v[0], v[1], v[2]]);
    assert_eq!(s.triangles[1].p, [v[0], v[2], v[3]]);
    assert_eq!(s.triangles.len(), 3, "(1,3,3) repeats a vertex, (1,2,5) is collinear");
    let w: Vec<_> = s.warnings.iter().filter(|w| w.contains("degenerate")).collect();
    assert_eq!(w.len(), 2);
    assert!(w[0].contains("t.obj:12:") && w[1].contains("t.obj:13:"), "{w:?}");
}

#[test]
fn energy_is_clamped_with_a_warning() {
    let text = "material\ndiffuse 0.8 0.2 0\nreflective 0.6 0.2 1\nemitted 0 0 0\n";
    let s = parse(text).unwrap();
    let m = &s.materials[0];
    let Albedo::Constant(d) = m.diffuse else { panic!("constant albedo") };
    assert!(approx(d, Vec3::new(0.8 / 1.4, 0.2, 0.0)));
    assert!(approx(m.reflective, Vec3::new(0.6 / 1.4, 0.2, 1.0)));
    assert!(s.warnings.iter().any(|w| w.contains("t.obj:1:") && w.contains("energy")));
}

#[test]
fn defaults_and_comments() {
    let text = "# a comment\n\n\tmaterial   # trailing\ndiffuse\t1 1 1\n\nv 0 0 0\n";
    let s = parse(text).unwrap();
    assert_eq!(s.background, Vec3::ONE);
    assert_eq!(s.camera, CameraDesc::default());
    assert!(s.warnings.iter().any(|w| w.contains("no camera")));
}

#[test]
fn camera_blocks_take_fields_in_any_order() {
    let text = "OrthographicCamera{ size 3 up 1 0 0\n point_of_interest <1,2,3>\n camera_position 1, 2, 9 }\n";
    let s = parse(text).unwrap();
    let c = &s.camera;
    assert_eq!((c.position, c.look_at, c.up), (Vec3::new(1.0, 2.0, 9.0), Vec3::new(1.0, 2.0, 3.0), Vec3::X));
    assert_eq!(c.projection, Projection::Orthographic { size: 3.0 });
}

#[test]
fn texture_rows_bottom_up_and_srgb_decoded() {
    let dir = std::env::temp_dir().join(format!("photonlab-seed-tex-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // 1 x 2 image: the file's first row (top) is sRGB 255, its last (bottom) sRGB 64.
    let mut ppm = b"P6 1 2 255\n".to_vec();
    ppm.extend_from_slice(&[255, 255, 255, 64, 32, 0]);
    std::fs::write(dir.join("tiny.ppm"), &ppm).unwrap();
    let s = parse_seed("material\ntexture_file tiny.ppm\n", Path::new("t.obj"), &dir).unwrap();
    let t = &s.textures[0];
    let bottom = Vec3::new(srgb_to_linear(64.0 / 255.0), srgb_to_linear(32.0 / 255.0), 0.0);
    assert!(approx(t.lookup(Vec2::new(0.5, 0.25)), bottom), "t = 0 is the last row of the file");
    assert!(approx(t.lookup(Vec2::new(0.5, 0.75)), Vec3::ONE));
    assert!((bottom.x - 0.051_269_46).abs() < 1e-6);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_inputs_name_line_and_column() {
    let cases: &[(&str, usize, usize, &str)] = &[
        ("material\nfoo 1 2\n", 2, 1, "unknown keyword `foo`"),
        ("material\nv 0 0 0\nv 1 0 0\nm 0\nf3 1 2 9\n", 5, 8, "out of range"),
        ("material\nv 0 0 0\nm 0\nf3 1 0 1\n", 4, 6, "out of range"),
        ("material\nv 0 0 0\nm 0\nf3 1 1 x\n", 4, 8, "vertex index"),
        ("material\ntexture_file  nothere.ppm\n", 2, 15, "nothere.ppm"),
        ("material\nv 0 nan 0\n", 2, 5, "not a finite number"),
        ("material\nv 0 0 -inf\n", 2, 7, "not a finite number"),
        ("material\nv 0 zero 0\n", 2, 5, "expected a number"),
        ("material\nv 1 2\n", 2, 6, "takes 3"),
        ("material\nv 1 2 3 4\n", 2, 9, "takes 3"),
        ("material\nf 1 2 3\n", 2, 8, "takes 4"),
        ("v 0 0 0\nm 0\n", 2, 1, "before any `material`"),
        ("material\nm 1\n", 2, 3, "does not exist"),
        ("material\nm -1\n", 2, 3, "material index"),
        ("material\ns 0 0 0 -1\n", 2, 9, "radius"),
        ("material\nr 0 0 0 2 4 3\n", 2, 13, "outer radius"),
        ("material\nr 0 0 0 0 4 5\n", 2, 9, "height"),
        ("material\ndiffuse 1 -0.5 1\n", 2, 11, "negative"),
        ("material\ndiffuse 1 1 1\ndiffuse 1 1 1\n", 3, 1, "twice"),
        ("diffuse 1 1 1\n", 1, 1, "outside a `material` block"),
        ("vt 0 0\n", 1, 1, "before any `v`"),
        ("s 0 0 0 1\n", 1, 1, "before any `material`"),
        ("material\nroughness -1\n", 2, 11, "roughness"),
        ("PerspectiveCamera {\n camera_position <0,0,5>\n point_of_interest <0,0,0>\n up <0,1,0>\n", 1, 1, "unterminated"),
        ("PerspectiveCamera {\n camera_position <0,0,5>\n lens 3\n}\n", 3, 2, "unknown `PerspectiveCamera` field"),
        ("PerspectiveCamera {\n camera_position <0,0,5>\n up <0,1>\n}\n", 4, 1, "needs 3"),
        ("PerspectiveCamera {\n camera_position <0,0,5>\n up <0,1,0> angle 30\n}\n", 1, 1, "lacks `point_of_interest`"),
        ("PerspectiveCamera {\n camera_position 0 0 5 point_of_interest 0 0 0 up 0 0 1 angle 30 }\n", 2, 51, "parallel"),
        ("PerspectiveCamera {\n camera_position 0 0 5 point_of_interest 0 0 0 up 0 1 0 angle 180 }\n", 2, 63, "angle"),
        ("PerspectiveCamera {\n camera_position 0 0 5 point_of_interest 0 0 0 up 0 1 0 angle 30 } x\n", 2, 68, "after"),
        ("OrthographicCamera {\n angle 3\n}\n", 2, 2, "unknown `OrthographicCamera` field"),
        ("PerspectiveCamera\n", 1, 1, "unterminated"),
        ("PerspectiveCamera camera_position 0 0 5 }\n", 1, 19, "expected `{`"),
        ("background_color 1 1 1\nbackground_color 1 1 1\n", 2, 1, "second"),
        ("}\n", 1, 1, "unknown keyword"),
    ];
    for &(text, line, col, needle) in cases {
        let (l, c, msg) = error_of(text);
        assert_eq!((l, c), (line, col), "{text:?}: {msg}");
        assert!(msg.contains(needle), "{text:?}: `{msg}` lacks `{needle}`");
    }
}

#[test]
fn truncated_scene_is_an_error_at_the_cut() {
    let full = std::fs::read_to_string(scenes_dir().join("cornell_box.obj")).unwrap();
    // Cut inside "f 2 6 8 4" (line 44): a face with too few indices.
    let cut = full.find("f 2 6").unwrap() + 5;
    let (line, _, msg) = error_of(&full[..cut]);
    assert_eq!(line, 44, "{msg}");
    // Cut inside the camera block: unterminated block, reported at its first line.
    let cut = full.find("angle").unwrap();
    let (line, _, msg) = error_of(&full[..cut]);
    assert_eq!(line, 46, "{msg}");
    assert!(msg.contains("unterminated"));
}

/// Mutations of the shipped scenes: random line deletions, duplications, byte edits.
fn mutated(base: &'static str) -> impl Strategy<Value = String> {
    let edits = prop::collection::vec((0usize..4, any::<prop::sample::Index>(), any::<char>()), 1..8);
    edits.prop_map(move |edits| {
        let mut lines: Vec<String> = base.lines().map(String::from).collect();
        for (kind, at, ch) in edits {
            if lines.is_empty() {
                break;
            }
            let i = at.index(lines.len());
            match kind {
                0 => {
                    lines.remove(i);
                }
                1 => lines.insert(i, lines[i].clone()),
                2 => {
                    let l = &mut lines[i];
                    let k = at.index(l.chars().count() + 1);
                    let byte = l.char_indices().nth(k).map_or(l.len(), |(b, _)| b);
                    l.insert(byte, ch);
                }
                _ => {
                    let l = &mut lines[i];
                    let k = at.index(l.len() + 1);
                    l.truncate((0..=k).rev().find(|&b| l.is_char_boundary(b)).unwrap_or(0));
                }
            }
        }
        lines.join("\n")
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn mutated_scenes_never_panic(text in mutated(include_str!("../../../scenes/reflective_ring.obj"))) {
        match parse(&text) {
            Ok(s) => prop_assert!(s.triangles.iter().all(|t| t.p.iter().all(|p| p.is_finite()))),
            Err(e) => prop_assert!(e.downcast_ref::<ParseError>().is_some_and(|p| p.line >= 1 && p.column >= 1)),
        }
    }

    #[test]
    fn random_text_never_panics(text in "(?s)[ -~\t\n]{0,200}") {
        let _ = parse(&text);
    }

    #[test]
    fn keyword_soup_never_panics(lines in prop::collection::vec(
        ("(material|diffuse|texture_file|reflective|roughness|emitted|m|v|vt|f|f3|s|r|background_color|PerspectiveCamera|\\{|\\}|up|angle)",
         prop::collection::vec("(-?[0-9]{1,2}(\\.[0-9])?|nan|inf|<|>|,|\\{|\\}|wood.ppm)", 0..7)),
        0..30)) {
        let text: String = lines.iter().map(|(k, f)| format!("{k} {}\n", f.join(" "))).collect();
        let _ = parse(&text);
    }
}
