//! Materials and lights.
//!
//! The seed's material (docs/seed_format.md) is BRDF = kd/π + ks·δ(mirror): a Lambertian lobe plus a
//! mirror lobe, the mirror made glossy by `roughness`. [`Bsdf`] is that BRDF evaluated at
//! one surface point (texture looked up).
pub mod bsdf;
pub mod light;
pub mod light_polygon;

pub use bsdf::{Bsdf, BsdfSample, Lobe};
pub use light::{LightSample, Lights};

use glam::Vec3;

/// Relative luminance of linear sRGB (ITU-R BT.709 weights).
#[inline]
pub fn luminance(c: Vec3) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// The normalised-Phong exponent for the seed's `roughness` X.
///
/// The seed jitters the mirror direction inside a cube of side X. We replace that with a
/// normalised Phong lobe around the mirror direction whose angular spread matches: the
/// Beckmann–Phong correspondence n = 2/α² − 2 (Walter et al. 2007, §5.2) with α = X.
/// X → 0 gives n → ∞, the mirror. Exponents are capped at 1e6 and floored at 0.
pub fn phong_exponent(roughness: f32) -> Option<f32> {
    if !(roughness > 1e-4) {
        return None; // a perfect mirror
    }
    Some((2.0 / (roughness * roughness) - 2.0).clamp(0.0, 1e6))
}
