//! Projection maps (caustic photons emitted toward the specular objects only) change how
//! many caustic photons are wasted, not what the caustic map estimates: on the seed's
//! scenes the caustic map's total power per channel matches cosine emission within Monte
//! Carlo error, from far more stored photons per emitted one.
mod common;
use common::*;
use glam::DVec3;
use photonlab::render::photon_trace::{Landing, PassKind, cast_pass};
use photonlab::scene::Scene;

/// Passes that each emit n / groups photons with their own seed.
const GROUPS: u64 = 32;

/// Total caustic-map power of `n` photons cast in [`GROUPS`] independent passes, its
/// standard error from the spread of the passes, and the landings per emitted photon.
fn total_and_sigma(scene: &Scene, kind: PassKind, n: u64, seed: u64) -> (DVec3, DVec3, f64) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let mut stored = 0usize;
    let sums: Vec<DVec3> = (0..GROUPS)
        .map(|g| {
            let (l, _) = pool.install(|| cast_pass(scene, seed * 1000 + g, 1, n / GROUPS, kind, 16));
            stored += l.len();
            // Each pass's powers are for n / GROUPS photons: scale to the whole n.
            l.iter().map(|l: &Landing| l.power.as_dvec3()).sum::<DVec3>() / GROUPS as f64
        })
        .collect();
    let total: DVec3 = sums.iter().copied().sum();
    let mean = total / GROUPS as f64;
    let var = sums.iter().map(|s| (*s - mean) * (*s - mean)).sum::<DVec3>() / (GROUPS as f64 - 1.0);
    (total, (var * GROUPS as f64).map(f64::sqrt), stored as f64 / n as f64)
}

#[test]
fn projected_caustic_map_has_the_same_power_from_more_photons() {
    for (file, n_cos, n_proj) in [("scenes/reflective_ring.obj", 400_000u64, 100_000u64), ("scenes/cornell_box_reflective_sphere.obj", 200_000, 50_000)] {
        let scene = Scene::build(photonlab::scene::load_scene(&repo().join(file)).unwrap());
        let (tc, sc, cos_rate) = total_and_sigma(&scene, PassKind::Caustic, n_cos, 5);
        let (tp, sp, proj_rate) = total_and_sigma(&scene, PassKind::CausticProjected, n_proj, 6);
        let gain = proj_rate / cos_rate;
        eprintln!("{file}: caustic photons stored per emitted {cos_rate:.4} → {proj_rate:.4} ({gain:.1}x); power {tc:.4} ± {sc:.4} vs {tp:.4} ± {sp:.4}");
        assert!(gain > 3.0, "{file}: projection stores {gain:.2}x the caustic photons per emitted one");
        for c in 0..3 {
            let sigma = (sc[c] * sc[c] + sp[c] * sp[c]).sqrt();
            assert!((tc[c] - tp[c]).abs() < 4.0 * sigma + 1e-9, "{file} channel {c}: cosine {} vs projected {} (σ {sigma})", tc[c], tp[c]);
            assert!(sigma < 0.1 * tc[c], "{file} channel {c}: too noisy to compare (σ {sigma} of {})", tc[c]);
        }
    }
}
