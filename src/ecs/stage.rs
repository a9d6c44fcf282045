//! Stages, in their fixed order, and the trait every stage variant implements.
use crate::scene::Scene;
use bevy_ecs::prelude::*;
use serde::Serialize;

/// The pipeline's stages, in the order they run. Data only moves forward: a stage reads
/// what earlier stages wrote (components, resources) and never calls another stage.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    Setup,
    Photons,
    ShadowPhotons,
    Cache,
    PhotonTree,
    CameraHits,
    Shade,
    Output,
}

impl Stage {
    pub const ORDER: [Stage; 8] =
        [Stage::Setup, Stage::Photons, Stage::ShadowPhotons, Stage::Cache, Stage::PhotonTree, Stage::CameraHits, Stage::Shade, Stage::Output];

    pub fn name(self) -> &'static str {
        match self {
            Stage::Setup => "setup",
            Stage::Photons => "photons",
            Stage::ShadowPhotons => "shadow_photons",
            Stage::Cache => "cache",
            Stage::PhotonTree => "photon_tree",
            Stage::CameraHits => "camera_hits",
            Stage::Shade => "shade",
            Stage::Output => "output",
        }
    }
}

/// What a variant may look at when deciding whether it is needed.
pub struct PlanContext<'a> {
    pub scene: &'a Scene,
    /// The chosen variant of every slot: (slot, variant).
    pub chosen: &'a [(&'static str, &'static str)],
    /// Slots already left out of the plan (slots are planned in registry order).
    pub skipped: &'a [&'static str],
}

impl PlanContext<'_> {
    /// The variant chosen for a slot (e.g. `"shade"`), if that slot exists.
    pub fn variant_of(&self, slot: &str) -> Option<&'static str> {
        self.chosen.iter().find(|(s, _)| *s == slot).map(|(_, v)| *v)
    }
    /// Was this slot left out of the plan (turned off, or not needed)?
    pub fn is_skipped(&self, slot: &str) -> bool {
        self.skipped.contains(&slot)
    }
}

/// A stage variant: its parameters (the implementing type, deserialised from the
/// experiment) and how it adds itself to the run.
pub trait StageSystem: Send + Sync {
    /// `Some(reason)` when this variant has nothing to do for this scene and experiment;
    /// the plan then leaves it out and the report lists it with the reason.
    fn skip_reason(&self, _ctx: &PlanContext) -> Option<String> {
        None
    }
    /// Parts of this variant that the scene does not need (what, why): reported as
    /// skipped while the rest runs (e.g. the caustic map of a scene with no mirror).
    fn partial_skips(&self, _ctx: &PlanContext) -> Vec<(String, String)> {
        Vec::new()
    }
    /// Adds the variant's systems to `schedule` (the schedule of its stage) and/or its
    /// resources to `world`.
    fn install(&self, world: &mut World, schedule: &mut Schedule);
}

/// The `off` variant every optional slot has: it does nothing, and the plan reports the
/// slot as skipped ("turned off in the experiment").
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Off {}

impl StageSystem for Off {
    fn skip_reason(&self, _ctx: &PlanContext) -> Option<String> {
        Some("turned off in the experiment".into())
    }
    fn install(&self, _world: &mut World, _schedule: &mut Schedule) {}
}
