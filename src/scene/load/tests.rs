//! Tests of the dispatch: formats by extension and content, files that are not scenes,
//! the light-source warning, and text decoding.
use super::*;
use crate::scene::desc::{MaterialDesc, TriangleDesc};
use glam::{Vec2, Vec3};
use std::path::PathBuf;

fn scenes_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("photonlab-load-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn detect(path: &str, text: &str) -> Result<SceneFormat, ParseError> {
    detect_format(Path::new(path), text.as_bytes())
}

#[test]
fn formats_are_detected_by_extension_then_content() {
    assert_eq!(detect("x.obj", "v 0 0 0\nf3 1 1 1\n"), Ok(SceneFormat::Seed));
    assert_eq!(detect("x.obj", "mtllib a.mtl\nv 0 0 0\ns off\ns 1\nf 1 2 3\n"), Ok(SceneFormat::Obj));
    assert_eq!(detect("x.OBJ", "s 0 0 0 1\n"), Ok(SceneFormat::Seed));
    assert_eq!(detect("x.obj", "PerspectiveCamera {\n}\n"), Ok(SceneFormat::Seed));
    assert_eq!(detect("x.RON", ""), Ok(SceneFormat::Ron));
    assert_eq!(detect("x.xml", "<scene/>"), Ok(SceneFormat::Mitsuba));
    assert_eq!(detect("x.ply", "ply\n"), Ok(SceneFormat::Ply));
    // What the content says does not make another extension a scene.
    for (path, needle) in [("x.scene", "`.scene` files"), ("junk.txt", "`.txt` files"), ("Makefile", "no extension")] {
        let e = detect(path, "(\n shapes: [])").unwrap_err();
        assert_eq!((e.line, e.column), (1, 1));
        assert!(e.message.starts_with("not a scene: ") && e.message.contains(needle), "{e}");
        assert!(e.message.contains(&formats_read()), "{e}");
    }
}

#[test]
fn the_formats_are_named() {
    assert_eq!(
        formats_read(),
        "`.obj` (seed-dialect scenes or Wavefront OBJ + MTL), `.ron` (photonlab RON scenes) and `.xml` (Mitsuba 3 XML scenes); `.ply` (PLY meshes) only as shapes of a Mitsuba scene"
    );
}

/// `.ply` is refused, not read as OBJ (every line skipped, an empty white image), and so
/// is a text file under any other name.
#[test]
fn unsupported_and_unknown_files_are_refused_at_their_first_line() {
    let dir = temp_dir("refused");
    let cases = [
        ("bunny.ply", "ply\nformat ascii 1.0\nend_header\n", "PLY meshes are not scenes of their own"),
        ("junk.txt", "hello world\nthis is not a scene\n", "not a scene: photonlab does not read `.txt` files"),
        ("junk.obj", "hello world\nthis is not a scene\n", "not a scene: no vertex, face or shape found"),
    ];
    for (name, text, needle) in cases {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let err = load_scene(&path).unwrap_err();
        let msg = format!("{err:#}");
        assert!(msg.contains(&format!("{}:1:1: ", path.display())) && msg.contains(needle), "{name}: {msg}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Seed and RON files that parse but hold no shape are refused too (the RON one at its
/// `shapes` field).
#[test]
fn scenes_without_a_shape_are_refused() {
    let dir = temp_dir("noshape");
    let cases = [
        ("m.obj", "material\ndiffuse 0.5 0.5 0.5\nv 0 0 0\n", (1, 1)),
        ("e.ron", "(\n  // shapes: none yet\n  materials: {},\n  shapes: [],\n)\n", (4, 3)),
        ("n.ron", "(materials: {})\n", (1, 1)),
    ];
    for (name, text, at) in cases {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let err = load_scene(&path).unwrap_err();
        let pe = err.downcast_ref::<ParseError>().unwrap_or_else(|| panic!("{name}: {err:#}"));
        assert_eq!((pe.line, pe.column), at, "{name}: {err:#}");
        assert_eq!(pe.message, "not a scene: no face, sphere or ring found", "{name}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A one-triangle scene description with `emitted` on its face, `background` and `lights`.
fn one_face(emitted: f32, background: Vec3, lights: Vec<LightDesc>) -> SceneDesc {
    let material = MaterialDesc { emitted: Vec3::splat(emitted), ..MaterialDesc::default() };
    let tri = TriangleDesc { p: [Vec3::ZERO, Vec3::X, Vec3::Y], uv: [Vec2::ZERO; 3], material: 0, two_sided: false, normals: None };
    SceneDesc { materials: vec![material], triangles: vec![tri], background, lights, ..SceneDesc::default() }
}

#[test]
fn a_scene_without_a_light_source_is_warned_about() {
    let p = Path::new("s.obj");
    let black = no_light_warning(&one_face(0.0, Vec3::ZERO, vec![]), p).unwrap();
    assert!(black.starts_with("s.obj: the image will be black: the scene has no light source"), "{black}");
    let backdrop = no_light_warning(&one_face(0.0, Vec3::ONE, vec![]), p).unwrap();
    assert!(backdrop.starts_with("s.obj: only the backdrop will be visible: the scene has no light source"), "{backdrop}");
    assert_eq!(no_light_warning(&one_face(2.0, Vec3::ZERO, vec![]), p), None, "an emitting face lights it");
    // Lights of `lights` count although no face emits; lights without power do not.
    let lit = [
        LightDesc::Point { position: Vec3::Y, intensity: Vec3::ONE },
        LightDesc::Spot { position: Vec3::Y, direction: -Vec3::Y, intensity: Vec3::X, cutoff_deg: 30.0, beam_width_deg: 20.0 },
        LightDesc::Directional { direction: -Vec3::Y, irradiance: Vec3::Z },
        LightDesc::Environment { radiance: Vec3::splat(0.1) },
    ];
    for l in lit {
        assert_eq!(no_light_warning(&one_face(0.0, Vec3::ZERO, vec![l.clone()]), p), None, "{}", l.kind());
    }
    let dark = [LightDesc::Point { position: Vec3::Y, intensity: Vec3::ZERO }, LightDesc::Environment { radiance: Vec3::ZERO }];
    assert!(no_light_warning(&one_face(0.0, Vec3::ZERO, dark.to_vec()), p).is_some(), "zero-power lights light nothing");
}

/// The dispatch adds the warning whatever the format (each loader used to word its own).
#[test]
fn every_format_warns_of_no_light_through_the_dispatch() {
    let dir = temp_dir("nolight");
    let files = [
        ("a.obj", "material\ndiffuse 0.5 0.5 0.5\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\nbackground_color 0 0 0\n", "the image will be black"),
        ("b.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "only the backdrop will be visible"),
        ("c.ron", "(materials: {\"w\": (diffuse: (0.5, 0.5, 0.5))}, shapes: [sphere(center: (0, 0, 0), radius: 1, material: \"w\")])", "only the backdrop"),
    ];
    for (name, text, needle) in files {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let desc = load_scene(&path).unwrap_or_else(|e| panic!("{name}: {e:#}"));
        let w: Vec<&String> = desc.warnings.iter().filter(|w| w.contains("no light source")).collect();
        assert!(w.len() == 1 && w[0].contains(needle) && w[0].contains(name), "{name}: {:?}", desc.warnings);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_shipped_scene_loads_lit() {
    let mut n = 0;
    for entry in std::fs::read_dir(scenes_dir()).unwrap() {
        let path = entry.unwrap().path();
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        if ext == "obj" || ext == "ron" {
            let scene = load_scene(&path).unwrap_or_else(|e| panic!("{}: {e:#}", path.display()));
            assert!(!scene.triangles.is_empty(), "{}", path.display());
            assert!(no_light_warning(&scene, &path).is_none(), "{}", path.display());
            n += 1;
        }
    }
    assert!(n >= 6, "expected the five seed scenes and the RON Cornell box, found {n}");
}

/// A camera that looks away from every surface is found by the probe; one that looks at
/// the scene is not.
#[test]
fn a_camera_that_sees_nothing_is_found() {
    let mut desc = load_scene(&scenes_dir().join("cornell_box.obj")).unwrap();
    let p = Path::new("cornell_box.obj");
    assert_eq!(camera_sees_nothing(&crate::scene::Scene::build(desc.clone()), 64, 32, p), None);
    // From far outside the box, looking away from it.
    desc.camera.position = Vec3::new(0.0, 0.0, 100.0);
    desc.camera.look_at = Vec3::new(0.0, 0.0, 200.0);
    let w = camera_sees_nothing(&crate::scene::Scene::build(desc), 64, 32, p).unwrap();
    assert!(w.contains("only the backdrop will be visible: no camera ray meets a surface (32 x 16 rays"), "{w}");
}

#[test]
fn invalid_utf8_names_the_line() {
    let dir = temp_dir("utf8");
    let path = dir.join("bad.obj");
    std::fs::write(&path, b"material\ndiffuse 1 1 1\nv 0 \xff 0\n").unwrap();
    let err = load_scene(&path).unwrap_err();
    let pe = err.downcast_ref::<ParseError>().unwrap();
    assert_eq!((pe.line, pe.column), (3, 5));
    assert!(load_scene(&dir.join("missing.obj")).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A shipped scene saved with a UTF-8 byte-order mark and CRLF line ends (a Windows
/// editor) loads as the original does.
#[test]
fn byte_order_mark_and_crlf_are_accepted() {
    let dir = temp_dir("bom");
    let original = scenes_dir().join("cornell_box.obj");
    let text = std::fs::read_to_string(&original).unwrap();
    let mut bytes = vec![0xEF, 0xBB, 0xBF];
    bytes.extend(text.replace('\n', "\r\n").into_bytes());
    let path = dir.join("cornell_box.obj");
    std::fs::write(&path, bytes).unwrap();
    let (a, b) = (load_scene(&original).unwrap(), load_scene(&path).unwrap_or_else(|e| panic!("{e:#}")));
    assert_eq!((a.triangles, a.materials), (b.triangles, b.materials));
    let _ = std::fs::remove_dir_all(&dir);
}
