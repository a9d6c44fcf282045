//! Error metrics against a reference image, and run counters.
pub mod error;
pub mod error_map;
pub mod process_memory;
pub mod report;

pub use error::{ErrorMetrics, compare};
