//! Lights at their extremes: a light touching the surface it lights (the 1/r² singularity
//! of the light-sampling estimator), and a tiny light of huge radiance against a large dim
//! light of the same power.
//!
//! The bound used throughout: with every emitted radiance ≤ Le_max and every albedo
//! ≤ ρ_max < 1, the rendering equation L = Le + T·L has ‖T‖∞ ≤ ρ_max, so every radiance
//! in the scene is ≤ Le_max/(1 − ρ_max) (Neumann series; Arvo 1995, "Analytic methods
//! for simulated light transport", ch. 3). Light touching a surface changes nothing about
//! that bound: irradiance from an area light is ≤ π·Le however close it is. Estimates are
//! noisy, so pixels get a stated multiple of the bound (the "firefly bound") and the
//! image mean the bound itself.
mod common;
use common::extreme::*;
use common::*;
use glam::Vec3;
use photonlab::scene::{CameraDesc, Projection, Scene, SceneDesc};

/// How far over the exact bound one pixel's estimate may go: a pixel averages
/// spp × (shadow samples, gather rays or photons) terms, so a single firefly term must
/// carry more than 4× the bound's worth of the pixel to break it.
const FIREFLY_FACTOR: f32 = 4.0;

fn bound(le_max: f32, rho_max: f32) -> f32 {
    le_max / (1.0 - rho_max)
}

/// An open-topped box corner: floor y = 0 and back wall z = −1 (albedo 0.6), camera above
/// looking at where `light` meets the floor.
fn corner_with(light: Vec<photonlab::scene::TriangleDesc>) -> SceneDesc {
    let c = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
    let mut tris = quad_facing([c(-2., 0., -1.), c(2., 0., -1.), c(2., 0., 2.), c(-2., 0., 2.)], c(0., 1., 0.), 0);
    tris.extend(quad_facing([c(-2., 0., -1.), c(2., 0., -1.), c(2., 2., -1.), c(-2., 2., -1.)], c(0., 1., 0.), 0));
    tris.extend(light);
    SceneDesc {
        name: "touching".into(),
        materials: vec![grey("white", 0.6, 0.0), grey("light", 0.6, 4.0)],
        triangles: tris,
        camera: CameraDesc { position: c(0.0, 1.2, 1.2), look_at: c(0.0, 0.0, -0.3), up: Vec3::Y, projection: Projection::Perspective { fov_deg: 60.0 } },
        ..Default::default()
    }
}

#[test]
fn light_touching_the_surface_it_lights_is_bounded() {
    let c = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
    let cases = [
        // A quad light lying face-down on the floor (1e-6 above it): it lights only the
        // sliver between itself and the floor.
        ("quad face-down on the floor", quad_facing([c(-0.3, 1e-6, -0.3), c(0.3, 1e-6, -0.3), c(0.3, 1e-6, 0.3), c(-0.3, 1e-6, 0.3)], c(0., -1., 0.), 1)),
        // Standing on the floor, facing +z: the floor at its foot sees it at grazing angle.
        ("quad standing on the floor", quad_facing([c(-0.3, 0., 0.), c(0.3, 0., 0.), c(0.3, 0.5, 0.), c(-0.3, 0.5, 0.)], c(0., 0., 1.), 1)),
        // Tilted through the floor: half of it below, the floor cuts it along a line.
        ("quad through the floor", quad_facing([c(-0.3, -0.2, -0.2), c(0.3, -0.2, -0.2), c(0.3, 0.3, 0.3), c(-0.3, 0.3, 0.3)], c(0., 1., -1.), 1)),
        // A sphere light (80 emitting faces) touching the back wall and the floor.
        ("sphere touching wall and floor", icosphere_outward(c(0.0, 0.25, -0.75), 0.25, 1, 1)),
    ];
    let b = bound(4.0, 0.6);
    for (what, light) in cases {
        let desc = corner_with(light);
        for v in all_variants(4000, 4, 1.0) {
            let out = render_scene(&experiment("unused.obj", 16, 16, &v.stages, &v.extra), Scene::build(desc.clone()));
            let name = format!("{what}, {}", v.name);
            assert_sane(&out, &name);
            let (m, top) = (mean(&out), max_pixel(&out));
            eprintln!("{name:60} mean {m:.4} max {top:.4} (bound {b})");
            assert!(m <= b as f64, "{name}: image mean {m} over the bound {b}");
            assert!(top <= FIREFLY_FACTOR * b, "{name}: pixel {top} over {FIREFLY_FACTOR}× the bound {b}");
        }
    }
}

/// The integrating sphere of `extreme_analytic.rs` lit by a tiny light (radius 3·10⁻⁴,
/// Le ≈ 10⁶) and by a large one (radius 0.3, Le = 1) of exactly the same power: the
/// wall radiance is ρΦ/(π·A_w·(1 − ρ(1 − f))) for both, f = (r/R)² being the part the
/// black light sphere absorbs at each bounce. Same power, so the images differ only by
/// that factor; each must match its answer for every variant, and no pixel may exceed
/// the firefly bound.
#[test]
fn tiny_bright_and_huge_dim_light_of_equal_power() {
    let rho = 0.5f32;
    let (r_big, r_tiny) = (0.3f32, 3e-4f32);
    let big = integrating_sphere(rho, 1.0, r_big);
    let a_big = area(&big.triangles, 1);
    let probe = integrating_sphere(rho, 1.0, r_tiny);
    let le_tiny = (a_big / area(&probe.triangles, 1)) as f32;
    assert!(le_tiny > 9e5, "the tiny light's radiance {le_tiny} should be ~10⁶");
    let tiny = integrating_sphere(rho, le_tiny, r_tiny);
    for (what, desc, r) in [("tiny", &tiny, r_tiny), ("huge", &big, r_big)] {
        let f = (r as f64).powi(2);
        let want = integrating_sphere_radiance(desc, rho, if what == "tiny" { le_tiny } else { 1.0 }, f);
        for v in all_variants(16_000, 4, 1.0) {
            let out = render_scene(&experiment("unused.obj", 12, 12, &v.stages, &v.extra), Scene::build(desc.clone()));
            let name = format!("{what} light, {}", v.name);
            assert_sane(&out, &name);
            let want = if v.is("shade", "direct") { want * (1.0 - rho as f64 * (1.0 - f)) } else { want };
            let err = (mean(&out) - want).abs() / want;
            eprintln!("{name:48} mean {:.5} want {want:.5} err {err:.4} max/want {:.3}", mean(&out), max_pixel(&out) as f64 / want);
            assert!(err < 0.06, "{name}: mean {} want {want}", mean(&out));
            assert!((max_pixel(&out) as f64) < FIREFLY_FACTOR as f64 * want, "{name}: firefly {} vs answer {want}", max_pixel(&out));
        }
    }
}
