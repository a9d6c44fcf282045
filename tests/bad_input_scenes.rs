//! Files that are not scenes, through the scene dispatch (`scene::load::load_scene_bytes`,
//! what `load_scene` and every command use): whatever the extension and the content, the
//! answer is a scene with at least one shape or an error at a line:column of the file,
//! and a file of another format is never read as OBJ. The property is the `scene_file`
//! fuzz target's (fuzz/), run here for a bounded number of cases.
use photonlab::error::ParseError;
use photonlab::scene::load::{SceneFormat, formats_read, load_scene_bytes};
use photonlab::scene::{Scene, load_scene};
use proptest::prelude::*;
use proptest::test_runner::Config;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// File names the dispatch must tell apart: known, upper case, unsupported, unknown, none.
const NAMES: [&str; 8] = ["f.obj", "f.OBJ", "f.ron", "f.xml", "f.ply", "f.txt", "f", "f.obj.bak"];

/// Lines of other formats and of prose, to build files that are not scenes.
const LINES: &[&str] = &[
    "hello world",
    "this is not a scene",
    "<?xml version=\"1.0\" encoding=\"utf-8\"?>",
    "<scene version=\"3.0.0\"><shape type=\"obj\"><string name=\"filename\" value=\"a.obj\"/></shape></scene>",
    "ply",
    "format ascii 1.0",
    "element vertex 3",
    "end_header",
    "{\"json\": true}",
    "# a comment",
    "",
    "v 0 0 0",
    "v 1 0 0",
    "v 0 1 0",
    "f 1 2 3",
    "l 1 2 3",
    "vp 0.5",
    "cstype bezier",
    "materail",
    "difuse 1 1 1",
    "(shapes: [])",
    "s 1",
];

fn contents() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        proptest::collection::vec(any::<u8>(), 0..64),
        proptest::collection::vec(proptest::sample::select(LINES), 0..12).prop_map(|ls| ls.join("\n").into_bytes()),
        // A shipped scene, cut anywhere.
        (proptest::sample::select(&["cornell_box.obj", "reflective_ring.obj", "cornell_mirror.ron"][..]), any::<prop::sample::Index>()).prop_map(|(f, cut)| {
            let text = std::fs::read(repo().join("scenes").join(f)).unwrap();
            let at = cut.index(text.len() + 1);
            text[..at].to_vec()
        }),
    ]
}

/// The property of every answer: a scene with a shape, or a [`ParseError`] for `file` at
/// a position inside `input` that the message names.
fn check(file: &Path, input: &[u8]) -> Result<(), TestCaseError> {
    match load_scene_bytes(input, file) {
        Ok(desc) => {
            prop_assert!(
                !(desc.triangles.is_empty() && desc.spheres.is_empty() && desc.rings.is_empty()),
                "{}: a scene without a shape loaded",
                file.display()
            );
            let ext = file.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
            prop_assert!(matches!(ext.as_deref(), Some("obj" | "ron")), "{}: loaded a file of an extension photonlab does not read", file.display());
            let _ = Scene::build(desc);
        }
        Err(e) => {
            let msg = format!("{e:#}");
            // A RON scene's mesh names another file: its error is about that file.
            if msg.contains("mesh `") {
                return Ok(());
            }
            let Some(pe) = e.chain().find_map(|c| c.downcast_ref::<ParseError>()) else {
                return Err(TestCaseError::fail(format!("error without a file position: {msg}")));
            };
            prop_assert_eq!(&pe.file, file, "{}", msg);
            let text = String::from_utf8_lossy(input);
            let lines: Vec<&str> = text.split('\n').collect();
            prop_assert!(pe.line >= 1 && pe.line <= lines.len(), "line {} outside 1..={}: {}", pe.line, lines.len(), msg);
            prop_assert!(pe.column >= 1 && pe.column <= lines[pe.line - 1].chars().count() + 2, "column {}: {}", pe.column, msg);
            prop_assert!(msg.contains(&format!("{}:{}:{}", file.display(), pe.line, pe.column)), "{}", msg);
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(Config { cases: 600, failure_persistence: None, ..Config::default() })]

    #[test]
    fn any_file_under_any_name_is_a_scene_or_an_error_at_its_place(name in proptest::sample::select(&NAMES[..]), input in contents()) {
        let file = Path::new("/nonexistent-photonlab-dir").join(name);
        check(&file, &input)?;
    }
}

/// Each refusal names the place and the reason; a PLY file is refused at once whatever it
/// holds, an XML file is read by the Mitsuba loader only (both were once read as OBJ,
/// every line skipped, and rendered white).
#[test]
fn every_kind_of_non_scene_is_refused_with_its_reason() {
    let ring = std::fs::read(repo().join("scenes/reflective_ring.obj")).unwrap();
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("junk.txt", b"hello world\nthis is not a scene\n".to_vec(), "junk.txt:1:1: not a scene: photonlab does not read `.txt` files"),
        ("ring.txt", ring.clone(), "ring.txt:1:1: not a scene: photonlab does not read `.txt` files"),
        ("ring", ring, "ring:1:1: not a scene: the file name has no extension"),
        ("junk.obj", b"hello world\nthis is not a scene\n".to_vec(), "junk.obj:1:1: not a scene: no vertex, face or shape found"),
        ("empty.obj", Vec::new(), "empty.obj:1:1: not a scene: no vertex, face or shape found"),
        ("scene.xml", b"<scene version=\"3.0.0\"/>\n".to_vec(), "scene.xml:1:1: the scene has no <sensor>"),
        ("mesh.ply", b"ply\nformat binary_little_endian 1.0\n\xff\xfe".to_vec(), "mesh.ply:1:1: PLY meshes are not scenes of their own"),
        ("empty.ron", b"(shapes: [])".to_vec(), "empty.ron:1:2: not a scene: no face, sphere or ring found"),
        ("lights_only.obj", b"material\nemitted 1 1 1\n".to_vec(), "lights_only.obj:1:1: not a scene: no face, sphere or ring found"),
    ];
    for (name, bytes, want) in cases {
        let msg = format!("{:#}", load_scene_bytes(&bytes, Path::new(name)).unwrap_err());
        assert!(msg.starts_with(want), "{name}: {msg}");
        if !name.ends_with(".obj") && !name.ends_with(".ron") && !name.ends_with(".xml") {
            assert!(msg.contains(&formats_read()), "{name}: the error names the formats photonlab reads: {msg}");
        }
    }
    assert!(SceneFormat::Ply.loader().is_none() && SceneFormat::Mitsuba.loader().is_some());
}

/// The shipped scenes and experiments all load through the dispatch, lit.
#[test]
fn shipped_scenes_load_without_a_refusal_or_a_light_warning() {
    for entry in std::fs::read_dir(repo().join("scenes")).unwrap() {
        let path = entry.unwrap().path();
        if matches!(path.extension().and_then(|e| e.to_str()), Some("obj" | "ron")) {
            let desc = load_scene(&path).unwrap_or_else(|e| panic!("{}: {e:#}", path.display()));
            assert!(!desc.warnings.iter().any(|w| w.contains("no light source") || w.contains("skipped")), "{}: {:?}", path.display(), desc.warnings);
        }
    }
}
