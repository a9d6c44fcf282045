//! Scenes: loaders for each format into a [`SceneDesc`], and the built [`Scene`] that
//! rendering reads.
pub mod desc;
pub use desc::*;
