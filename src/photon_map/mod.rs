//! The photon map as a pure data structure: the compact shading-time photon, the
//! kd-tree query interface every build variant implements, the bounded k-nearest heap
//! and the gather scratch. ECS-free: stages copy photons out of components, build a
//! tree (a `systems/photon_tree/` variant) and query it (a `systems/gather/` variant).
pub mod bounds;
pub mod brute;
pub mod bucket_tree;
pub mod build_point;
pub mod filter;
pub mod gather;
pub mod knn_heap;
pub mod left_balanced_tree;
pub mod nearest_hint;
pub mod octahedral;
pub mod photon;
pub mod photon_array;
pub mod synthetic;
pub mod tree;

/// The checks every tree and gather variant must pass, public so that a variant kept in
/// another crate can be held to them too.
pub mod conformance;

pub use bounds::Bounds;
pub use bucket_tree::{BucketKdTree, KdNode};
pub use build_point::BuildPoint;
pub use filter::PhotonFilter;
pub use gather::{GatherScratch, Gathered};
pub use knn_heap::{KnnHeap, Neighbor};
pub use left_balanced_tree::LeftBalancedTree;
pub use nearest_hint::NearestHint;
pub use photon::MapPhoton;
pub use photon_array::{PhotonArray, PhotonPayload};
pub use tree::{PhotonTree, QueryStats};
