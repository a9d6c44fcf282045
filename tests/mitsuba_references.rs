//! photonlab's path tracer against references Mitsuba 3 rendered from the same XML files
//! (`refs/*_mitsuba_ref.exr`, made by `photonlab reference SCENE.xml --mitsuba`; the
//! command and its figures are in each `_meta.json`). These are the diffuse-only
//! versions of the shipped scenes (their `-D` parameters turn the glass, mirror and
//! metal diffuse), which the renderer draws today: every channel mean within 2 %.
use std::collections::BTreeMap;
use std::path::PathBuf;

use photonlab::experiment::Experiment;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Renders `scene` with `defines` by photonlab's path tracer and compares the channel
/// means with the Mitsuba reference `reference`; returns the relative differences.
fn path_traced_against(scene: &str, defines: &[(&str, &str)], reference: &str, (w, h): (u32, u32), spp: u32) -> [f64; 3] {
    let path = repo().join(scene);
    let mut exp =
        Experiment::from_str(&format!("(scene: {:?}, resolution: ({w}, {h}), seed: 3, stages: (shade: path(spp: {spp})))", path.display().to_string()), &path)
            .unwrap();
    exp.scene_defines = defines.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect::<BTreeMap<_, _>>();
    let (built, _) = photonlab::run::load_scene(&exp).unwrap_or_else(|e| panic!("{e:#}"));
    let film = photonlab::run::execute(&exp, built, 0.0, &Default::default()).unwrap().film;
    let reference = photonlab::film::read_exr(&repo().join(reference)).unwrap();
    let (a, b) = (film.mean(), reference.mean());
    let rel = [0, 1, 2].map(|c| (a[c] as f64 - b[c] as f64) / b[c] as f64);
    eprintln!("{scene}: photonlab {a:?}, Mitsuba {b:?}, relative {rel:?}");
    rel
}

#[test]
fn diffuse_cornell_box_matches_mitsuba() {
    let rel =
        path_traced_against("scenes/cbox/cbox.xml", &[("left_sphere", "white"), ("right_sphere", "white")], "refs/cbox_diffuse_mitsuba_ref.exr", (32, 32), 256);
    assert!(rel.iter().all(|r| r.abs() < 0.02), "channel means differ by {rel:?}");
}

#[test]
fn diffuse_knot_matches_mitsuba() {
    let rel = path_traced_against("scenes/ply_metal/ply_metal.xml", &[("knot", "white")], "refs/ply_metal_diffuse_mitsuba_ref.exr", (40, 32), 256);
    assert!(rel.iter().all(|r| r.abs() < 0.02), "channel means differ by {rel:?}");
}
