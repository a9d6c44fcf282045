//! photonlab's path tracer against references Mitsuba 3 rendered from the same XML files
//! (`refs/*_mitsuba_ref.exr`, made by `photonlab reference SCENE.xml --mitsuba`; the
//! command and its figures are in each `_meta.json`): the shipped scenes with their glass,
//! mirror, rough gold and environment light, and their diffuse-only versions (their `-D`
//! parameters turn the glass, mirror and metal diffuse). Every channel mean within 2 %,
//! and the per-pixel relMSE within the two renders' own noise.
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

/// photonlab's path tracer at (w, h) and `spp` against a Mitsuba reference, as channel
/// mean differences and (relMSE against the reference, photonlab's own noise estimate).
fn path_traced_with_noise(scene: &str, defines: &[(&str, &str)], reference: &str, (w, h): (u32, u32), spp: u32) -> ([f64; 3], f64, f64) {
    let path = repo().join(scene);
    let render = |seed: u64, spp: u32| {
        let mut exp = Experiment::from_str(
            &format!("(scene: {:?}, resolution: ({w}, {h}), seed: {seed}, stages: (shade: path(spp: {spp})))", path.display().to_string()),
            &path,
        )
        .unwrap();
        exp.scene_defines = defines.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect::<BTreeMap<_, _>>();
        let (scene, _) = photonlab::run::load_scene(&exp).unwrap_or_else(|e| panic!("{e:#}"));
        photonlab::run::execute(&exp, scene, 0.0, &Default::default()).unwrap().film
    };
    let (a, b) = (render(3, spp / 2), render(4, spp / 2));
    let avg = photonlab::film::Film { width: a.width, height: a.height, pixels: a.pixels.iter().zip(&b.pixels).map(|(x, y)| (*x + *y) * 0.5).collect() };
    let meta: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(repo().join(reference.replace(".exr", "_meta.json"))).unwrap()).unwrap();
    let reference = photonlab::film::read_exr(&repo().join(reference)).unwrap();
    let ref_noise = meta["est_ref_relmse"].as_f64().unwrap();
    let own_noise = photonlab::metrics::compare(&a, &b).unwrap().relmse / 4.0;
    let err = photonlab::metrics::compare(&avg, &reference).unwrap();
    let (m, r) = (avg.mean(), reference.mean());
    let rel = [0, 1, 2].map(|c| (m[c] as f64 - r[c] as f64) / r[c] as f64);
    eprintln!("{scene}: means {m:?} vs {r:?} ({rel:?}); relMSE {} (own noise {own_noise}, reference {ref_noise})", err.relmse);
    (rel, err.relmse, own_noise + ref_noise)
}

/// The Cornell box with its glass and mirror spheres (L S+ D caustics under the glass
/// sphere; the path tracer samples them from the small area light). Reference:
/// refs/cbox_mitsuba_ref.exr, 128 x 128, 16384 spp (compared at 64 x 64).
#[test]
fn glass_and_mirror_cornell_box_matches_mitsuba() {
    let (rel, relmse, floor) = path_traced_with_noise("scenes/cbox/cbox.xml", &[], "refs/cbox_mitsuba_ref.exr", (64, 64), 1024);
    assert!(rel.iter().all(|r| r.abs() < 0.02), "channel means differ by {rel:?}");
    assert!(relmse <= 1.5 * floor, "relMSE {relmse} above the noise floor {floor}");
}

/// The rough (GGX, alpha 0.2) gold knot from a binary PLY. Reference:
/// refs/ply_metal_mitsuba_ref.exr, 160 x 128, 8192 spp (compared at 80 x 64).
#[test]
fn rough_gold_knot_matches_mitsuba() {
    let (rel, relmse, floor) = path_traced_with_noise("scenes/ply_metal/ply_metal.xml", &[], "refs/ply_metal_mitsuba_ref.exr", (80, 64), 512);
    assert!(rel.iter().all(|r| r.abs() < 0.02), "channel means differ by {rel:?}");
    // photonlab shades with the triangles' geometric normals, Mitsuba with the PLY's
    // interpolated vertex normals: the knot's 4,608 facets show in the glossy highlights
    // as per-pixel differences (measured relMSE 1.8x the noise floor at 512 spp), not in
    // the means.
    assert!(relmse <= 2.5 * floor, "relMSE {relmse} above 2.5x the noise floor {floor}");
}

/// Textures under the rotated lat-long sky (the envmap's uv convention, its scale and
/// to_world, bilinear / nearest / mirror / to_uv lookups). Reference:
/// refs/sky_textures_mitsuba_ref.exr, 192 x 128, 8192 spp (compared at 96 x 64).
#[test]
fn textures_under_the_sky_match_mitsuba() {
    let (rel, relmse, floor) = path_traced_with_noise("scenes/sky_textures/sky_textures.xml", &[], "refs/sky_textures_mitsuba_ref.exr", (96, 64), 256);
    assert!(rel.iter().all(|r| r.abs() < 0.02), "channel means differ by {rel:?}");
    assert!(relmse <= 1.5 * floor, "relMSE {relmse} above the noise floor {floor}");
}

/// One-sided diffuse (Mitsuba's `diffuse` without `twosided`): a panel seen and lit
/// from behind (a point light on the camera's side) is black; wrapped in `twosided` it
/// is not.
#[test]
fn one_sided_diffuse_is_black_from_behind() {
    let dir = std::env::temp_dir().join(format!("photonlab-onesided-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mean = |bsdf: &str| {
        let xml = format!(
            r#"<scene version="3.0.0">
  <sensor type="perspective"><float name="fov" value="30"/>
    <transform name="to_world"><lookat origin="0, 0, -3" target="0, 0, 0" up="0, 1, 0"/></transform>
    <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/><rfilter type="box"/></film></sensor>
  <shape type="rectangle">{bsdf}</shape>
  <emitter type="point"><point name="position" x="0" y="0" z="-2"/><rgb name="intensity" value="10"/></emitter>
</scene>"#
        );
        let path = dir.join("s.xml");
        std::fs::write(&path, xml).unwrap();
        let exp =
            Experiment::from_str(&format!("(scene: {:?}, resolution: (8, 8), stages: (shade: path(spp: 4)))", path.display().to_string()), &path).unwrap();
        let (scene, _) = photonlab::run::load_scene(&exp).unwrap();
        photonlab::run::execute(&exp, scene, 0.0, &Default::default()).unwrap().film.mean()
    };
    // The camera at z = -3 sees the rectangle's back (its normal is +z).
    let one = mean(r#"<bsdf type="diffuse"><rgb name="reflectance" value="0.8"/></bsdf>"#);
    let two = mean(r#"<bsdf type="twosided"><bsdf type="diffuse"><rgb name="reflectance" value="0.8"/></bsdf></bsdf>"#);
    assert_eq!(one, glam::Vec3::ZERO, "a one-sided diffuse seen from behind must be black");
    assert!(two.min_element() > 0.0, "the twosided one is lit: {two:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The default photon-mapping stages (no `stages` given) on the glass-and-mirror Cornell
/// box converge toward Mitsuba's image as photons grow 10x per step.
#[test]
fn default_photon_mapping_converges_toward_mitsuba_on_the_xml_cornell_box() {
    let path = repo().join("scenes/cbox/cbox.xml");
    let reference = photonlab::film::read_exr(&repo().join("refs/cbox_mitsuba_ref.exr")).unwrap();
    let mut last = f64::INFINITY;
    for n in [5_000u64, 50_000, 500_000] {
        let text = format!(
            "(scene: {:?}, resolution: (32, 32), seed: 3, output: (trace: false), stages: (photons: standard(count: {n}, caustic_count: {n})))",
            path.display().to_string()
        );
        let exp = Experiment::from_str(&text, &path).unwrap();
        let (scene, _) = photonlab::run::load_scene(&exp).unwrap_or_else(|e| panic!("{e:#}"));
        let film = photonlab::run::execute(&exp, scene, 0.0, &Default::default()).unwrap().film;
        let relmse = photonlab::metrics::compare(&film, &reference).unwrap().relmse;
        eprintln!("cbox.xml, default stages, {n} photons: relMSE {relmse}");
        assert!(relmse < last, "{n} photons: relMSE {relmse} did not fall below {last}");
        last = relmse;
    }
}
