//! Analytic answers for every shading and photon-mapping variant: the white furnace
//! (closed sphere of albedo ρ emitting Le: L = Le/(1−ρ)), the integrating sphere (a small
//! light at the centre of a diffuse sphere), and albedo 1 with Russian roulette (no
//! absorption: only the bounce limits end paths, and the energy is the truncated series).
//!
//! `tests/path_tracer.rs::white_furnace` and `tests/sppm.rs::white_furnace` cover the
//! furnace for `path` and `sppm` alone; here every variant of `common::extreme` is run.
mod common;
use common::extreme::*;
use common::*;
use photonlab::render::photon_trace::{PassKind, cast_pass};
use photonlab::scene::Scene;

/// Relative error of the image mean against `want`.
fn rel_err(out: &photonlab::run::RunOutcome, want: f64) -> f64 {
    (mean(out) - want).abs() / want
}

/// Tolerance of a photon-mapping image mean at `n` global photons: the estimate's
/// relative noise falls like 1/√n (each pixel's density estimate averages photons whose
/// count grows with n), plus a floor for the faceting of the 320-face sphere and the
/// estimators' bias at the facets' edges (normal filter, kernel support).
fn photon_tolerance(n: u64) -> f64 {
    0.02 + 2.0 / (n as f64).sqrt()
}

/// The white furnace (Pharr et al., pbrt-v4 §13.2 "white furnace"): inside a closed
/// surface of albedo ρ that emits Le everywhere, L = Le + ρL, so L = Le/(1−ρ) at every
/// point and direction, for any shape. `direct` stops after one bounce: Le(1 + ρ).
#[test]
fn white_furnace_every_variant() {
    let (rho, le) = (0.5f32, 1.0f32);
    let want = (le / (1.0 - rho)) as f64;
    let scene = || Scene::build(furnace(rho, le));
    for v in camera_only(4) {
        let out = render_scene(&experiment("unused.obj", 12, 12, &v.stages, &v.extra), scene());
        assert_sane(&out, &v.name);
        let want = if v.is("shade", "direct") { (le * (1.0 + rho)) as f64 } else { want };
        assert!(rel_err(&out, want) < 0.02, "furnace {}: mean {} want {want}", v.name, mean(&out));
    }
    for (n_small, n_large) in [(1_000u64, 16_000u64)] {
        for (small, large) in photon_variants(n_small, 1, 1.0).into_iter().zip(photon_variants(n_large, 1, 1.0)) {
            let a = render_scene(&experiment("unused.obj", 12, 12, &small.stages, &small.extra), scene());
            let b = render_scene(&experiment("unused.obj", 12, 12, &large.stages, &large.extra), scene());
            assert_sane(&a, &small.name);
            assert_sane(&b, &large.name);
            let (ea, eb) = (rel_err(&a, want), rel_err(&b, want));
            eprintln!("furnace {:32} n={n_small}: {:.4}  n={n_large}: {:.4}", small.name, ea, eb);
            assert!(ea < photon_tolerance(n_small), "furnace {} at {n_small} photons: mean {} want {want} (err {ea:.4})", small.name, mean(&a));
            assert!(eb < photon_tolerance(n_large), "furnace {} at {n_large} photons: mean {} want {want} (err {eb:.4})", large.name, mean(&b));
        }
    }
}

/// Fraction of the wall's area (material 0) whose triangles' centroids the camera sees
/// (inside its square perspective frustum), area-weighted.
fn visible_wall_fraction(desc: &photonlab::scene::SceneDesc) -> f64 {
    let c = &desc.camera;
    let photonlab::scene::Projection::Perspective { fov_deg } = c.projection else { panic!("the integrating sphere's camera is perspective") };
    let half = (fov_deg.to_radians() * 0.5).tan() as f64;
    let fwd = (c.look_at - c.position).normalize();
    let right = fwd.cross(c.up).normalize();
    let up = right.cross(fwd);
    let (mut seen, mut all) = (0.0, 0.0);
    for t in desc.triangles.iter().filter(|t| t.material == 0) {
        let a = 0.5 * (t.p[1] - t.p[0]).cross(t.p[2] - t.p[0]).length() as f64;
        let v = (t.p[0] + t.p[1] + t.p[2]) / 3.0 - c.position;
        let z = v.dot(fwd) as f64;
        all += a;
        if z > 0.0 && (v.dot(right) as f64 / z).abs() < half && (v.dot(up) as f64 / z).abs() < half {
            seen += a;
        }
    }
    seen / all
}

/// The integrating sphere (Goebel 1967; `common::extreme::integrating_sphere_radiance`):
/// every variant's image mean against the analytic wall radiance.
///
/// The photon variants' bound is noise-aware: 4σ of the image mean (over ~40 assertions a
/// 4σ bound fails by chance with probability ~10⁻³) plus 0.04 for the faceting of the
/// 320-face sphere and the estimators' bias (normal filter, kernel support, SPPM's
/// shrinking radius, final gathering's 16 rays). σ has two parts:
/// - **direct light**, 1 − ρ' of the answer (ρ' = ρ(1−f), the power re-reflected per
///   bounce), estimated by shadow rays to the light sphere sampled by area: a sample's
///   weight is ∝ max(0, cos θ_l) with cos θ_l uniform on [−1, 1], whose coefficient of
///   variation is √(5/12)/(1/2) ≈ 1.29; so σ_d = (1 − ρ')·1.29/√(pixels · spp · shadow rays);
/// - **photons**, the indirect ρ' of the answer: with n emitted photons each lands on the
///   visible part of the wall ρ'/(1−ρ') · `view` times on average (`view` = the visible
///   area fraction), so σ_p = ρ' / √(n · view · ρ'/(1−ρ')) (Poisson counts; a pixel's k
///   nearest photons reach beyond the view, so this overstates σ_p).
///
/// Before this bound the test used 0.04 + 2/√n on a 12 × 12 image at 1 sample per pixel,
/// which left out σ_d (~0.04 there: the image mean moved ±4% with the shadow rays' noise
/// realisation, the same at every photon count) and `view` (2% of the wall at the old 60°
/// view): it passed or failed on the noise realisation, e.g. when the light list's order
/// changed.
#[test]
fn integrating_sphere_every_variant() {
    let (rho, le) = (0.5f32, 200.0f32);
    let mut desc = integrating_sphere(rho, le, 0.05);
    // A wide view sees 10% of the wall instead of 2% at 60°, so 5x more photons count.
    desc.camera.projection = photonlab::scene::Projection::Perspective { fov_deg: 120.0 };
    let f = 0.05f64 * 0.05; // the light's form factor from the wall, (r/R)²
    let want = integrating_sphere_radiance(&desc, rho, le, f);
    // The direct-only answer: the first bounce, ρE₀/π (facets make the first-hit
    // irradiance vary by a few per cent across the wall).
    let want_direct = want * (1.0 - rho as f64 * (1.0 - f));
    for v in camera_only(16) {
        let out = render_scene(&experiment("unused.obj", 12, 12, &v.stages, &v.extra), Scene::build(desc.clone()));
        assert_sane(&out, &v.name);
        let want = if v.is("shade", "direct") { want_direct } else { want };
        eprintln!("integrating sphere {:32}: {:.4} want {want:.4}", v.name, mean(&out));
        assert!(rel_err(&out, want) < 0.04, "integrating sphere {}: mean {} want {want}", v.name, mean(&out));
    }
    let view = visible_wall_fraction(&desc);
    assert!((0.05..0.2).contains(&view), "visible wall fraction {view}");
    // `photon_variants` traces 2 shadow rays per camera sample.
    let (side, spp, shadow_rays) = (24u32, 8u32, 2u32);
    let r = rho as f64 * (1.0 - f);
    let sigma_d = (1.0 - r) * (5.0f64 / 12.0).sqrt() / 0.5 / ((side * side * spp * shadow_rays) as f64).sqrt();
    let bound = |n: u64| {
        let sigma_p = r / (n as f64 * view * r / (1.0 - r)).sqrt();
        0.04 + 4.0 * sigma_d.hypot(sigma_p)
    };
    let (n_small, n_large) = (4_000u64, 64_000u64);
    eprintln!("visible wall {view:.3}, σ_d {sigma_d:.4}: bound {:.4} at {n_small} photons, {:.4} at {n_large}", bound(n_small), bound(n_large));
    for (small, large) in photon_variants(n_small, spp, 1.0).into_iter().zip(photon_variants(n_large, spp, 1.0)) {
        let a = render_scene(&experiment("unused.obj", side, side, &small.stages, &small.extra), Scene::build(desc.clone()));
        let b = render_scene(&experiment("unused.obj", side, side, &large.stages, &large.extra), Scene::build(desc.clone()));
        assert_sane(&a, &small.name);
        assert_sane(&b, &large.name);
        let (ea, eb) = (mean(&a) / want - 1.0, mean(&b) / want - 1.0);
        eprintln!("integrating sphere {:32} n={n_small}: {ea:+.4}  n={n_large}: {eb:+.4}", small.name);
        assert!(ea.abs() < bound(n_small), "integrating sphere {} at {n_small}: mean {} want {want} (err {ea:+.4})", small.name, mean(&a));
        assert!(eb.abs() < bound(n_large), "integrating sphere {} at {n_large}: mean {} want {want} (err {eb:+.4})", large.name, mean(&b));
    }
}

/// Albedo 1, no absorption anywhere: Russian roulette on reflectance never kills a
/// photon (survival probability ρ = 1), so only `max_bounces` ends a path. Every emitted
/// photon is stored exactly `max_bounces + 1` times (closed box: no photon escapes), each
/// time with the full power Φ/n: the stored power is Φ·(B + 1) exactly.
#[test]
fn albedo_one_photons_terminate_with_the_truncated_energy() {
    let scene = Scene::build(closed_box(1.0, 2.0));
    let phi = scene.lights.total_power.x as f64;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap_or_else(|e| panic!("{e}"));
    for bounces in [0u32, 3, 24] {
        let n = 20_000u64;
        let (landings, c) = pool.install(|| cast_pass(&scene, 5, 0, n, PassKind::Global { store_direct: true }, bounces));
        assert_eq!(landings.len() as u64, n * (bounces as u64 + 1), "B = {bounces}: every photon lands B + 1 times");
        assert_eq!(c.secondary_rays, n * (bounces as u64 + 1), "B = {bounces}: one ray per bounce, no more");
        let total: f64 = landings.iter().map(|l| l.power.x as f64).sum();
        let want = phi * (bounces as f64 + 1.0);
        assert!((total - want).abs() < 1e-4 * want, "B = {bounces}: stored {total} want Φ(B+1) = {want}");
    }
}

/// The albedo-1 furnace (ρ = 1, Le everywhere): the true answer diverges, so the bounce
/// limit sets it. The path tracer with `max_depth` D adds Le at the first hit and Le for
/// each of D further bounces, the last one only through its light-sampling MIS share:
/// D·Le ≤ L ≤ (D+1)·Le. Photon mapping (`photon_direct_vis`) adds Le, the shadow-ray
/// bounce ρLe and the global map's photons of bounces 1..=B: L = Le·(B + 2).
#[test]
fn albedo_one_furnace_is_bounded_by_the_depth_limits() {
    let le = 0.5f32;
    for depth in [4u32, 12] {
        let exp = experiment("unused.obj", 8, 8, &format!("shade: path(spp: 4, max_depth: {depth}, rr_depth: 1)"), "");
        let out = render_scene(&exp, Scene::build(furnace(1.0, le)));
        assert_sane(&out, "albedo-1 path");
        let m = mean(&out);
        let (lo, hi) = (depth as f64 * le as f64, (depth + 1) as f64 * le as f64);
        assert!(m >= lo * 0.99 && m <= hi * 1.01, "max_depth {depth}: mean {m} outside [{lo}, {hi}]");
        // Paths end at the depth limit, never later.
        assert!(counter(&out, "secondary_rays") <= counter(&out, "camera_rays") * depth as u64, "max_depth {depth}: {:?}", out.report.counters);
    }
    for bounces in [2u32, 6] {
        let stages = format!("photons: standard(count: 8000, caustic_count: 0, max_bounces: {bounces}), shade: photon_direct_vis(spp: 1, shadow_samples: 4)");
        let out = render_scene(&experiment("unused.obj", 12, 12, &stages, ""), Scene::build(furnace(1.0, le)));
        assert_sane(&out, "albedo-1 photon_direct_vis");
        let want = (bounces + 2) as f64 * le as f64;
        assert!(rel_err(&out, want) < photon_tolerance(8000), "max_bounces {bounces}: mean {} want Le(B+2) = {want}", mean(&out));
    }
}
