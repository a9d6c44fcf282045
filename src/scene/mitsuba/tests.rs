//! The loader on the shipped Cornell box and on small scenes written here: what maps to
//! what, and every kind of bad input as an error at its file:line:col.
use std::path::{Path, PathBuf};

use glam::Vec3;
use proptest::prelude::*;

use super::parse_mitsuba;
use crate::error::ParseError;
use crate::scene::desc::{Albedo, Projection, SceneDesc};
use crate::scene::surface::Surface;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn cbox() -> PathBuf {
    repo().join("scenes/cbox/cbox.xml")
}

/// A fresh directory with `files` written in it.
fn dir_with(tag: &str, files: &[(&str, &str)]) -> PathBuf {
    let d = std::env::temp_dir().join(format!("photonlab-mitsuba-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    for (name, text) in files {
        std::fs::write(d.join(name), text).unwrap();
    }
    d
}

/// The position of a loader error (it must carry one).
fn located(r: anyhow::Result<SceneDesc>) -> (ParseError, String) {
    let e = r.expect_err("the input is bad");
    let msg = format!("{e:#}");
    let pe = e.chain().find_map(|c| c.downcast_ref::<ParseError>()).cloned().unwrap_or_else(|| panic!("no position: {msg}"));
    (pe, msg)
}

const SENSOR: &str = r#"<sensor type="perspective"><float name="fov" value="40"/><film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/><rfilter type="box"/></film></sensor>"#;

fn scene(body: &str) -> String {
    format!("<scene version=\"3.0.0\">\n{SENSOR}\n{body}\n</scene>\n")
}

#[test]
fn the_cornell_box_loads_as_mitsuba_defines_it() {
    let s = parse_mitsuba(&cbox(), &[]).unwrap_or_else(|e| panic!("{e:#}"));
    assert_eq!(s.triangles.len(), 12, "five walls and the light, two triangles each");
    assert!(s.triangles.iter().all(|t| t.two_sided), "Mitsuba geometry blocks rays from both sides");
    assert_eq!(s.spheres.len(), 2);
    assert_eq!(s.hints.resolution, Some((256, 256)));
    assert_eq!(s.hints.spp, Some(16));
    assert_eq!(s.hints.max_depth, Some(-1));
    assert_eq!(s.background, Vec3::ZERO, "rays that miss see black in Mitsuba");
    let m = |i: u32| &s.materials[i as usize];
    let light = s.triangles.iter().find(|t| m(t.material).emitted != Vec3::ZERO).unwrap();
    assert_eq!(m(light.material).emitted, Vec3::new(18.4, 15.6, 8.0));
    assert!(light.p.iter().all(|p| p.y == 0.99));
    let n = (light.p[1] - light.p[0]).cross(light.p[2] - light.p[0]);
    assert!(n.y < 0.0, "the light faces down into the box");
    let mirror = m(s.spheres.iter().find(|sp| sp.center.x < 0.0).unwrap().material);
    assert!(matches!(mirror.surface, Surface::Conductor(c) if c.alpha == 0.0 && c.k == Vec3::ONE && c.eta == Vec3::ZERO));
    let glass = m(s.spheres.iter().find(|sp| sp.center.x > 0.0).unwrap().material);
    assert!(matches!(glass.surface, Surface::Dielectric(d) if d.ior == 1.5 && d.ext_ior == 1.0));
    assert!(!glass.front_only && mirror.front_only, "dielectrics are two-sided, conductors one-sided");
    let red = s.triangles.iter().find(|t| t.p.iter().all(|p| p.x == -1.0)).map(|t| m(t.material)).unwrap();
    assert!(red.front_only && red.diffuse == Albedo::Constant(Vec3::new(0.63, 0.065, 0.05)));
    match s.camera.projection {
        Projection::PerspectiveAxis { fov_deg, near_clip, .. } => assert!((fov_deg - 39.3).abs() < 1e-5 && (near_clip - 0.01).abs() < 1e-7),
        ref p => panic!("{p:?}"),
    }
    assert!((s.camera.position - Vec3::new(0.0, 0.0, 3.9)).length() < 1e-6);
}

#[test]
fn command_line_defines_win_over_defaults() {
    let d = |k: &str, v: &str| (k.to_string(), v.to_string());
    let s = parse_mitsuba(&cbox(), &[d("left_sphere", "white"), d("right_sphere", "white"), d("res", "32")]).unwrap();
    assert!(s.spheres.iter().all(|sp| s.materials[sp.material as usize].surface == Surface::Seed));
    assert_eq!(s.hints.resolution, Some((32, 32)));
    assert!(s.warnings.iter().any(|w| w.contains("left_sphere=white")), "the report names the parameters");
}

#[test]
fn bad_input_is_an_error_at_its_place() {
    let cases: &[(&str, &str, (usize, usize), &str)] = &[
        ("malformed", "<scene version=\"3.0.0\">\n  <shape type=\"obj\">\n</scene>\n", (3, 1), "malformed XML"),
        ("plugin", &scene("<shape type=\"teapot\"/>"), (3, 1), "unsupported shape type `teapot`"),
        ("bsdf", &scene("<shape type=\"cube\"><bsdf type=\"plastic\"/></shape>"), (3, 20), "not supported yet"),
        ("mesh", &scene("<shape type=\"obj\"><string name=\"filename\" value=\"nope.obj\"/></shape>"), (3, 50), "no mesh file"),
        ("param", &scene("<shape type=\"sphere\"><float name=\"radius\" value=\"$r\"/></shape>"), (3, 50), "`$r` has no value"),
        ("number", &scene("<shape type=\"sphere\"><float name=\"radius\" value=\"one\"/></shape>"), (3, 50), "expected a number, found `one`"),
        ("unread", &scene("<shape type=\"sphere\"><float name=\"radus\" value=\"1\"/></shape>"), (3, 22), "parameter `radus` is not supported"),
        ("ref", &scene("<shape type=\"sphere\"><ref id=\"nowhere\"/></shape>"), (3, 31), "no element has this id"),
        ("nosensor", "<scene version=\"3.0.0\"/>\n", (1, 1), "no <sensor>"),
        ("version", "<scene version=\"0.6.0\">\n</scene>\n", (1, 17), "older than 2.0"),
    ];
    let mut wrong = Vec::new();
    for (tag, text, (line, col), needle) in cases {
        let d = dir_with(tag, &[("s.xml", text)]);
        let (pe, msg) = located(parse_mitsuba(&d.join("s.xml"), &[]));
        if !msg.contains(needle) || (pe.file.as_path(), pe.line, pe.column) != (d.join("s.xml").as_path(), *line, *col) {
            wrong.push(format!("{tag}: expected {line}:{col} `{needle}`, got {msg}"));
        }
        let _ = std::fs::remove_dir_all(&d);
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn includes_splice_and_cycles_are_refused() {
    let d = dir_with(
        "include",
        &[("main.xml", &scene("<include filename=\"part.xml\"/>")), ("part.xml", "<scene version=\"3.0.0\">\n<shape type=\"cube\"/>\n</scene>")],
    );
    let s = parse_mitsuba(&d.join("main.xml"), &[]).unwrap_or_else(|e| panic!("{e:#}"));
    assert_eq!(s.triangles.len(), 12, "the included cube");
    std::fs::write(d.join("part.xml"), "<scene version=\"3.0.0\">\n  <include filename=\"main.xml\"/>\n</scene>").unwrap();
    let (pe, msg) = located(parse_mitsuba(&d.join("main.xml"), &[]));
    assert!(msg.contains("<include> cycle"), "{msg}");
    assert_eq!((pe.file.file_name().unwrap().to_str(), pe.line), (Some("part.xml"), 2), "{msg}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn approximations_are_reported() {
    let body = r#"<shape type="cube"><bsdf type="roughconductor"><string name="material" value="Au"/><float name="alpha_u" value="0.1"/><float name="alpha_v" value="0.4"/></bsdf></shape>
<shape type="sphere"><emitter type="area"><rgb name="radiance" value="1"/></emitter></shape>"#;
    let text = scene(body).replace("<rfilter type=\"box\"/>", "<rfilter type=\"tent\"/>");
    let d = dir_with("approx", &[("s.xml", &text)]);
    let s = parse_mitsuba(&d.join("s.xml"), &[]).unwrap_or_else(|e| panic!("{e:#}"));
    for needle in ["Beckmann", "anisotropic", "tent", "tessellated"] {
        assert!(s.warnings.iter().any(|w| w.contains(needle)), "no warning about {needle}: {:?}", s.warnings);
    }
    let au = crate::scene::surface::conductor_preset("Au").unwrap();
    assert!(s.materials.iter().any(|m| matches!(m.surface, Surface::Conductor(c) if (c.eta, c.k) == au && (c.alpha - 0.2).abs() < 1e-6)));
    assert!(s.spheres.is_empty() && s.triangles.len() > 12 * 1000, "the emitting sphere is triangles");
    let _ = std::fs::remove_dir_all(&d);
}

/// Random edits of the Cornell box file (in a copy of its folder): the loader returns a
/// scene or an error at a line:col inside the edited file (or at a mesh file's own
/// position), and never panics.
fn check_mutated(text: &str, dir: &Path) {
    let path = dir.join("cbox.xml");
    std::fs::write(&path, text).unwrap();
    let Err(e) = parse_mitsuba(&path, &[]) else { return };
    let msg = format!("{e:#}");
    let pe = e.chain().find_map(|c| c.downcast_ref::<ParseError>()).unwrap_or_else(|| panic!("error without a position: {msg}"));
    let source = if pe.file == path { text.to_string() } else { std::fs::read_to_string(&pe.file).unwrap_or_default() };
    let lines: Vec<&str> = source.split('\n').collect();
    assert!(pe.line >= 1 && pe.line <= lines.len(), "line outside the input: {msg}");
    assert!(pe.column >= 1 && pe.column <= lines[pe.line - 1].chars().count() + 2, "column outside the line: {msg}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 150, ..ProptestConfig::default() })]
    #[test]
    fn mutated_cornell_boxes_load_or_fail_at_a_place(edits in proptest::collection::vec((any::<usize>(), 0u8..4, any::<u8>()), 1..4)) {
        let dir = std::env::temp_dir().join(format!("photonlab-mitsuba-prop-{}", std::process::id()));
        if !dir.join("meshes").is_dir() {
            std::fs::create_dir_all(dir.join("meshes")).unwrap();
            for e in std::fs::read_dir(repo().join("scenes/cbox/meshes")).unwrap() {
                let e = e.unwrap();
                std::fs::copy(e.path(), dir.join("meshes").join(e.file_name())).unwrap();
            }
        }
        let mut bytes = std::fs::read(cbox()).unwrap();
        const TOKENS: &[&[u8]] = &[b"<", b">", b"\"", b"$", b"NaN", b"-1", b"1e39", b"<include filename=\"cbox.xml\"/>", b"</shape>", b"<ref id=\"red\"/>", b"&amp;", b"\xff"];
        for (pos, kind, byte) in edits {
            let p = pos % (bytes.len() + 1);
            match kind {
                0 => { if p < bytes.len() { bytes[p] = byte; } }
                1 => { bytes.splice(p..p, TOKENS[byte as usize % TOKENS.len()].iter().copied()); }
                2 => { let end = (p + byte as usize % 8).min(bytes.len()); bytes.drain(p..end); }
                _ => bytes.truncate(p),
            }
        }
        let text = String::from_utf8_lossy(&bytes).into_owned();
        check_mutated(&text, &dir);
    }
}
