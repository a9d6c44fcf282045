//! Camera-hits stage: primary rays and their closest hits.
pub mod pinhole;
