//! The cache stage: between photon casting and the photon tree, variants that shrink
//! the global map by merging photons (the seed's §3.3 and Ward's averaging) or that
//! precompute radiance photons for shading (Christensen 1999).
pub mod merge_average;
pub mod merge_grid;
pub mod merge_pass;
pub mod merge_sum;
pub mod radiance_photons;
