//! Helpers of the extreme-case suite (`tests/extreme_*.rs`): the list of every shading,
//! photon, tree, gather, cache and shadow-test configuration a case is rendered with, and
//! the checks every render must pass (no NaN/Inf pixel, no negative radiance).
#![allow(dead_code)]
use glam::{Vec2, Vec3};
use photonlab::ecs::SuiteBudget;
use photonlab::experiment::Stages;
use photonlab::run::RunOutcome;
use photonlab::scene::{Albedo, CameraDesc, MaterialDesc, Projection, Scene, SceneDesc, TriangleDesc};

/// One pipeline configuration: a short name for failure messages, its `stages` RON and
/// any other experiment fields (`extra`, e.g. `direct_light: ratio`), the slot and
/// variant it was made for, and what that variant's shader does with photons.
#[derive(Clone, Debug)]
pub struct Variant {
    pub name: String,
    pub stages: String,
    pub extra: String,
    pub slot: &'static str,
    pub variant: &'static str,
    /// The configuration estimates with photons (reads a map or casts its own).
    pub photon_based: bool,
    /// Its shader casts its own photons (the photon stages are left out).
    pub casts_own_photons: bool,
    /// The stages themselves.
    pub config: Stages,
}

impl Variant {
    /// Is this the configuration made for `variant` of `slot`?
    pub fn is(&self, slot: &str, variant: &str) -> bool {
        self.slot == slot && self.variant == variant
    }
    /// Why the variant this configuration was made for sits out of `suite`, if it does.
    pub fn sits_out(&self, suite: photonlab::ecs::Suite) -> Option<&'static str> {
        self.config.slots().iter().find(|s| s.slot == self.slot).and_then(|s| s.system.sits_out(suite))
    }
}

/// The other slots' settings under which each slot's variants are tested: a slot's work
/// must show in the image (a shadow test needs shadow photons and a shader that asks it;
/// a tree, a gather or a cache needs a shader that reads the maps). Each entry is
/// (label, `--set` overrides); one configuration per entry per variant.
fn contexts(slot: &str) -> Vec<(&'static str, Vec<&'static str>)> {
    let pdv = ("photon_direct_vis", vec!["shade=photon_direct_vis"]);
    let fg = ("final_gather", vec!["shade=final_gather"]);
    match slot {
        "photons" | "cache" => vec![pdv, fg],
        "shadow_photons" => vec![("full", vec!["shadow_test=full", "shade=photon_direct_vis"])],
        "shadow_test" => {
            vec![("", vec!["shadow_photons=all_hits", "shade=photon_direct_vis"]), ("antiphoton", vec!["photons=antiphoton", "shade=photon_direct_vis"])]
        }
        "shade" => vec![("", vec![])],
        _ => vec![pdv],
    }
}

/// Every registered variant of every slot (from the registry, so a new variant is in the
/// suites the moment it is registered), each in its slot's [`contexts`], at `budget`,
/// plus a few configurations that are not a slot's variant (the ratio estimator, radiance
/// photons with indirect entries). Identical configurations appear once. The `off`
/// variants are the absence of their slot's work, covered by the plan's own tests.
pub fn variants(budget: &SuiteBudget) -> Vec<Variant> {
    let probe = Scene::build(super::furnace(0.5, 1.0));
    let mut out: Vec<Variant> = Vec::new();
    let mut push = |v: Variant| {
        if !out.iter().any(|o| o.stages == v.stages && o.extra == v.extra) {
            out.push(v);
        }
    };
    let make = |slot: &'static str, variant: &'static str, label: &str, sets: &[&'static str], extra: &str| -> Variant {
        // Variants first, then the budget on every slot, then single parameters.
        let mut stages = Stages::default();
        let split = |s: &'static str| {
            let (k, v) = s.split_once('=').unwrap_or((s, ""));
            match k.split_once('.') {
                Some((k, f)) => (k, Some(f), v),
                None => (k, None, v),
            }
        };
        for &(k, field, v) in sets.iter().map(|s| split(s)).filter(|s| s.1.is_none()).collect::<Vec<_>>().iter() {
            stages.set(k, field, v).unwrap_or_else(|e| panic!("context `{k}={v}`: {e:#}"));
        }
        stages.set(slot, None, variant).unwrap_or_else(|e| panic!("{slot}={variant}: {e:#}"));
        for s in Stages::SLOTS {
            if let Some(sys) = stages.system_mut(s) {
                sys.set_budget(budget);
            }
        }
        for &(k, field, v) in sets.iter().map(|s| split(s)).filter(|s| s.1.is_some()).collect::<Vec<_>>().iter() {
            stages.set(k, field, v).unwrap_or_else(|e| panic!("context `{k}.{field:?}={v}`: {e:#}"));
        }
        let text = stages.slots().iter().map(|s| format!("{}: {}{}", s.slot, s.variant, s.params)).collect::<Vec<_>>().join(", ");
        let shade = stages.shade.system().capabilities(&probe);
        let name = if label.is_empty() { format!("{slot}={variant}") } else { format!("{slot}={variant}/{label}") };
        let (photon_based, casts_own_photons) = (shade.reads_maps.any() || shade.casts_own_photons, shade.casts_own_photons);
        Variant { name, stages: text, extra: extra.into(), slot, variant, photon_based, casts_own_photons, config: stages }
    };
    for &slot in Stages::SLOTS {
        for &variant in Stages::variants_of(slot).unwrap_or(&[]) {
            if variant == "off" {
                continue;
            }
            for (label, sets) in contexts(slot) {
                push(make(slot, variant, label, &sets, ""));
            }
        }
    }
    // The ratio estimator's closed form (Lambert's formula, horizon clipping) alone, with
    // a shadow test that skips the rays of lit points, and with its visible fraction
    // filtered over neighbouring pixels (Heitz et al. §5).
    let ratio = "direct_light: ratio";
    push(make("shade", "photon_direct_vis", "ratio", &[], ratio));
    push(make("shadow_test", "full", "ratio", &["shadow_photons=all_hits", "shade=photon_direct_vis"], ratio));
    push(make("shade", "photon_direct_vis", "ratio_filter", &["shade.shadow_samples=1", "shade.ratio_filter=2"], ratio));
    // Radiance photons holding indirect light only (the default experiment's cache).
    for shade in ["photon_direct_vis", "final_gather"] {
        let set: &'static str = if shade == "final_gather" { "shade=final_gather" } else { "shade=photon_direct_vis" };
        let v = make("cache", "radiance_photons", "", &[set, "cache.indirect_entries=true"], "");
        push(Variant { name: format!("cache=radiance_photons(indirect_entries)/{shade}"), ..v });
    }
    out
}

/// A budget of `photons` per map and `spp` camera samples, radii scaled by `scale`.
pub fn budget(photons: u64, spp: u32, scale: f32) -> SuiteBudget {
    SuiteBudget { photons, caustic_photons: photons, spp, scale }
}

/// The configurations whose shader reads no photon map: emission and direct light only
/// (`direct`) and the path tracer.
pub fn camera_only(spp: u32) -> Vec<Variant> {
    variants(&budget(1, spp, 1.0)).into_iter().filter(|v| !v.photon_based).collect()
}

/// Every photon-mapping configuration with `photons` photons per map (left out by the
/// plan where the scene has no use for a map). `radius` scales fixed radii in scene units
/// for scaled scenes.
pub fn photon_variants(photons: u64, spp: u32, radius: f32) -> Vec<Variant> {
    variants(&budget(photons, spp, radius)).into_iter().filter(|v| v.photon_based).collect()
}

/// Every configuration: the camera-only shaders and every photon-mapping one.
pub fn all_variants(photons: u64, spp: u32, radius: f32) -> Vec<Variant> {
    variants(&budget(photons, spp, radius))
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
