//! Shading stage: turns each pixel's camera samples into radiance.
pub mod direct;
pub mod final_gather;
pub mod path;
pub mod photon_direct_vis;
pub mod sppm;
