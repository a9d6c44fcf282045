//! Error metrics against a reference image, and run counters.
pub mod error;
pub mod report;

pub use error::{ErrorMetrics, compare};
