//! Photon gathers for density estimation (the `gather` step of shading): which photons
//! enter one estimate, and over what radius.
pub mod knn;
pub mod radius_grow;
