//! Error metrics against a reference image (RMSE, relMSE, FLIP, SSIM, error maps), and
//! run counters.
pub mod error;
pub mod error_map;
pub mod flip;
pub mod perceptual;
pub mod process_memory;
pub mod report;
pub mod ssim;

pub use error::{ErrorMetrics, compare};
