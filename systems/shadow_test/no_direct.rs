//! `no_direct`: the seed's memory-saving test (§3.2, Figure 4): no direct photons are
//! stored, so a light is taken as visible where its shadow photons are fewer than
//! `threshold` of the photons gathered (its shadow photons and the global map's indirect
//! photons: the kNN radius grows to take in indirect photons where direct ones would
//! have been); everywhere else shadow rays are cast. Never classifies a point as
//! shadowed, so it saves fewer rays than `full`.
use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ecs::{PlanContext, StageSystem};
use crate::render::shadow_classify::{ShadowTest, ShadowTestMode};

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Lit when shadow photons < `threshold` × photons gathered (seed: 1/4).
    pub threshold: f32,
}

impl Default for Params {
    fn default() -> Self {
        Params { threshold: 0.25 }
    }
}

impl StageSystem for Params {
    fn skip_reason(&self, ctx: &PlanContext) -> Option<String> {
        if !(self.threshold.is_finite() && (0.0..=1.0).contains(&self.threshold)) {
            return Some(format!("threshold {} is outside 0..=1: shadow rays everywhere", self.threshold));
        }
        super::skip_reason(ctx)
    }
    fn install(&self, world: &mut World, _schedule: &mut Schedule) {
        world.insert_resource(ShadowTest { mode: ShadowTestMode::NoDirect, threshold: self.threshold });
    }
}
