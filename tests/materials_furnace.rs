//! Energy checks of the glass and metal lobes through every shading variant.
//!
//! A white furnace (a closed sphere of albedo ρ emitting Le everywhere; L = Le/(1−ρ) in
//! every direction) stays a furnace when a lossless object is put inside it: a smooth or
//! thin dielectric (R + T = 1 at every angle, radiance scaled by η² entering and 1/η²
//! leaving) or a conductor whose Fresnel reflectance is 1. Any energy a lobe creates or
//! loses, or a wrong η² factor on a camera path, shows as a brighter or darker object
//! against the walls. A rough conductor loses the energy single-scattering GGX misses
//! (Heitz et al. 2016): below 1 % at α = 0.1, inside the tolerance.
mod common;
use common::extreme::*;
use common::*;
use glam::Vec3;
use photonlab::scene::surface::{ConductorDesc, DielectricDesc};
use photonlab::scene::{Albedo, MaterialDesc, Scene, SceneDesc, SphereDesc, Surface};

fn lobe(name: &str, surface: Surface) -> MaterialDesc {
    MaterialDesc { name: name.into(), diffuse: Albedo::Constant(Vec3::ZERO), surface, ..MaterialDesc::default() }
}

/// The furnace of `common::furnace` with spheres of `surfaces` filling much of the view.
fn furnace_with(surfaces: &[Surface]) -> SceneDesc {
    let mut d = furnace(0.5, 1.0);
    let centers = [Vec3::new(0.12, 0.1, 0.5), Vec3::new(0.35, 0.2, 0.55), Vec3::new(0.2, 0.35, 0.45)];
    for (i, s) in surfaces.iter().enumerate() {
        d.materials.push(lobe(&format!("m{i}"), s.clone()));
        d.spheres.push(SphereDesc { center: centers[i % 3], radius: 0.18, material: d.materials.len() as u32 - 1 });
    }
    d
}

fn glass() -> Surface {
    Surface::Dielectric(DielectricDesc::default())
}

fn mirror_metal(alpha: f32) -> Surface {
    Surface::Conductor(ConductorDesc { alpha, ..ConductorDesc::default() })
}

/// Every variant, camera-only and photon mapping, in `desc`: the image mean must be the
/// furnace radiance (the walls' and the objects' alike).
fn furnace_holds(what: &str, desc: impl Fn() -> SceneDesc) {
    let want = 2.0f64; // Le / (1 − ρ)
    for v in camera_only(8) {
        if v.is("shade", "direct") {
            continue; // one bounce by design: Le(1 + ρ) on the walls, not the furnace value
        }
        let out = render_scene(&experiment("unused.obj", 12, 12, &v.stages, &v.extra), Scene::build(desc()));
        assert_sane(&out, &v.name);
        let m = mean(&out);
        eprintln!("{what} {:36} mean {m:.4}", v.name);
        assert!((m - want).abs() / want < 0.03, "{what} {}: mean {m} want {want}", v.name);
    }
    for v in photon_variants(16_000, 2, 1.0) {
        let out = render_scene(&experiment("unused.obj", 12, 12, &v.stages, &v.extra), Scene::build(desc()));
        assert_sane(&out, &v.name);
        let m = mean(&out);
        eprintln!("{what} {:36} mean {m:.4}", v.name);
        assert!((m - want).abs() / want < 0.02 + 2.0 / (16_000f64).sqrt(), "{what} {}: mean {m} want {want}", v.name);
    }
}

#[test]
fn a_glass_sphere_keeps_the_furnace_for_every_variant() {
    furnace_holds("glass", || furnace_with(&[glass(), Surface::ThinDielectric(DielectricDesc::default())]));
}

#[test]
fn metals_of_reflectance_one_keep_the_furnace_for_every_variant() {
    furnace_holds("metal", || {
        furnace_with(&[mirror_metal(0.0), mirror_metal(0.1), Surface::RoughDielectric { dielectric: DielectricDesc::default(), alpha: 0.1 }])
    });
}

/// A pixel's colour in the box with and without an object.
fn render_box(with: Option<Surface>, shade: &str) -> photonlab::run::RunOutcome {
    let mut d = closed_box(0.6, 4.0);
    if let Some(s) = with {
        d.materials.push(lobe("object", s));
        d.spheres.push(SphereDesc { center: Vec3::new(-0.1, -0.5, 0.0), radius: 0.4, material: d.materials.len() as u32 - 1 });
    }
    render_scene(&experiment("unused.obj", 16, 16, shade, ""), Scene::build(d))
}

/// Means of the image's 4x4 blocks of pixels.
fn blocks(out: &photonlab::run::RunOutcome) -> Vec<f64> {
    let f = &out.film;
    let (w, h) = (f.width as usize, f.height as usize);
    let mut b = vec![0.0f64; (w / 4) * (h / 4)];
    for y in 0..h {
        for x in 0..w {
            let p = f.pixels[y * w + x];
            b[(y / 4) * (w / 4) + x / 4] += (p.x + p.y + p.z) as f64 / 3.0 / 16.0;
        }
    }
    b
}

/// Glass of index 1 has no interface: R = 0, T = 1 and no bending, so the box looks the
/// same with and without it (block means within the path tracer's noise at 256 spp).
#[test]
fn glass_of_index_one_is_invisible() {
    let clear = Surface::Dielectric(DielectricDesc { ior: 1.0, ..DielectricDesc::default() });
    let shade = "shade: path(spp: 256)";
    let (a, b) = (blocks(&render_box(None, shade)), blocks(&render_box(Some(clear), shade)));
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        assert!((x - y).abs() / x.max(1e-3) < 0.06, "block {i}: {x} without the sphere, {y} with it");
    }
    // And a real glass sphere is visible (the check can fail).
    let c = blocks(&render_box(Some(glass()), shade));
    let max_diff = a.iter().zip(&c).map(|(x, y)| (x - y).abs() / x.max(1e-3)).fold(0.0, f64::max);
    assert!(max_diff > 0.1, "an ior 1.5 sphere should change some block by > 10 %, changed {max_diff}");
}
