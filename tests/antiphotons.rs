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
/// (issue #6). `compare` box-downsamples the 500x500 references to 32x32.
#[test]
fn antiphoton_images_match_standard_casting() {
    // The ring's open scene stores ~5x fewer photons per light ray: a wider tolerance.
    for (scene, reference_name, tol) in [
        ("cornell_box_diffuse_sphere.obj", "cornell_box_diffuse_sphere", 0.02),
        ("cornell_box_reflective_sphere.obj", "cornell_box_reflective_sphere", 0.02),
        ("reflective_ring.obj", "reflective_ring", 0.04),
    ] {
        let reference = reference(reference_name);
        let mut errs = Vec::new();
        for n in [20_000u64, 200_000] {
            let render_with = |v: &str| {
                let s = format!("photons: {v}(count: {n}, caustic_count: 0), shade: photon_direct_vis(spp: 8, shadow_samples: 4)");
                render(&experiment(&seed_scene(scene), 32, 32, &s, ""))
            };
            let (a, s) = (render_with("antiphoton"), render_with("standard"));
            let (ma, ms): (Vec3, Vec3) = (a.film.mean(), s.film.mean());
            assert!(((ma - ms) / ms).abs().max_element() < tol, "{scene}, {n} photons: antiphoton mean {ma} vs standard {ms}");
            assert!(a.report.counters["antiphotons_stored"] > 0, "{scene}");
            errs.push(compare(&a.film, &reference).unwrap().relmse);
        }
        assert!(errs[1] < errs[0], "{scene}: antiphoton error did not fall with photons: {errs:?}");
    }
}
