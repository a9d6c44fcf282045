//! Photons stage: casting photons from the lights into `Photon` entities.
pub mod antiphoton;
pub mod standard;
