//! `full`: Jensen & Christensen's (1995) test. Direct and shadow photons of each light
//! are counted among the photons gathered near the shading point: only direct photons →
//! the light is visible (added with no shadow ray); only shadow photons → hidden (added
//! as nothing); both → penumbra (the usual shadow rays). Needs the direct photons, which
//! are kept for the test even when the global map does not store them.
use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ecs::{Capabilities, PlanContext, StageSystem};
use crate::render::shadow_classify::{ShadowTest, ShadowTestMode};

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {}

impl StageSystem for Params {
    fn capabilities(&self, _scene: &crate::scene::Scene) -> Capabilities {
        Capabilities { reads_shadow_photons: true, ..Default::default() }
    }
    fn skip_reason(&self, ctx: &PlanContext) -> Option<String> {
        crate::render::shadow_classify::shadow_test_skip_reason(ctx)
    }
    fn install(&self, world: &mut World, _schedule: &mut Schedule) {
        world.insert_resource(ShadowTest { mode: ShadowTestMode::Full, threshold: 0.0 });
    }
}
