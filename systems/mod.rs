//! The swappable algorithm systems, one folder per stage and one file per variant.
//! `registry.rs` names them for experiments.
pub mod cache;
pub mod camera_hits;
pub mod gather;
pub mod photon_tree;
pub mod photons;
pub mod registry;
pub mod shade;
pub mod shadow_photons;
pub mod shadow_test;
