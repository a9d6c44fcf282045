//! Helpers of the extreme-case suite (`tests/extreme_*.rs`): the list of every shading,
//! photon, tree, gather, cache and shadow-test configuration a case is rendered with, and
//! the checks every render must pass (no NaN/Inf pixel, no negative radiance).
#![allow(dead_code)]
use glam::{Vec2, Vec3};
use photonlab::run::RunOutcome;
use photonlab::scene::{Albedo, CameraDesc, MaterialDesc, Projection, SceneDesc, TriangleDesc};

/// One pipeline configuration: a short name for failure messages, its `stages` RON and
/// any other experiment fields (`extra`, e.g. `direct_light: ratio`).
#[derive(Clone, Debug)]
pub struct Variant {
    pub name: String,
    pub stages: String,
    pub extra: String,
}

fn v(name: impl Into<String>, stages: impl Into<String>) -> Variant {
    Variant { name: name.into(), stages: stages.into(), extra: String::new() }
}

/// The shaders that read no photon map: `direct` (emission + direct light only, so it
/// has no answer for interreflection) and the path tracer.
pub fn camera_only(spp: u32) -> Vec<Variant> {
    vec![v("direct", format!("shade: direct(spp: {spp}, shadow_samples: 2)")), v("path", format!("shade: path(spp: {spp})"))]
}

/// Every photon-mapping configuration with `photons` global photons (and as many caustic
/// photons, left out by the plan where the scene has no mirror): both casting variants
/// under both map shaders, sppm (the same photon total over 4 passes), every cache
/// variant, every tree variant, `radius_grow` gathering and both shadow tests.
/// `radius` scales the caches' fixed radii (scene units) for scaled scenes.
pub fn photon_variants(photons: u64, spp: u32, radius: f32) -> Vec<Variant> {
    let cast = |kind: &str| format!("photons: {kind}(count: {photons}, caustic_count: {photons})");
    let pdv = format!("shade: photon_direct_vis(spp: {spp}, shadow_samples: 2)");
    let fg = format!("shade: final_gather(spp: {spp}, shadow_samples: 2, gather_rays: 16)");
    let mut out = Vec::new();
    for kind in ["standard", "antiphoton"] {
        out.push(v(format!("{kind}/photon_direct_vis"), format!("{}, {pdv}", cast(kind))));
        out.push(v(format!("{kind}/final_gather"), format!("{}, {fg}", cast(kind))));
    }
    out.push(v("sppm", format!("shade: sppm(passes: 4, photons_per_pass: {}, shadow_samples: 2)", photons.div_ceil(4).max(1))));
    for cache in [
        format!("merge_sum(radius: {})", 0.02 * radius),
        format!("merge_average(radius: {})", 0.02 * radius),
        // Automatic lookup radius: it follows the scale and the photon count.
        "radiance_photons(indirect_entries: true)".to_string(),
    ] {
        let name = cache.split('(').next().unwrap_or("cache").to_string();
        out.push(v(format!("cache {name}/final_gather"), format!("{}, cache: {cache}, {fg}", cast("standard"))));
        out.push(v(format!("cache {name}/photon_direct_vis"), format!("{}, cache: {cache}, {pdv}", cast("standard"))));
    }
    for tree in ["midpoint", "left_balanced", "hash_grid"] {
        out.push(v(format!("tree {tree}"), format!("{}, photon_tree: {tree}(), {pdv}", cast("standard"))));
    }
    out.push(v("gather radius_grow", format!("{}, gather: radius_grow(), {pdv}", cast("standard"))));
    for test in ["full", "no_direct"] {
        out.push(v(format!("shadow_test {test}"), format!("{}, shadow_photons: all_hits(), shadow_test: {test}(), {pdv}", cast("standard"))));
        out.push(v(format!("antiphoton shadow_test {test}"), format!("{}, shadow_test: {test}(), {pdv}", cast("antiphoton"))));
    }
    // The ratio estimator's closed form (Lambert's formula, horizon clipping) alone, with
    // a shadow test that skips the rays of lit points, and with its filter.
    let ratio = |mut x: Variant| {
        x.extra = "direct_light: ratio".into();
        x
    };
    out.push(ratio(v("ratio/photon_direct_vis", format!("{}, {pdv}", cast("standard")))));
    out.push(ratio(v("ratio shadow_test full", format!("{}, shadow_photons: all_hits(), shadow_test: full(), {pdv}", cast("standard")))));
    // With its visible fraction filtered over neighbouring pixels (Heitz et al. §5).
    let filtered = format!("shade: photon_direct_vis(spp: {spp}, shadow_samples: 1, ratio_filter: 2)");
    out.push(ratio(v("ratio_filter/photon_direct_vis", format!("{}, {filtered}", cast("standard")))));
    out
}

/// Every configuration: the camera-only shaders and every photon-mapping one.
pub fn all_variants(photons: u64, spp: u32, radius: f32) -> Vec<Variant> {
    let mut all = camera_only(spp);
    all.extend(photon_variants(photons, spp, radius));
    all
}

/// No NaN or infinite pixel and no negative channel (radiance is never negative; the
/// antiphoton estimate is clamped at 0), and no sample that was **made** non-finite or
/// negative either: the pixel loops drop a non-finite sample and clamp a negative one
/// before it reaches the film (counters `nonfinite_samples`, `clamped_estimates`), so the
/// film alone would look sane even if every sample were NaN. Only the signed estimators
/// (variants whose name says `antiphoton`) may clamp.
pub fn assert_sane(out: &RunOutcome, what: &str) {
    let dropped = counter(out, "nonfinite_samples");
    assert_eq!(dropped, 0, "{what}: {dropped} camera samples came out NaN or infinite (dropped before the film)");
    let clamped = counter(out, "clamped_estimates");
    assert!(clamped == 0 || what.contains("antiphoton"), "{what}: {clamped} estimates came out negative without antiphotons");
    let (nan, inf) = out.film.count_nan_inf();
    assert_eq!((nan, inf), (0, 0), "{what}: {nan} NaN and {inf} Inf pixels");
    let min = out.film.pixels.iter().fold(f32::INFINITY, |m, p| m.min(p.min_element()));
    assert!(min >= 0.0, "{what}: negative pixel {min}");
    assert_eq!(out.report.image.nan_pixels + out.report.image.inf_pixels, 0, "{what}: report counts non-finite pixels");
}

/// The largest pixel value (any channel).
pub fn max_pixel(out: &RunOutcome) -> f32 {
    out.film.pixels.iter().fold(0.0f32, |m, p| m.max(p.max_element()))
}

/// The image mean over channels.
pub fn mean(out: &RunOutcome) -> f64 {
    let m = out.film.mean();
    (m.x as f64 + m.y as f64 + m.z as f64) / 3.0
}

/// A counter of the run's report (0 when absent).
pub fn counter(out: &RunOutcome, name: &str) -> u64 {
    out.report.counters.get(name).copied().unwrap_or(0)
}

/// A grey Lambertian material that may emit.
pub fn grey(name: &str, albedo: f32, le: f32) -> MaterialDesc {
    MaterialDesc {
        name: name.into(),
        diffuse: Albedo::Constant(Vec3::splat(albedo)),
        reflective: Vec3::ZERO,
        roughness: 0.0,
        emitted: Vec3::splat(le),
        ..MaterialDesc::default()
    }
}

/// A closed icosphere of radius `r` around `c` whose faces point **outward** (an
/// emitter seen from outside): [`super::icosphere_inward`] with the winding reversed.
pub fn icosphere_outward(c: Vec3, r: f32, levels: u32, material: u32) -> Vec<TriangleDesc> {
    super::icosphere_inward(r, levels, material)
        .into_iter()
        .map(|t| TriangleDesc { p: [t.p[0] + c, t.p[2] + c, t.p[1] + c], uv: [Vec2::ZERO; 3], material, two_sided: false, normals: None })
        .collect()
}

/// The scene scaled about the origin by `s`: every triangle, sphere, ring and the camera.
/// Emitted radiance is kept, so every radiance in the scene is unchanged (a light's power
/// Φ = π·A·Le grows like s² with its area, irradiance E = Φ/A stays; see extreme_scale.rs).
pub fn scaled(mut d: SceneDesc, s: f32) -> SceneDesc {
    for t in &mut d.triangles {
        for p in &mut t.p {
            *p *= s;
        }
    }
    for sp in &mut d.spheres {
        sp.center *= s;
        sp.radius *= s;
    }
    for r in &mut d.rings {
        r.center *= s;
        r.height *= s;
        r.r_in *= s;
        r.r_out *= s;
    }
    d.camera.position *= s;
    d.camera.look_at *= s;
    if let Projection::Orthographic { size } = &mut d.camera.projection {
        *size *= s;
    }
    d
}

/// A diffuse sphere of albedo ρ (radius 1, 1280 faces, normals in) with an
/// outward-emitting sphere light of radius `light_r` (320 faces, albedo 0, radiance `le`)
/// at its centre; the camera at z = −0.5 looks at the far wall, away from the light.
pub fn integrating_sphere(rho: f32, le: f32, light_r: f32) -> SceneDesc {
    let mut tris = super::icosphere_inward(1.0, 3, 0);
    tris.extend(icosphere_outward(Vec3::ZERO, light_r, 2, 1));
    SceneDesc {
        name: "integrating_sphere".into(),
        materials: vec![grey("wall", rho, 0.0), grey("light", 0.0, le)],
        triangles: tris,
        camera: CameraDesc {
            position: Vec3::new(0.0, 0.0, -0.5),
            look_at: Vec3::new(0.1, -0.1, -1.0),
            up: Vec3::Y,
            projection: Projection::Perspective { fov_deg: 60.0 },
        },
        background: Vec3::ZERO,
        ..Default::default()
    }
}

/// Total area of the triangles of one material.
pub fn area(tris: &[TriangleDesc], material: u32) -> f64 {
    tris.iter().filter(|t| t.material == material).map(|t| 0.5 * (t.p[1] - t.p[0]).cross(t.p[2] - t.p[0]).length() as f64).sum()
}

/// The wall radiance of [`integrating_sphere`] (integrating-sphere theory: Goebel 1967,
/// "Generalized integrating-sphere theory", Applied Optics 6(1) 125–128).
///
/// The light emits Φ = π·A_l·Le (a Lambertian emitter). All of it reaches the wall (the
/// light is convex), so the first-hit irradiance averaged over the wall is E₀ = Φ/A_w
/// (= Φ/(4πR²) for a true sphere; the facet area sum A_w keeps this exact on average for
/// the faceted one). Inside a sphere the form factor from any diffuse element to any other
/// is dA/(4πR²), independent of both positions, so every reflected watt spreads uniformly
/// over the wall, except the fraction f = (r/R)² (the form factor from the wall to the
/// central black sphere of radius r, the same from every wall point) the light absorbs.
/// The irradiance is then uniform after the first bounce and the series
/// E = E₀(1 + ρ(1−f) + ρ²(1−f)² + …) = E₀/(1 − ρ(1−f)) sums every interreflection; the
/// radiance leaving the Lambertian wall is L = ρE/π = ρΦ / (π·A_w·(1 − ρ(1−f))).
/// `f` is passed in (0 neglects the light's absorption).
pub fn integrating_sphere_radiance(desc: &SceneDesc, rho: f32, le: f32, f: f64) -> f64 {
    let phi = std::f64::consts::PI * area(&desc.triangles, 1) * le as f64;
    let e0 = phi / area(&desc.triangles, 0);
    rho as f64 * e0 / (std::f64::consts::PI * (1.0 - rho as f64 * (1.0 - f)))
}
