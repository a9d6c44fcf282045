//! Scene scale: the seed's Cornell box (diffuse sphere) scaled by 1e-4 and 1e4 renders
//! the same image as at unit scale, for every variant.
//!
//! What is invariant: scaling every length by s (geometry and camera) and keeping every
//! emitted **radiance** Le leaves every radiance in the scene unchanged. A light's power
//! Φ = π·A·Le grows like s² with its area A, the surfaces it lights grow by s² too, so
//! irradiance E = Φ/A and the reflected radiance ρE/π stay. Photon powers grow by s², the
//! density estimate divides by a gather area that grows by s²: the same estimate. Gather
//! radii set to 0 (automatic) follow the photon density; the caches' fixed radii are given
//! scaled by s. With the same seed every random number is the same at every scale, so the
//! images differ only by float rounding (and whatever acne, leaks or lost photons a
//! scale-dependent epsilon would cause — which is what this looks for).
mod common;
use common::extreme::*;
use common::*;
use photonlab::scene::Scene;

fn cornell() -> photonlab::scene::SceneDesc {
    photonlab::scene::load_scene(&repo().join("scenes/cornell_box_diffuse_sphere.obj")).unwrap_or_else(|e| panic!("{e:#}"))
}

/// Relative tolerance of the image mean: identical random streams at every scale, so only
/// rounding-level differences are expected; 1 % leaves room for paths that take another
/// branch when a coordinate rounds differently (a Russian-roulette draw near threshold).
const MEAN_TOL: f64 = 0.01;

#[test]
fn scaled_cornell_box_matches_unit_scale() {
    let photons = 4000u64;
    let unit: Vec<_> = all_variants(photons, 2, 1.0)
        .into_iter()
        .map(|v| {
            let out = render_scene(&experiment("unused.obj", 16, 16, &v.stages, &v.extra), Scene::build(cornell()));
            assert_sane(&out, &v.name);
            (v.name, out)
        })
        .collect();
    for s in [1e-4f32, 1e4] {
        for ((name, unit), scaled_v) in unit.iter().zip(all_variants(photons, 2, s)) {
            let big = render_scene(&experiment("unused.obj", 16, 16, &scaled_v.stages, &scaled_v.extra), Scene::build(scaled(cornell(), s)));
            let what = format!("{name} at scale {s:e}");
            assert_sane(&big, &what);
            let (a, b) = (mean(unit), mean(&big));
            eprintln!("{what:48}: mean {b:.5} vs unit {a:.5} ({:+.3} %)", (b - a) / a * 100.0);
            assert!((b - a).abs() <= MEAN_TOL * a, "{what}: image mean {b} vs {a} at unit scale");
            // Per pixel: acne (dark speckles) or leaks (light through a corner) change
            // single pixels; allow 5 % of the unit pixel plus 0.05 absolute. Not for sppm:
            // its 4 passes of 1000 photons stream into per-pixel sums, and one photon
            // whose Russian-roulette draw rounds the other way moves a pixel by tens of
            // per cent (measured 0.14 at 1e-4, 0.52 at 1e4), while its mean stays within
            // 0.12 %.
            let diffs: Vec<f32> =
                unit.film.pixels.iter().zip(&big.film.pixels).map(|(p, q)| (*p - *q).abs().max_element() / (p.max_element() + 0.05)).collect();
            let worst = diffs.iter().copied().fold(0.0f32, f32::max);
            let over = diffs.iter().filter(|&&d| d > 0.05).count();
            eprintln!("{what:48}: worst pixel rel. difference {worst:.4}, {over} pixel(s) over 5 %");
            // Estimators with a discrete choice flip on rounding at another scale: which
            // radiance photon is nearest (a Voronoi boundary; measured 0.19 on one pixel
            // of `radiance_photons` at 1e-4), whether a ray through a shared edge crosses
            // one triangle or two for antiphotons (0.069 on 3 pixels: a flipped photon
            // is in the k nearest of every pixel around it), a Russian-roulette draw. A
            // flip moves a few neighbouring pixels; acne speckles the image and a leak
            // lights a whole corner edge (16+ pixels here). So: at most 12 of the 256
            // pixels (5 %) over 5 %, none over 50 %.
            // Radiance photons, the most flip-prone (a gather ray reads one nearest entry),
            // get 10 %: long photon paths diverge with rounding at another scale (a
            // photon's 6th bounce lands 1e-4 away, a 7th differs; 16,932 vs 16,933 stored
            // at 1e4), so a few entries differ and the Voronoi cells around them change
            // (measured 13 pixels at 1e-4, 21 at 1e4 for `photon_direct_vis`, worst 0.26).
            // Until entries were chosen per photon (`radiance_photons::chosen`), one such
            // photon shifted every later choice: 99 pixels at 1e4, worst 0.44.
            let max_over = if name.contains("radiance_photons") { 26 } else { 12 };
            if name != "sppm" {
                assert!(over <= max_over && worst <= 0.5, "{what}: {over} pixels differ by over 5 % from unit scale, worst {worst} (acne or a leak)");
            }
            // No lost photons: the same number stored at every scale.
            for c in ["photons_stored_global", "photons_stored_caustic", "sppm_photon_landings"] {
                let (n1, n2) = (counter(unit, c) as f64, counter(&big, c) as f64);
                assert!((n1 - n2).abs() <= 0.01 * n1.max(1.0), "{what}: {c} {n2} vs {n1} at unit scale");
            }
        }
    }
}
