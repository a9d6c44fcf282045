//! What every photon-casting variant shares: when casting is needed at all (asked of the
//! other slots' capabilities), which parts of it a scene does not need, the default
//! photon budgets, and the memory estimate a cast is refused by.
use crate::ecs::PlanContext;
use crate::scene::Scene;

/// Photons emitted for the global map by default.
pub const DEFAULT_GLOBAL_PHOTONS: u64 = 200_000;
/// Photons emitted for the caustic map by default.
pub const DEFAULT_CAUSTIC_PHOTONS: u64 = 100_000;
/// Bounces after which a photon path is cut by default (Russian roulette ends most
/// paths far earlier).
pub const DEFAULT_MAX_BOUNCES: u32 = 16;

/// Why the caustic map is left out of a scene whose specular surfaces no light can reach.
pub const CAUSTIC_UNREACHABLE: &str =
    "no specular surface can be lit straight from a light (every mirror/glossy primitive lies behind all one-sided lights): no caustic paths";

/// Peak bytes per stored photon, for the memory budget: the 36-B store photon, the
/// trees' nodes, and (amortised) one batch of photon entities and two of landings
/// (measured 79–96 B per stored photon at 4–42 M photons, `peak_bytes_per_photon`).
pub const BYTES_PER_STORED_PHOTON: u64 = 96;

/// Why a casting variant has nothing to do for this scene and plan, if it has not.
pub fn skip_reason(ctx: &PlanContext) -> Option<String> {
    if ctx.scene.lights.is_empty() {
        return Some("the scene has no emissive face: no photons to cast".into());
    }
    if !ctx.scene.features.has_diffuse {
        return Some("the scene has no diffuse surface: photons would never be stored".into());
    }
    let shade = ctx.caps("shade");
    if shade.casts_own_photons {
        return Some(format!("shade variant `{}` casts its own photons in every pass and reads no photon map", ctx.name_of("shade")));
    }
    if !ctx.photon_maps_wanted() {
        let why = if shade.consults_shadow_test { format!(" and shadow_test `{}` reads no shadow photons", ctx.name_of("shadow_test")) } else { String::new() };
        return Some(format!("shade variant `{}` reads no photon map for this scene{why}", ctx.name_of("shade")));
    }
    None
}

/// The caustic map's part of a cast of `caustic_count` photons that the scene does not
/// need, with the reason.
pub fn partial_skips(caustic_count: u64, ctx: &PlanContext) -> Vec<(String, String)> {
    if caustic_count > 0 && !ctx.scene.features.has_specular {
        vec![("caustic map".into(), "no specular surface in the scene: no caustic paths".into())]
    } else if caustic_count > 0 && !ctx.scene.features.caustic_reachable {
        vec![("caustic map".into(), CAUSTIC_UNREACHABLE.into())]
    } else {
        Vec::new()
    }
}

/// Expected stored photons per emitted photon: about 1/(1 − ρ) for a closed scene of
/// mean reflectance ρ, capped by the bounce limit.
pub fn expected_stores(scene: &Scene, max_bounces: u32) -> f64 {
    let rho = scene.materials.iter().map(|m| (m.reflective.element_sum() / 3.0) as f64 + 0.5).fold(0.5f64, f64::max).min(0.95);
    (1.0 / (1.0 - rho)).min(max_bounces as f64 + 1.0)
}
