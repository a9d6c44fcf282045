//! Point, spot, directional and environment lights against closed forms: the radiance
//! of a Lambertian surface of albedo ρ lit by intensity I at distance r is
//! ρ/π · I cos θ / r² (inverse square); a spot's cone edge; a white diffuse sphere under
//! a constant sky of radiance L reflects exactly L. Each render check runs every shading
//! and photon-mapping variant of the suites.
mod common;
use common::extreme::*;
use common::*;
use glam::{Vec2, Vec3};
use photonlab::ecs::RayCounters;
use photonlab::render::direct_light_sources::delta_direct;
use photonlab::render::shadow_classify::ShadowClassifier;
use photonlab::scene::{Albedo, CameraDesc, LightDesc, MaterialDesc, Projection, Scene, SceneDesc, SphereDesc};

const RHO: f32 = 0.5;

/// A square floor y = 0 of half-size `half`, albedo ρ, facing up, lit by `light`; an
/// orthographic camera looks straight down at the middle 2 × 2.
fn floor(light: LightDesc, half: f32) -> SceneDesc {
    let c = Vec3::new;
    let quad = [c(-half, 0.0, -half), c(half, 0.0, -half), c(half, 0.0, half), c(-half, 0.0, half)];
    SceneDesc {
        name: "floor".into(),
        materials: vec![MaterialDesc { name: "floor".into(), diffuse: Albedo::Constant(Vec3::splat(RHO)), ..MaterialDesc::default() }],
        triangles: quad_facing(quad, c(0.0, 1.0, 0.0), 0),
        camera: CameraDesc { position: c(0.0, 3.0, 0.0), look_at: Vec3::ZERO, up: Vec3::Z, projection: Projection::Orthographic { size: 2.0 } },
        lights: vec![light],
        ..Default::default()
    }
}

fn direct_at(scene: &Scene, p: Vec3) -> Vec3 {
    let bsdf = photonlab::material::Bsdf { kd: Vec3::splat(RHO), ..photonlab::material::Bsdf::BLACK };
    let mut c = RayCounters::default();
    delta_direct(scene, p, Vec3::Y, Vec3::Y, &bsdf, &ShadowClassifier::off(), &mut c)
}

#[test]
fn point_light_falls_off_with_the_inverse_square_on_a_plane() {
    let (h, i) = (1.5f32, 3.0f32);
    let scene = Scene::build(floor(LightDesc::Point { position: Vec3::new(0.0, h, 0.0), intensity: Vec3::splat(i) }, 20.0));
    for x in [0.0f32, 0.5, 1.0, 2.0, 4.0, 8.0] {
        let p = Vec3::new(x, 0.0, 0.3 * x);
        let r2 = p.length_squared() + h * h;
        let want = RHO / std::f32::consts::PI * i * (h / r2.sqrt()) / r2;
        let got = direct_at(&scene, p).x;
        assert!((got - want).abs() <= 1e-5 * want, "x = {x}: {got} vs {want}");
    }
    // Doubling the distance straight below quarters it times the cosine's change: 1/8.
    let near = direct_at(&scene, Vec3::ZERO).x;
    let scene2 = Scene::build(floor(LightDesc::Point { position: Vec3::new(0.0, 2.0 * h, 0.0), intensity: Vec3::splat(i) }, 20.0));
    let far = direct_at(&scene2, Vec3::ZERO).x;
    assert!((near / far - 4.0).abs() < 1e-4, "{near} / {far}");
}

#[test]
fn a_spot_light_is_full_inside_its_beam_ramps_to_its_cutoff_and_is_dark_beyond() {
    let h = 1.0f32;
    let spot = LightDesc::Spot { position: Vec3::new(0.0, h, 0.0), direction: -Vec3::Y, intensity: Vec3::ONE, cutoff_deg: 30.0, beam_width_deg: 20.0 };
    let scene = Scene::build(floor(spot, 20.0));
    let at_angle = |deg: f32| {
        let x = h * deg.to_radians().tan();
        let p = Vec3::new(x, 0.0, 0.0);
        let r2 = x * x + h * h;
        let full = RHO / std::f32::consts::PI * (h / r2.sqrt()) / r2;
        direct_at(&scene, p).x / full
    };
    for (deg, want) in [(0.0, 1.0), (10.0, 1.0), (19.9, 1.0), (25.0, 0.5), (27.5, 0.25), (30.5, 0.0), (45.0, 0.0)] {
        let got = at_angle(deg);
        assert!((got - want).abs() < 2e-3, "{deg}°: falloff {got}, want {want}");
    }
}

#[test]
fn a_directional_light_gives_irradiance_times_cosine() {
    let dir = Vec3::new(1.0, -2.0, 0.5).normalize();
    let scene = Scene::build(floor(LightDesc::Directional { direction: dir, irradiance: Vec3::splat(2.0) }, 5.0));
    let got = direct_at(&scene, Vec3::new(0.3, 0.0, -0.2)).x;
    let want = RHO / std::f32::consts::PI * 2.0 * (-dir.y);
    assert!((got - want).abs() < 1e-5, "{got} vs {want}");
    // From below the floor the light is blocked by nothing but faces away: nothing.
    let scene_up = Scene::build(floor(LightDesc::Directional { direction: -dir, irradiance: Vec3::splat(2.0) }, 5.0));
    assert_eq!(direct_at(&scene_up, Vec3::ZERO), Vec3::ZERO);
}

/// The analytic image of [`floor`] lit by a point light: each pixel's footprint averaged
/// on a 8 × 8 grid.
fn point_lit_floor_image(scene: &Scene, h: f32, i: f32, w: u32) -> Vec<f32> {
    let cam = photonlab::scene::Camera::new(&scene.camera, w, w);
    let mut out = Vec::new();
    for y in 0..w {
        for x in 0..w {
            let mut s = 0.0;
            for k in 0..64 {
                let u = Vec2::new(((k % 8) as f32 + 0.5) / 8.0, ((k / 8) as f32 + 0.5) / 8.0);
                let r = cam.generate_ray(x, y, u);
                let p = r.o + r.d * (r.o.y / -r.d.y);
                let r2 = p.x * p.x + p.z * p.z + h * h;
                s += RHO / std::f32::consts::PI * i * (h / r2.sqrt()) / r2;
            }
            out.push(s / 64.0);
        }
    }
    out
}

#[test]
fn a_point_lit_floor_has_the_analytic_radiance_in_every_variant() {
    let (h, i, w) = (1.0f32, 2.0f32, 8u32);
    let desc = || floor(LightDesc::Point { position: Vec3::new(0.0, h, 0.0), intensity: Vec3::splat(i) }, 3.0);
    let want = point_lit_floor_image(&Scene::build(desc()), h, i, w);
    let want_mean = want.iter().sum::<f32>() as f64 / want.len() as f64;
    // 32 jittered samples per pixel: the falloff varies by 30 % across a border pixel.
    for v in all_variants(20_000, 32, 1.0) {
        let out = render_scene(&experiment("unused.obj", w, w, &v.stages, &v.extra), Scene::build(desc()));
        assert_sane(&out, &v.name);
        let m = mean(&out);
        eprintln!("point floor {:36} mean {m:.4} want {want_mean:.4}", v.name);
        assert!((m - want_mean).abs() / want_mean < 0.03, "{}: mean {m}, want {want_mean}", v.name);
        // Per pixel: the shape of the falloff (centre 2.8x the corners), not only its
        // mean; density estimates are noisier per pixel than shadow rays.
        let tol = if v.photon_based { 0.25 } else { 0.12 };
        for (k, (p, q)) in out.film.pixels.iter().zip(&want).enumerate() {
            assert!((p.x - q).abs() / q < tol, "{}: pixel {k}: {} want {q}", v.name, p.x);
        }
    }
}

/// A white (albedo 1) diffuse sphere under a constant sky of radiance L: every point sees
/// the sky over its whole hemisphere, so it reflects L, and the image is L everywhere.
#[test]
fn a_white_sphere_under_a_constant_sky_has_the_sky_radiance_in_every_variant() {
    let l = 0.7f32;
    let desc = || SceneDesc {
        name: "sky".into(),
        materials: vec![MaterialDesc { name: "white".into(), diffuse: Albedo::Constant(Vec3::ONE), ..MaterialDesc::default() }],
        spheres: vec![SphereDesc { center: Vec3::ZERO, radius: 1.0, material: 0 }],
        camera: CameraDesc { position: Vec3::new(0.0, 0.5, 4.0), look_at: Vec3::ZERO, up: Vec3::Y, projection: Projection::Perspective { fov_deg: 30.0 } },
        lights: vec![LightDesc::Environment { radiance: Vec3::splat(l) }],
        ..Default::default()
    };
    for v in all_variants(20_000, 8, 1.0) {
        let out = render_scene(&experiment("unused.obj", 8, 8, &v.stages, &v.extra), Scene::build(desc()));
        assert_sane(&out, &v.name);
        let m = mean(&out);
        eprintln!("sky {:36} mean {m:.4}", v.name);
        // `direct` has no indirect light, and a convex sphere has none: it is exact too.
        assert!((m - l as f64).abs() / (l as f64) < 0.03, "{}: mean {m}, want {l}", v.name);
        let worst = out.film.pixels.iter().map(|p| (p.x - l).abs() / l).fold(0.0, f32::max);
        assert!(worst < 0.3, "{}: a pixel is {worst:.3} off the sky radiance", v.name);
    }
}
