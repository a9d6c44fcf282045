//! Resources: shared, read-mostly data of a run.
use crate::film::Film;
use crate::scene::Scene;
use bevy_ecs::prelude::*;
use std::collections::BTreeMap;
use std::sync::Arc;

/// The scene and its BVH, shared read-only by every stage.
#[derive(Resource, Clone)]
pub struct SceneRes(pub Arc<Scene>);

/// Run-wide settings.
#[derive(Resource, Clone, Debug)]
pub struct RunSettings {
    pub width: u32,
    pub height: u32,
    pub seed: u64,
    /// Threads of the rayon pool this run owns.
    pub threads: usize,
    /// Refuse photon casting whose estimated memory exceeds this many bytes.
    pub memory_budget_bytes: u64,
    /// Show progress bars (a TTY and not in tests).
    pub progress: bool,
}

/// Named counters for the report (`camera_rays`, `shadow_rays`, ...).
#[derive(Resource, Clone, Debug, Default)]
pub struct Counters(pub BTreeMap<String, u64>);

impl Counters {
    pub fn add(&mut self, name: &str, n: u64) {
        *self.0.entry(name.to_string()).or_insert(0) += n;
    }
    pub fn get(&self, name: &str) -> u64 {
        self.0.get(name).copied().unwrap_or(0)
    }
}

/// Bytes used by each data structure (`bvh`, `photons_global`, ...).
#[derive(Resource, Clone, Debug, Default)]
pub struct MemoryUsage(pub BTreeMap<String, u64>);

impl MemoryUsage {
    pub fn set(&mut self, name: &str, bytes: u64) {
        self.0.insert(name.to_string(), bytes);
    }
}

/// The image the output stage assembles from the pixels' radiance.
#[derive(Resource, Clone, Debug)]
pub struct FilmRes(pub Film);

/// Extra pictures a stage was asked to write beside the render (name → image).
#[derive(Resource, Clone, Debug, Default)]
pub struct DebugImages(pub Vec<(String, Film)>);

/// Which debug pictures the experiment asked for.
#[derive(Resource, Clone, Debug, Default)]
pub struct DebugRequests(pub Vec<String>);

impl DebugRequests {
    pub fn wants(&self, name: &str) -> bool {
        self.0.iter().any(|n| n == name)
    }
}

/// Errors raised inside systems; the pipeline stops after the stage that raised one.
#[derive(Resource, Debug, Default)]
pub struct StageErrors(pub Vec<String>);

/// Messages for the run report (what a stage noticed: clamping, fallbacks, ...).
#[derive(Resource, Debug, Default)]
pub struct Notes(pub Vec<String>);

/// The global photon pass a `photons` variant casts, for stages that follow its light
/// rays (shadow photons re-emit the same photons from the same random streams).
#[derive(Resource, Clone, Copy, Debug)]
pub struct GlobalPass {
    /// Photons emitted for the global map.
    pub count: u64,
    /// The global map keeps the photons arriving straight from a light.
    pub store_direct: bool,
}

/// What the chosen shader reads from the photon maps, for the stages that prepare them
/// (a radiance-photon cache computes only what is read).
#[derive(Resource, Clone, Copy, Debug, Default)]
pub struct ShaderReads(pub crate::ecs::MapReads);
