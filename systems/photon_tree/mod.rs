//! Photon-map kd-tree builders (the `photon_tree` stage). Each variant takes the
//! photons by value and returns a tree that stores them in its own order.
pub mod hash_grid;
pub mod left_balanced;
pub mod median;
pub mod midpoint;
