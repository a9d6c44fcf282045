//! photonlab: a framework for photon-mapping research.
pub mod error;
pub mod scene;
