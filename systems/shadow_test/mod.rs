//! The shadow-photon test the shading stage applies per light before casting shadow rays
//! (Jensen & Christensen 1995; seed §3.2). The classification itself is shared light
//! transport: [`crate::render::shadow_classify`]; these variants choose it.
pub mod full;
pub mod no_direct;

use crate::ecs::PlanContext;

/// Why a test has nothing to classify with, if it has not.
pub fn skip_reason(ctx: &PlanContext) -> Option<String> {
    // Antiphoton casting stores its own shadow photons (the deposits behind first hits).
    if ctx.is_skipped("shadow_photons") && !(ctx.variant_of("photons") == Some("antiphoton") && !ctx.is_skipped("photons")) {
        return Some("no shadow photons are cast (the shadow_photons stage is left out): shadow rays everywhere".into());
    }
    shade_reason(ctx)
}

/// Why the chosen shading variant would ignore the test, if it would.
pub fn shade_reason(ctx: &PlanContext) -> Option<String> {
    match ctx.variant_of("shade") {
        Some("photon_direct_vis") | Some("final_gather") => None,
        other => Some(format!("shade variant `{}` does not consult the shadow test", other.unwrap_or(""))),
    }
}
