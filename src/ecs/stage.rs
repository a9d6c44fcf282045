//! Stages, in their fixed order, and the trait every stage variant implements.
use crate::scene::Scene;
use bevy_ecs::prelude::*;
use serde::Serialize;

/// The pipeline's stages, in the order they run. Data only moves forward: a stage reads
/// what earlier stages wrote (components, resources) and never calls another stage.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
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

/// The photon maps a variant reads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct MapReads {
    /// The global map (indirect light, and caustics where no caustic map is cast).
    pub global: bool,
    /// Only the first-hit value of the global map is read (no full radiance estimate
    /// at gather-ray hits), so a radiance-photon cache may skip computing the full one.
    pub global_first_hit_only: bool,
    /// The caustic map.
    pub caustic: bool,
}

impl MapReads {
    pub const NONE: MapReads = MapReads { global: false, global_first_hit_only: false, caustic: false };
    pub fn any(self) -> bool {
        self.global || self.caustic
    }
}

/// What a variant says about itself to the planner: what it reads from other stages and
/// what it provides to them. The planner decides which slots a run needs from these
/// answers alone, never from variant names (Mitsuba 3's `BSDFFlags`, pbrt-v4's
/// `BxDFFlags` play the same role for materials). Every field defaults to "no".
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Capabilities {
    /// Photon maps this variant reads (a shader, a cache).
    pub reads_maps: MapReads,
    /// It casts the photons it needs itself (SPPM's per-pass photons): the photon
    /// stages have nothing to do for it.
    pub casts_own_photons: bool,
    /// It asks the shadow-photon test before casting shadow rays.
    pub consults_shadow_test: bool,
    /// A `photons` variant whose global pass's light rays shadow photons can follow.
    pub global_light_rays: bool,
    /// A `photons` variant that stores shadow photons itself while it casts (the
    /// antiphoton deposits behind first hits).
    pub stores_shadow_photons: bool,
    /// A `shadow_test` variant that classifies shading points from shadow photons.
    pub reads_shadow_photons: bool,
}

/// One slot of the plan as the planner sees it: its chosen variant and that variant's
/// answers for this scene.
#[derive(Clone, Copy)]
pub struct ChosenSlot {
    pub slot: &'static str,
    pub variant: &'static str,
    pub capabilities: Capabilities,
}

/// What a variant may look at when deciding whether it is needed.
pub struct PlanContext<'a> {
    pub scene: &'a Scene,
    /// Every slot's chosen variant, with its capabilities.
    pub chosen: &'a [ChosenSlot],
    /// Slots already left out of the plan (slots are planned in registry order).
    pub skipped: &'a [&'static str],
}

impl PlanContext<'_> {
    /// The capabilities of the variant chosen for `slot` (all "no" for an unknown slot).
    pub fn caps(&self, slot: &str) -> Capabilities {
        self.chosen.iter().find(|s| s.slot == slot).map(|s| s.capabilities).unwrap_or_default()
    }
    /// The name of the variant chosen for `slot`, for messages (decisions use [`Self::caps`]).
    pub fn name_of(&self, slot: &str) -> &'static str {
        self.chosen.iter().find(|s| s.slot == slot).map_or("", |s| s.variant)
    }
    /// Was this slot left out of the plan (turned off, or not needed)?
    pub fn is_skipped(&self, slot: &str) -> bool {
        self.skipped.contains(&slot)
    }
    /// Does some slot that is still in the plan read a photon map, or need the photon
    /// pass's light rays for shadow photons that a consulting shader will use?
    pub fn photon_maps_wanted(&self) -> bool {
        let shade = self.caps("shade");
        shade.reads_maps.any() || (shade.consults_shadow_test && self.caps("shadow_test").reads_shadow_photons)
    }
}

/// The shared suites a variant is tested by when its slot's variants are enrolled from
/// the registry (`tests/conformance.rs`, `tests/extreme_*.rs`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Suite {
    /// Closed scenes with a known answer (white furnace, integrating sphere).
    Furnace,
    /// Extreme scales, grazing rays, degenerate input, 0/1 photons.
    Extreme,
    /// The same image at 1 and 2 threads.
    ThreadDeterminism,
}

/// Sizes a suite asks variants to run at, so that each stays small.
#[derive(Clone, Copy, Debug)]
pub struct SuiteBudget {
    /// Photons for the global map (casting variants), or in total (shaders casting their
    /// own).
    pub photons: u64,
    /// Photons for the caustic map.
    pub caustic_photons: u64,
    /// Camera samples per pixel.
    pub spp: u32,
    /// The scene's scale relative to a unit scene: fixed radii in scene units scale by it.
    pub scale: f32,
}

/// A stage variant: its parameters (the implementing type, deserialised from the
/// experiment) and how it adds itself to the run.
pub trait StageSystem: Send + Sync {
    /// What the variant reads and provides, for this scene (see [`Capabilities`]).
    fn capabilities(&self, _scene: &Scene) -> Capabilities {
        Capabilities::default()
    }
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
    /// Light transport of this scene that the variant cannot sample at all (a path
    /// tracer and a point light seen only through glass: L S+ D from a delta light), said
    /// in the report so that a missing caustic is not taken for a converged image.
    fn unsampled_transport(&self, _scene: &Scene) -> Option<String> {
        None
    }
    /// Adds the variant's systems to `schedule` (the schedule of its stage) and/or its
    /// resources to `world`.
    fn install(&self, world: &mut World, schedule: &mut Schedule);
    /// Why the variant cannot take part in a shared suite, if it cannot (said once, here).
    fn sits_out(&self, _suite: Suite) -> Option<&'static str> {
        None
    }
    /// The variant as a photon-tree builder, for the tree conformance suite.
    fn as_tree(&self) -> Option<&dyn crate::render::photon_maps::TreeVariant> {
        None
    }
    /// The variant as a photon gatherer, for the gather conformance suite.
    fn as_gatherer(&self) -> Option<&dyn crate::render::photon_maps::Gatherer> {
        None
    }
    /// Sets the parameters to a suite's budget (photon counts, samples, radii in scene
    /// units); variants without such parameters keep theirs.
    fn set_budget(&mut self, _budget: &SuiteBudget) {}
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
