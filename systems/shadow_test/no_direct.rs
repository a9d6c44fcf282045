//! `no_direct`: the seed's memory-saving test (§3.2, Figure 4): no direct photons are
//! stored, so a light is taken as visible where its shadow photons are fewer than
//! `threshold` of the photons gathered (its shadow photons and the global map's indirect
//! photons: the kNN radius grows to take in indirect photons where direct ones would
//! have been); everywhere else shadow rays are cast. Never classifies a point as
//! shadowed, so it saves fewer rays than `full`.
use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ecs::{Capabilities, PlanContext, StageSystem};
use crate::render::shadow_classify::{ShadowTest, ShadowTestMode};

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Lit when shadow photons < `threshold` × photons gathered (seed: 1/4; default 0.1).
    pub threshold: f32,
}

/// Why 0.1 and not the seed's 1/4: the fraction of shadow photons among the photons
/// gathered depends on how many indirect photons the global map holds, i.e. on the
/// photon Russian roulette. The seed's roulette (and an earlier one of ours) used the
/// mean reflectance; the power-weighted roulette of Jensen 2001 Eqs. 5.9–5.10 (which
/// fixed colour blotches, `render::photon_trace::roulette_probabilities`) keeps more
/// indirect photons, which dilutes the shadow photons, and at 1/4 the test then called
/// almost every penumbra point lit: Cornell mirror relMSE +15 % over `off` (12,725
/// shadow rays, 2,732 penumbra point·lights). At 0.1: +0.6 % (110,778 rays, 9.4x fewer
/// than `off`); Cornell diffuse +0.5 % (106,593, 9.9x fewer); the ring's error is
/// unchanged at either (727k rays vs 687k). Measured with the seed's Table 2 settings
/// (`experiments/paper/table2_shadow_photons.ron`, docs/shadow_photons.md).
pub const DEFAULT_THRESHOLD: f32 = 0.1;

impl Default for Params {
    fn default() -> Self {
        Params { threshold: DEFAULT_THRESHOLD }
    }
}

impl StageSystem for Params {
    fn capabilities(&self, _scene: &crate::scene::Scene) -> Capabilities {
        Capabilities { reads_shadow_photons: true, ..Default::default() }
    }
    fn skip_reason(&self, ctx: &PlanContext) -> Option<String> {
        if !(self.threshold.is_finite() && (0.0..=1.0).contains(&self.threshold)) {
            return Some(format!("threshold {} is outside 0..=1: shadow rays everywhere", self.threshold));
        }
        crate::render::shadow_classify::shadow_test_skip_reason(ctx)
    }
    fn install(&self, world: &mut World, _schedule: &mut Schedule) {
        world.insert_resource(ShadowTest { mode: ShadowTestMode::NoDirect, threshold: self.threshold });
    }
}
