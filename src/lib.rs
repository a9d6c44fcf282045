//! photonlab: a framework for photon-mapping research.
pub mod scene;
