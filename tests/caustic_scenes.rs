//! The shipped glass, metal and environment-lit scenes against Mitsuba 3 references
//! rendered from their exported XML (`refs/*_mitsuba_ref.exr`; command, spp and noise in
//! each `_meta.json`; `scripts/mitsuba_reference/export_reference.py`). The path tracer,
//! where it can sample the scene's light paths, is unbiased: channel means within 2 % and
//! per-pixel relMSE within its own noise plus the reference's. SPPM is consistent, not
//! unbiased (its shrinking radius blurs the caustics a little at any finite pass count,
//! and at 64 x 64 that bias outweighs its noise after a few hundred passes): channel
//! means within 2 %, and a per-pixel relMSE that falls at every 4x step of the passes.
use std::path::PathBuf;

use photonlab::experiment::Experiment;
use photonlab::film::Film;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Renders `scene` at 64 x 64 with `shade` and two seeds, and compares their average with
/// the reference: (channel-mean differences, relMSE, noise floor = the average's own
/// noise, estimated from the two halves, plus the reference's) and the run's notes.
fn against_mitsuba(scene: &str, shade: &str) -> ([f64; 3], f64, f64, Vec<String>) {
    against_mitsuba_with(scene, shade, "")
}

/// [`against_mitsuba`] with other stages (`stages`, RON fields ending in a comma).
fn against_mitsuba_with(scene: &str, shade: &str, stages: &str) -> ([f64; 3], f64, f64, Vec<String>) {
    let path = repo().join("scenes").join(format!("{scene}.ron"));
    let reference = repo().join("refs").join(format!("{scene}_mitsuba_ref.exr"));
    let render = |seed: u64| {
        let text =
            format!("(scene: {:?}, resolution: (64, 64), seed: {seed}, output: (trace: false), stages: ({stages} shade: {shade}))", path.display().to_string());
        let exp = Experiment::from_str(&text, &path).unwrap_or_else(|e| panic!("{e:#}"));
        let (built, _) = photonlab::run::load_scene(&exp).unwrap_or_else(|e| panic!("{e:#}"));
        photonlab::run::execute(&exp, built, 0.0, &Default::default()).unwrap_or_else(|e| panic!("{e:#}"))
    };
    let (a, b) = (render(3), render(4));
    let notes = a.report.notes.clone();
    let (a, b) = (a.film, b.film);
    let avg = Film { width: a.width, height: a.height, pixels: a.pixels.iter().zip(&b.pixels).map(|(x, y)| (*x + *y) * 0.5).collect() };
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(reference.with_file_name(format!("{scene}_mitsuba_ref_meta.json"))).unwrap()).unwrap();
    let ref_noise = meta["est_ref_relmse"].as_f64().expect("the reference's meta gives its noise");
    let reference = photonlab::film::read_exr(&reference).unwrap();
    // relMSE(a, b) = 2σ² for independent a, b; the average has σ²/2 = relMSE(a, b)/4.
    let own_noise = photonlab::metrics::compare(&a, &b).unwrap().relmse / 4.0;
    let err = photonlab::metrics::compare(&avg, &reference).unwrap();
    let (m, r) = (avg.mean(), reference.mean());
    let rel = [0, 1, 2].map(|c| (m[c] as f64 - r[c] as f64) / r[c] as f64);
    eprintln!("{scene} {shade}: means {m:?} vs Mitsuba {r:?} ({rel:?}); relMSE {:.5} (own noise {own_noise:.5}, reference {ref_noise:.5})", err.relmse);
    (rel, err.relmse, own_noise + ref_noise, notes)
}

fn assert_matches(scene: &str, shade: &str) {
    let (rel, relmse, floor, _) = against_mitsuba(scene, shade);
    assert!(rel.iter().all(|r| r.abs() < 0.02), "{scene} {shade}: channel means differ from Mitsuba's by {rel:?}");
    // 1.5x: the noise floor is itself estimated from one pair of renders.
    assert!(relmse <= 1.5 * floor, "{scene} {shade}: relMSE {relmse} above the noise floor {floor}");
}

/// SPPM at 64, 256 and 1024 passes of 8000 photons: the means of the last within 2 % of
/// Mitsuba's, the relMSE falling at each step.
fn assert_sppm_converges(scene: &str) {
    let mut last = f64::INFINITY;
    for passes in [64, 256, 1024] {
        let (rel, relmse, _, _) = against_mitsuba(scene, &format!("sppm(passes: {passes}, photons_per_pass: 8000)"));
        assert!(relmse < last, "{scene}: SPPM at {passes} passes has relMSE {relmse}, not below {last}");
        last = relmse;
        if passes == 1024 {
            assert!(rel.iter().all(|r| r.abs() < 0.02), "{scene}: SPPM's channel means differ from Mitsuba's by {rel:?}");
        }
    }
}

/// Jensen's scene: the glass sphere's caustic on the floor of a Cornell box.
#[test]
fn glass_cornell_box_matches_mitsuba() {
    assert_sppm_converges("cornell_glass");
    assert_matches("cornell_glass", "path(spp: 256)");
}

/// The seed's ring as rough (GGX) gold: its glossy caustic.
#[test]
fn rough_gold_ring_matches_mitsuba() {
    assert_sppm_converges("metal_ring");
    assert_matches("metal_ring", "path(spp: 256)");
}

/// A constant sky and an image sky (importance-sampled lat-long map).
#[test]
fn environment_lit_scenes_match_mitsuba() {
    assert_sppm_converges("environment_constant");
    assert_matches("environment_constant", "path(spp: 64)");
    assert_sppm_converges("environment_map");
    assert_matches("environment_map", "path(spp: 128)");
}

/// A caustic seen only through a pane (L S D S E).
#[test]
fn caustic_seen_through_glass_matches_mitsuba() {
    assert_sppm_converges("sds");
}

/// A point light focused by a glass ball: only photons (and Mitsuba's light tracer) can
/// render the caustic; the path tracer says in its report that it cannot.
#[test]
fn point_light_through_a_lens_matches_mitsubas_light_tracer() {
    assert_sppm_converges("point_lens");
    let (rel, _, _, notes) = against_mitsuba("point_lens", "path(spp: 16)");
    assert!(
        notes.iter().any(|n| n.contains("cannot sample") && n.contains("point, spot and directional")),
        "the path tracer must report the caustic it misses: {notes:?}"
    );
    assert!(rel.iter().all(|r| *r < -0.02), "without the caustic the path-traced image is darker than Mitsuba's: {rel:?}");
}

/// Photon mapping with final gather converges to the reference as photons grow: the
/// relMSE falls at each 10x step of the photon count (global and caustic maps).
#[test]
fn final_gather_converges_to_mitsuba_as_photons_grow() {
    let mut last = f64::INFINITY;
    for n in [5_000u64, 50_000, 500_000] {
        let (_, relmse, _, _) =
            against_mitsuba_with("cornell_glass", "final_gather(spp: 4, gather_rays: 16)", &format!("photons: standard(count: {n}, caustic_count: {n}),"));
        assert!(relmse < last, "{n} photons: relMSE {relmse} did not fall below {last}");
        last = relmse;
    }
}
