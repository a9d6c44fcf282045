//! Scenes: loaders for each format into a [`SceneDesc`], and the built [`Scene`] that
//! rendering reads.
pub mod build;
pub mod camera;
pub mod desc;
pub mod light_desc;
pub mod load;
pub mod mitsuba;
pub mod mitsuba_export;
pub mod needs;
pub mod obj;
pub mod ron_scene;
pub mod seed;
pub mod surface;
pub mod texture_io;

pub use build::{Scene, SceneFeatures};
pub use camera::Camera;
pub use desc::*;
pub use load::{SceneFormat, detect_format, load_scene};
