//! Scenes: loaders for each format into a [`SceneDesc`], and the built [`Scene`] that
//! rendering reads.
pub mod build;
pub mod camera;
pub mod desc;
pub mod load;
pub mod seed;

pub use build::{Scene, SceneFeatures};
pub use camera::Camera;
pub use desc::*;
