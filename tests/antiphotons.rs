//! Antiphotons (visibility-free casting): exact cancellation behind occluders, and the
//! same image as standard casting in expectation.
mod common;
use common::*;
use glam::Vec3;
use photonlab::metrics::compare;
use photonlab::render::antiphoton_trace::cast_antiphoton_pass;
use photonlab::render::photon_trace::{PassKind, cast_pass};
use photonlab::scene::Scene;

/// Behind an opaque occluder every photon is matched by an antiphoton at the same place:
/// the net power stored there is zero, and elsewhere it equals standard casting's.
#[test]
fn antiphotons_cancel_exactly_behind_occluders() {
    let scene = Scene::build(photonlab::scene::load_scene(&repo().join("scenes/cornell_box_diffuse_sphere.obj")).unwrap());
    let (deposits, _) = cast_antiphoton_pass(&scene, 5, 20_000, true, 0);
    let anti: Vec<_> = deposits.iter().filter(|d| d.0.power.min_element() < 0.0).collect();
    assert!(anti.iter().all(|d| d.1), "antiphotons lie behind first hits");
    assert!(!anti.is_empty(), "the sphere occludes part of the box: there must be antiphotons");
    for a in &anti {
        let partner = deposits.iter().filter(|d| d.0.power.min_element() > 0.0 && d.0.position == a.0.position && d.0.direction == a.0.direction).count();
        assert!(partner >= 1, "an antiphoton without its photon at {:?}", a.0.position);
    }
    // Net power per surface point: group by exact position.
    let mut net = std::collections::HashMap::new();
    for (l, _) in &deposits {
        *net.entry(l.position.to_array().map(f32::to_bits)).or_insert(glam::DVec3::ZERO) += l.power.as_dvec3();
    }
    let occluded: Vec<_> = anti.iter().map(|a| net[&a.0.position.to_array().map(f32::to_bits)]).collect();
    assert!(occluded.iter().all(|p| p.abs().max_element() < 1e-9), "net power behind the occluder is not zero");
    // Total net direct power equals standard casting's direct power for the same light rays.
    let (std_land, _) = cast_pass(&scene, 5, 0, 20_000, PassKind::Global { store_direct: true }, 0);
    let total_anti: glam::DVec3 = deposits.iter().map(|d| d.0.power.as_dvec3()).sum();
    let total_std: glam::DVec3 = std_land.iter().map(|l| l.power.as_dvec3()).sum();
    assert!((total_anti - total_std).abs().max_element() < 1e-6 * total_std.max_element(), "{total_anti} vs {total_std}");
}

/// In expectation, antiphoton casting gives the same image as standard casting, and it
/// converges toward the reference as photons grow: on both Cornell boxes and the ring
/// (docs/antiphotons.md). The equality is checked on the part the two castings differ in, the photon
/// (global) term alone (direct light comes from the same shadow rays in both), against a
/// bound from the seed-to-seed spread of each casting's mean. `compare` box-downsamples
/// the references (500x500 Cornell boxes, the ring's 128x128 Mitsuba render) to 32x32.
#[test]
fn antiphoton_images_match_standard_casting() {
    const SEEDS: u64 = 4;
    // The ring's open scene keeps few photons in view (its global term is ~1/20 of the
    // Cornell boxes'): ten times the photons for the same relative noise.
    for (scene, reference_name, n_eq) in [
        ("cornell_box_diffuse_sphere.obj", "cornell_box_diffuse_sphere", 20_000u64),
        ("cornell_box_reflective_sphere.obj", "cornell_box_reflective_sphere", 20_000),
        ("reflective_ring.obj", "reflective_ring_mitsuba", 200_000),
    ] {
        let run = |casting: &str, n: u64, terms: &str, seed: u64| {
            let s = format!("photons: {casting}(count: {n}, caustic_count: 0), shade: photon_direct_vis(spp: 4, shadow_samples: 4, terms: {terms})");
            let mut e = experiment(&seed_scene(scene), 32, 32, &s, "");
            e.seed = seed;
            render(&e)
        };
        // Mean and standard error of the image mean (per channel) over seeds.
        let stats = |casting: &str| {
            let means: Vec<Vec3> = (1..=SEEDS).map(|seed| run(casting, n_eq, "global", seed).film.mean()).collect();
            let m = means.iter().copied().sum::<Vec3>() / SEEDS as f32;
            let var = means.iter().map(|x| (*x - m) * (*x - m)).sum::<Vec3>() / (SEEDS - 1) as f32;
            (m, (var / SEEDS as f32).powf(0.5))
        };
        let ((ma, sa), (ms, ss)) = (stats("antiphoton"), stats("standard"));
        for c in 0..3 {
            // 4σ of the difference of two independent means, and never below 0.5 % of the
            // mean (four seeds estimate σ only roughly).
            let bound = (4.0 * (sa[c] * sa[c] + ss[c] * ss[c]).sqrt()).max(0.005 * ms[c]);
            assert!((ma[c] - ms[c]).abs() <= bound, "{scene}: global term, channel {c}: antiphoton {} vs standard {} (bound {bound})", ma[c], ms[c]);
            assert!(bound < 0.1 * ms[c], "{scene}: the check is too loose to mean anything ({bound} vs {})", ms[c]);
        }
        eprintln!("{scene}: global-term mean antiphoton {ma} ± {sa}, standard {ms} ± {ss}");
        // The whole image converges toward the reference with antiphotons too.
        let reference = reference(reference_name);
        let errs: Vec<f64> = [20_000u64, 200_000].iter().map(|&n| compare(&run("antiphoton", n, "all", 1).film, &reference).unwrap().relmse).collect();
        assert!(run("antiphoton", 20_000, "all", 1).report.counters["antiphotons_stored"] > 0, "{scene}");
        assert!(errs[1] < errs[0], "{scene}: antiphoton error did not fall with photons: {errs:?}");
    }
}
