//! Lights other than emissive faces, as scene files describe them: point, spot and
//! directional lights (delta lights: Dirac deltas in position or direction, reached by
//! no ray) and environment lights at infinity, constant or from a lat-long image.
//!
//! Units follow pbrt-v4 and Mitsuba 3: a point or spot light's `intensity` is radiant
//! intensity (W/sr), a directional light's `irradiance` is W/m² on a surface facing it,
//! an environment's `radiance` is W/(m² sr).
use glam::{Mat3, Vec3};

use super::desc::Texture;

/// One light of [`super::SceneDesc::lights`].
#[derive(Clone, Debug, PartialEq)]
pub enum LightDesc {
    /// Isotropic point light.
    Point { position: Vec3, intensity: Vec3 },
    /// Spot light at `position` aimed along `direction` (unit): full `intensity` inside
    /// `beam_width_deg` of the axis, falling off linearly in angle to zero at `cutoff_deg`
    /// (Mitsuba 3's `spot`).
    Spot { position: Vec3, direction: Vec3, intensity: Vec3, cutoff_deg: f32, beam_width_deg: f32 },
    /// Parallel light travelling along `direction` (unit).
    Directional { direction: Vec3, irradiance: Vec3 },
    /// Constant radiance from every direction.
    Environment { radiance: Vec3 },
    /// Radiance from a lat-long image times `scale`. A world direction d is looked up at
    /// the local direction `to_world⁻¹ d` = (x, y, z), y up, at u = ½ + atan2(x, −z)/(2π),
    /// v = acos(y)/π, v = 0 the image's top row (Mitsuba 3's `envmap`).
    EnvironmentMap { image: Texture, scale: f32, to_world: Mat3, source: String },
}

impl LightDesc {
    /// The light's kind as scene files name it.
    pub fn kind(&self) -> &'static str {
        match self {
            LightDesc::Point { .. } => "point",
            LightDesc::Spot { .. } => "spot",
            LightDesc::Directional { .. } => "directional",
            LightDesc::Environment { .. } => "environment",
            LightDesc::EnvironmentMap { .. } => "environment map",
        }
    }

    /// Whether the light is a Dirac delta (no ray can hit it; sampled by one shadow ray).
    pub fn is_delta(&self) -> bool {
        matches!(self, LightDesc::Point { .. } | LightDesc::Spot { .. } | LightDesc::Directional { .. })
    }

    /// Whether the light is at infinity and seen by rays that miss the scene.
    pub fn is_environment(&self) -> bool {
        matches!(self, LightDesc::Environment { .. } | LightDesc::EnvironmentMap { .. })
    }

    /// Range checks, as `(field, message)`.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        let color = |field: &'static str, c: Vec3| {
            if c.is_finite() && c.min_element() >= 0.0 { Ok(()) } else { Err((field, format!("`{field}` must be finite and >= 0, found {c:?}"))) }
        };
        let point = |field: &'static str, p: Vec3| if p.is_finite() { Ok(()) } else { Err((field, format!("`{field}` must be finite, found {p:?}"))) };
        let dir = |field: &'static str, d: Vec3| {
            if d.is_finite() && d.length_squared() > 0.0 { Ok(()) } else { Err((field, format!("`{field}` must be a finite non-zero vector, found {d:?}"))) }
        };
        match self {
            LightDesc::Point { position, intensity } => point("position", *position).and(color("intensity", *intensity)),
            LightDesc::Spot { position, direction, intensity, cutoff_deg, beam_width_deg } => {
                point("position", *position)?;
                dir("direction", *direction)?;
                color("intensity", *intensity)?;
                if !(cutoff_deg.is_finite() && *cutoff_deg > 0.0 && *cutoff_deg <= 180.0) {
                    return Err(("cutoff", format!("`cutoff` must be in (0, 180] degrees, found {cutoff_deg}")));
                }
                if !(beam_width_deg.is_finite() && *beam_width_deg >= 0.0 && beam_width_deg <= cutoff_deg) {
                    return Err(("beam_width", format!("`beam_width` must be in [0, cutoff = {cutoff_deg}] degrees, found {beam_width_deg}")));
                }
                Ok(())
            }
            LightDesc::Directional { direction, irradiance } => dir("direction", *direction).and(color("irradiance", *irradiance)),
            LightDesc::Environment { radiance } => color("radiance", *radiance),
            LightDesc::EnvironmentMap { image, scale, to_world, .. } => {
                if !(scale.is_finite() && *scale >= 0.0) {
                    return Err(("scale", format!("`scale` must be finite and >= 0, found {scale}")));
                }
                if image.width == 0 || image.height == 0 || image.texels.iter().any(|t| !t.is_finite() || t.min_element() < 0.0) {
                    return Err(("map", "the environment image must be non-empty with finite, non-negative texels".into()));
                }
                if !to_world.is_finite() || to_world.determinant().abs() < 1e-6 {
                    return Err(("to_world", "the environment's rotation must be finite and invertible".into()));
                }
                Ok(())
            }
        }
    }
}
