//! photonlab: a framework for photon-mapping research.
pub mod photon_map;
pub mod scene;
#[path = "../systems/mod.rs"]
pub mod systems;
