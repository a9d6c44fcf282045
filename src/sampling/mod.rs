//! Random numbers and the warps that turn them into directions and points.
//!
//! Every random decision is drawn from a stream keyed by *what* is being sampled (pixel and
//! sample index, photon index, ...), never from a shared generator, so results do not depend
//! on the thread count or on scheduling.
pub mod distribution;
pub mod rng;
pub mod spherical_triangle;
pub mod warp;

pub use rng::{Rng, StreamKey};
pub use warp::*;
