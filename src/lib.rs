//! photonlab: a framework for photon-mapping research.
//!
//! `src/` is the framework (ECS world, components, resources, scenes, geometry, BVH,
//! sampling, film, metrics, experiments); `systems/` holds the swappable stage variants
//! and the registry that names them.
pub mod cli;
pub mod ecs;
pub mod error;
pub mod experiment;
pub mod film;
pub mod geometry;
pub mod huge_alloc;
pub mod material;
pub mod metrics;
pub mod photon_map;
pub mod render;
pub mod run;
pub mod sampling;
pub mod scene;
pub mod sweep;
pub mod trace;
pub mod viz;
pub mod warnings;

#[path = "../systems/registry.rs"]
pub mod systems;
