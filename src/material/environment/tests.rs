//! Tests of the environment light: Mitsuba 3's lookup against values Mitsuba computed, the
//! sampling pdf against itself and against the sphere's measure, the estimators of
//! irradiance and power against brute-force quadrature, photons through a receiver disc
//! against the analytic flux, and the extreme maps (black, one blazing texel).
use super::*;
use crate::scene::mitsuba::parse_mitsuba;
use std::f64::consts::PI;
use std::path::PathBuf;

fn fixtures() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/environment")
}

/// Uniform numbers in [0, 1)² from a fixed-seed generator independent of the renderer's.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    fn vec2(&mut self) -> Vec2 {
        Vec2::new(self.next(), self.next())
    }
}

/// The fixture's map with one of envmap.xml's parameter sets, loaded through the Mitsuba
/// scene reader (so `to_world` and `scale` are read as Mitsuba reads them).
fn sky(ax: f64, ay: f64, az: f64, angle: f64, scale: f64) -> Environment {
    let defines: Vec<(String, String)> =
        [("ax", ax), ("ay", ay), ("az", az), ("angle", angle), ("scale", scale)].iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    let desc = parse_mitsuba(&fixtures().join("envmap.xml"), &defines).unwrap_or_else(|e| panic!("envmap.xml: {e:#}"));
    assert_eq!(desc.lights.len(), 1, "envmap.xml has one emitter");
    Environment::from_desc(&desc.lights[0]).expect("an environment map")
}

/// Texels from the top row down (the file's order) into a [`Texture`] (bottom row first).
fn map(w: usize, h: usize, top_down: &[Vec3], to_world: Mat3) -> Environment {
    let texels = (0..h).rev().flat_map(|y| top_down[y * w..(y + 1) * w].to_vec()).collect();
    Environment::from_map(&Texture::new("t", w as u32, h as u32, texels), 1.0, to_world)
}

/// A dim gradient with one texel of luminance about `sun` (a sun).
fn sun_map(sun_row: usize, sun: f32) -> Environment {
    let (w, h) = (32, 16);
    let mut t: Vec<Vec3> = (0..w * h).map(|k| Vec3::new(0.02 + (k % w) as f32 * 1e-3, 0.03, 0.05)).collect();
    t[sun_row * w + 9] = Vec3::new(1.25, 1.0, 0.75) * sun;
    map(w, h, &t, Mat3::from_rotation_x(0.4))
}

/// Brute-force midpoint quadrature over the sphere of `f(ω)` on a grid uniform in θ and
/// φ, weighted by sin θ (so the poles, where the maps' rows sit, are sampled finely).
fn quadrature(f: impl Fn(Vec3) -> DVec3) -> DVec3 {
    let n = 1024;
    let (dt, dp) = (PI / n as f64, PI / n as f64);
    let mut s = DVec3::ZERO;
    for i in 0..n {
        let theta = (i as f64 + 0.5) * dt;
        let (st, ct) = theta.sin_cos();
        let mut row = DVec3::ZERO;
        for k in 0..2 * n {
            let phi = (k as f64 + 0.5) * dp;
            row += f(DVec3::new(st * phi.cos(), ct, st * phi.sin()).as_vec3());
        }
        s += row * st;
    }
    s * dt * dp
}

fn rel(a: DVec3, b: DVec3) -> f64 {
    ((a - b).abs() / b.abs().max(DVec3::splat(1e-12))).max_element()
}

fn test_environments() -> Vec<(&'static str, Environment)> {
    vec![
        ("constant", Environment::constant(Vec3::new(0.5, 1.0, 2.0))),
        ("sky", sky(0.48, 0.6, -0.64, 70.0, 2.5)),
        ("sun in the middle", sun_map(5, 4e4)),
        ("sun on the pole row", sun_map(0, 4e4)),
    ]
}

#[test]
fn lookup_matches_mitsuba_envmap() {
    let path = fixtures().join("radiance.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let json: serde_json::Value = serde_json::from_str(&text).expect("radiance.json parses");
    let f = |v: &serde_json::Value| v.as_f64().expect("a number");
    let v3 = |v: &serde_json::Value| Vec3::new(f(&v[0]) as f32, f(&v[1]) as f32, f(&v[2]) as f32);
    let cases = json["data"].as_array().expect("data");
    assert_eq!(cases.len(), 3);
    let mut checked = 0;
    for case in cases {
        let p = &case["params"];
        let env = sky(f(&p["ax"]), f(&p["ay"]), f(&p["az"]), f(&p["angle"]), f(&p["scale"]));
        for row in case["eval"].as_array().expect("eval") {
            let (d, want) = (v3(&row["d"]), v3(&row["L"]));
            let got = env.radiance(d);
            assert!((got - want).abs().max_element() <= 1e-4 * want.max_element() + 1e-5, "{p}: d = {d}: photonlab {got}, Mitsuba {want}");
            checked += 1;
        }
    }
    assert_eq!(checked, 3 * 103);
}

#[test]
fn uniform_map_samples_uniformly_so_cells_are_weighted_by_solid_angle() {
    // Equal texels: the pdf must be 1/(4π) everywhere, poles included, which holds only
    // if each latitude band is weighted by its solid angle (∫ sin θ dθ).
    for (w, h) in [(16, 8), (5, 3), (4, 1), (1, 6)] {
        let env = map(w, h, &vec![Vec3::splat(0.7); w * h], Mat3::IDENTITY);
        let mut rng = Lcg(3);
        for _ in 0..2000 {
            let s = env.sample(rng.vec2()).expect("not black");
            for pdf in [s.pdf, env.pdf(s.dir), env.pdf(uniform_sphere(rng.vec2()))] {
                assert!((pdf as f64 * 4.0 * PI - 1.0).abs() < 1e-4, "{w}x{h}: pdf {pdf}");
            }
        }
        for d in [Vec3::Y, -Vec3::Y, Vec3::new(1e-4, 1.0, 0.0).normalize()] {
            assert!((env.pdf(d) as f64 * 4.0 * PI - 1.0).abs() < 1e-4);
        }
        assert!(rel(env.power(1.0).as_dvec3(), DVec3::splat(PI * 4.0 * PI * 0.7)) < 1e-5);
    }
}

#[test]
fn sample_pdf_agrees_with_pdf_of_its_direction() {
    for (name, env) in test_environments() {
        let mut rng = Lcg(11);
        let n = 20_000;
        let mut off = 0;
        for _ in 0..n {
            let s = env.sample(rng.vec2()).expect("not black");
            assert!((s.dir.length() - 1.0).abs() < 1e-5, "{name}: |dir| = {}", s.dir.length());
            assert!(s.pdf > 0.0 && s.pdf.is_finite() && s.radiance.is_finite(), "{name}: {s:?}");
            assert_eq!(s.radiance, env.radiance(s.dir), "{name}");
            // A direction rounded across a cell edge reads the neighbouring cell.
            if ((env.pdf(s.dir) - s.pdf) / s.pdf).abs() > 1e-3 {
                off += 1;
            }
        }
        assert!(off * 1000 <= n, "{name}: {off} of {n} samples disagree with pdf(dir)");
    }
}

#[test]
fn pdf_integrates_to_one_over_the_sphere() {
    for (name, env) in test_environments() {
        // Monte Carlo with uniform directions, stratified in (cos θ, φ).
        let (m, mut rng, mut s) = (1000, Lcg(5), 0.0f64);
        for i in 0..m {
            for k in 0..m {
                let u = Vec2::new((i as f32 + rng.next()) / m as f32, (k as f32 + rng.next()) / m as f32);
                s += env.pdf(uniform_sphere(u)) as f64 * 4.0 * PI;
            }
        }
        let mc = s / (m * m) as f64;
        assert!((mc - 1.0).abs() < 0.01, "{name}: ∫ pdf dω ≈ {mc} (Monte Carlo)");
        let q = quadrature(|d| DVec3::splat(env.pdf(d) as f64)).x;
        assert!((q - 1.0).abs() < 2e-3, "{name}: ∫ pdf dω ≈ {q} (quadrature)");
    }
}

#[test]
fn importance_sampled_irradiance_matches_quadrature() {
    for (name, env) in test_environments() {
        for n in [Vec3::Y, Vec3::new(0.3, -0.2, 0.9).normalize()] {
            let want = quadrature(|d| env.radiance(d).as_dvec3() * d.dot(n).max(0.0) as f64);
            let (count, mut rng, mut sum) = (200_000, Lcg(17), DVec3::ZERO);
            for _ in 0..count {
                let s = env.sample(rng.vec2()).expect("not black");
                sum += (s.radiance * s.dir.dot(n).max(0.0) / s.pdf).as_dvec3();
            }
            let got = sum / count as f64;
            assert!(rel(got, want) < 0.02, "{name}, n = {n}: estimate {got}, quadrature {want}");
        }
    }
    // The constant environment in closed form: E = π L.
    let c = Vec3::new(0.5, 1.0, 2.0);
    let q = quadrature(|d| Environment::constant(c).radiance(d).as_dvec3() * d.y.max(0.0) as f64);
    assert!(rel(q, PI * c.as_dvec3()) < 1e-5);
}

#[test]
fn power_is_disc_area_times_the_radiance_integral_and_the_mean_photon_weight() {
    for (name, env) in test_environments() {
        let r = 2.5f32;
        let disc = PI * (r * r) as f64;
        let want = disc * quadrature(|d| env.radiance(d).as_dvec3());
        assert!(rel(env.power(r).as_dvec3(), want) < 2e-3, "{name}: power {} vs π r² ∫ L dω {want}", env.power(r));
        let (count, mut rng, mut sum) = (200_000, Lcg(23), DVec3::ZERO);
        let center = Vec3::new(1.0, -2.0, 0.5);
        for _ in 0..count {
            let Some(p) = env.emit(center, r, rng.vec2(), rng.vec2()) else { continue };
            // The geometry of pbrt-v4's SampleLe: on the disc one radius out, facing dir.
            let o = p.origin - center;
            assert!((p.dir.length() - 1.0).abs() < 1e-5 && p.weight.is_finite());
            assert!((o.dot(-p.dir) - r).abs() < 1e-4 * r, "{name}: origin not on the disc plane");
            assert!((o + p.dir * r).length() <= r * (1.0 + 1e-4), "{name}: origin off the disc");
            let w = env.radiance(-p.dir) * (std::f32::consts::PI * r * r / env.pdf(-p.dir));
            assert!(rel(p.weight.as_dvec3(), w.as_dvec3()) < 1e-3 || off_edge(&env, p.dir), "{name}: weight {} vs L π r² / pdf {w}", p.weight);
            sum += p.weight.as_dvec3();
        }
        let mean = sum / count as f64;
        assert!(rel(mean, env.power(r).as_dvec3()) < 0.02, "{name}: mean photon weight {mean}, power {}", env.power(r));
    }
}

/// Whether a direction sits so close to a cell edge that `pdf` may read the neighbour.
fn off_edge(env: &Environment, dir: Vec3) -> bool {
    let p = env.pdf(-dir);
    [Vec3::X, Vec3::Y, Vec3::Z].iter().any(|&a| (env.pdf((-dir + 1e-5 * a).normalize()) - p).abs() > 1e-3 * p)
}

/// A Monte Carlo mean with its standard error, per channel.
#[derive(Default)]
struct Mean {
    sum: DVec3,
    sum2: DVec3,
}

impl Mean {
    fn add(&mut self, x: DVec3) {
        self.sum += x;
        self.sum2 += x * x;
    }
    /// `(mean, standard error)` over `n` samples (those never added counted as 0).
    fn get(&self, n: usize) -> (DVec3, DVec3) {
        let m = self.sum / n as f64;
        (m, ((self.sum2 / n as f64 - m * m).max(DVec3::ZERO) / n as f64).sqrt())
    }
}

/// Photon flux through a disc of radius `a` at `c` facing +y, from above and from below,
/// each `(mean, standard error)`.
fn flux_through_disc(env: &Environment, center: Vec3, radius: f32, c: Vec3, a: f32, count: usize) -> [(DVec3, DVec3); 2] {
    let (mut rng, mut down, mut up) = (Lcg(29), Mean::default(), Mean::default());
    for _ in 0..count {
        let Some(p) = env.emit(center, radius, rng.vec2(), rng.vec2()) else { continue };
        if p.dir.y == 0.0 {
            continue;
        }
        let t = (c.y - p.origin.y) / p.dir.y;
        let hit = p.origin + t * p.dir;
        if t > 0.0 && (hit - c).with_y(0.0).length() < a {
            (if p.dir.y < 0.0 { &mut down } else { &mut up }).add(p.weight.as_dvec3());
        }
    }
    [down.get(count), up.get(count)]
}

/// `got` within 4 standard errors of `want`, and the test sharp enough to mean something
/// (a standard error under 1.5 %).
fn agrees(what: &str, (got, se): (DVec3, DVec3), want: DVec3) {
    assert!((se / want).max_element() < 0.015, "{what}: standard error {se} too large against {want}");
    assert!(((got - want).abs() - 4.0 * se).max_element() <= 1e-3 * want.max_element(), "{what}: {got} ± {se}, expected {want}");
}

#[test]
fn a_receiver_disc_inside_the_scene_gets_irradiance_times_area() {
    let (center, radius) = (Vec3::new(0.2, 0.1, -0.3), 2.0);
    // Off the sphere's centre, tilted by nothing: a horizontal disc of radius 0.6.
    let (c, a) = (Vec3::new(0.7, -0.4, 0.2), 0.6f32);
    let area = PI * (a * a) as f64;
    let l = Vec3::new(0.5, 1.0, 2.0);
    let [down, up] = flux_through_disc(&Environment::constant(l), center, radius, c, a, 1_000_000);
    // Constant L: E = π L from each hemisphere.
    agrees("constant, top", down, PI * area * l.as_dvec3());
    agrees("constant, bottom", up, PI * area * l.as_dvec3());
    // Beside a sun 1e6 times the sky the dim hemisphere gets few photons: a sun 1e3 times
    // the sky keeps the standard error small at this photon count.
    let envs = [("sky", sky(0.48, 0.6, -0.64, 70.0, 2.5)), ("sun", sun_map(5, 30.0)), ("sun on the pole row", sun_map(0, 30.0))];
    for (name, env) in envs {
        let [down, up] = flux_through_disc(&env, center, radius, c, a, 1_000_000);
        agrees(&format!("{name}, top"), down, area * quadrature(|d| env.radiance(d).as_dvec3() * d.y.max(0.0) as f64));
        agrees(&format!("{name}, bottom"), up, area * quadrature(|d| env.radiance(d).as_dvec3() * (-d.y).max(0.0) as f64));
    }
}

#[test]
fn black_maps_and_bad_inputs_give_nothing_rather_than_nan() {
    let black = [
        map(8, 4, &vec![Vec3::ZERO; 32], Mat3::IDENTITY),
        map(8, 4, &vec![Vec3::splat(f32::NAN); 32], Mat3::IDENTITY),
        map(8, 4, &vec![Vec3::splat(-1.0); 32], Mat3::IDENTITY),
        Environment::from_map(&Texture::new("t", 2, 3, vec![Vec3::ONE; 6]), 0.0, Mat3::IDENTITY),
        Environment::constant(Vec3::ZERO),
    ];
    let mut rng = Lcg(31);
    for env in &black {
        assert_eq!(env.power(3.0), Vec3::ZERO);
        for _ in 0..200 {
            assert!(env.sample(rng.vec2()).is_none());
            assert!(env.emit(Vec3::ZERO, 1.0, rng.vec2(), rng.vec2()).is_none());
            let d = uniform_sphere(rng.vec2());
            assert_eq!(env.pdf(d), 0.0);
            assert!(env.radiance(d).is_finite());
        }
    }
    let sky = sky(0.0, 1.0, 0.0, 0.0, 1.0);
    assert_eq!(sky.pdf(Vec3::NAN), 0.0);
    assert_eq!(sky.radiance(Vec3::splat(f32::INFINITY)), Vec3::ZERO);
    for r in [0.0, -1.0, f32::NAN, f32::INFINITY] {
        assert!(sky.emit(Vec3::ZERO, r, Vec2::splat(0.3), Vec2::splat(0.6)).is_none(), "radius {r}");
    }
    // A 1 x 1 map is a constant one: uniform sampling.
    let one = map(1, 1, &[Vec3::splat(2.0)], Mat3::IDENTITY);
    assert!((one.pdf(Vec3::X) as f64 * 4.0 * PI - 1.0).abs() < 1e-5);
}

#[test]
fn a_blazing_texel_among_near_black_ones_stays_finite() {
    // 1e20 beside 1e-20: the dim cells keep a positive pdf, the bright one no Inf.
    let (w, h) = (64, 32);
    let mut t = vec![Vec3::splat(1e-20); w * h];
    t[3 * w + 40] = Vec3::splat(1e20);
    t[(h - 1) * w] = Vec3::new(0.0, 1e20, 0.0); // on the south pole row
    let env = map(w, h, &t, Mat3::IDENTITY);
    assert!(env.power(1.0).is_finite() && env.power(1.0).min_element() > 0.0);
    let mut rng = Lcg(37);
    for _ in 0..20_000 {
        let s = env.sample(rng.vec2()).expect("not black");
        assert!(s.pdf.is_finite() && s.pdf > 0.0 && s.radiance.is_finite(), "{s:?}");
        let p = env.emit(Vec3::ZERO, 1e3, rng.vec2(), rng.vec2());
        assert!(p.is_none_or(|p| p.weight.is_finite() && p.origin.is_finite() && p.dir.is_finite()), "{p:?}");
    }
    for _ in 0..2000 {
        let d = uniform_sphere(rng.vec2());
        let pdf = env.pdf(d);
        assert!(pdf.is_finite() && pdf > 0.0, "pdf({d}) = {pdf}");
    }
    for pole in [Vec3::Y, -Vec3::Y] {
        assert!(env.pdf(pole).is_finite() && env.radiance(pole).is_finite());
    }
}
