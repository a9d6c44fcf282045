//! The `lights: [...]` section of a RON scene: lights other than emissive faces, each a
//! [`LightDesc`] (units as pbrt-v4 and Mitsuba 3: intensity W/sr, irradiance W/m²,
//! radiance W/(m² sr); angles in degrees).
//!
//! ```ron
//! lights: [
//!   point(position: (0, 3, 0), intensity: (10, 10, 10)),
//!   spot(position: (0, 3, 0), look_at: (0, 0, 0), intensity: (50, 50, 50), cutoff: 20, beam_width: 15),
//!   directional(direction: (0, -1, -0.5), irradiance: (2, 2, 2)),   // the way the light travels
//!   environment(radiance: (0.1, 0.1, 0.1)),
//!   environment(map: "sky.exr", scale: 1.0, transform: (rotate_y_deg: 90)),
//! ]
//! ```
use std::path::Path;

use glam::{Mat3, Quat, Vec3};
use serde::Deserialize;

use crate::scene::desc::LightDesc;

/// One entry of `lights: [...]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum LightSpec {
    /// An isotropic point light of radiant `intensity` (W/sr, linear RGB).
    Point { position: Vec3, intensity: Vec3 },
    /// A spot light at `position` aimed at `look_at`: full `intensity` within `beam_width`
    /// degrees of its axis, falling linearly in angle to 0 at `cutoff` (Mitsuba 3's
    /// `spot`). Defaults: cutoff 20°, beam_width ¾ of the cutoff (as Mitsuba).
    Spot {
        position: Vec3,
        look_at: Vec3,
        intensity: Vec3,
        #[serde(default = "default_cutoff")]
        cutoff: f32,
        #[serde(default)]
        beam_width: Option<f32>,
    },
    /// Parallel light travelling along `direction` with `irradiance` (W/m² on a surface
    /// facing it).
    Directional { direction: Vec3, irradiance: Vec3 },
    /// Light from infinitely far away: a constant `radiance`, or a lat-long OpenEXR `map`
    /// (Mitsuba 3's `envmap` layout) times `scale`, turned by `transform`.
    Environment {
        #[serde(default)]
        radiance: Option<Vec3>,
        #[serde(default)]
        map: Option<String>,
        #[serde(default)]
        scale: Option<f32>,
        #[serde(default)]
        transform: Option<RotationSpec>,
    },
}

fn default_cutoff() -> f32 {
    20.0
}

/// `transform: (...)` of an environment map: rotations only (degrees, right-handed),
/// applied about x, then y, then z.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RotationSpec {
    pub rotate_x_deg: f32,
    pub rotate_y_deg: f32,
    pub rotate_z_deg: f32,
}

impl RotationSpec {
    /// `Rz · Ry · Rx`, as [`super::TransformSpec::to_affine`] turns shapes.
    pub fn to_mat3(&self) -> Mat3 {
        Mat3::from_quat(
            Quat::from_rotation_z(self.rotate_z_deg.to_radians())
                * Quat::from_rotation_y(self.rotate_y_deg.to_radians())
                * Quat::from_rotation_x(self.rotate_x_deg.to_radians()),
        )
    }
}

impl LightSpec {
    /// The light, with its map (if any) read from `base_dir`; errors are `(field,
    /// message)` naming the field as written in the file.
    pub(super) fn to_desc(&self, base_dir: &Path) -> Result<LightDesc, (&'static str, String)> {
        let light = match self {
            LightSpec::Point { position, intensity } => LightDesc::Point { position: *position, intensity: *intensity },
            LightSpec::Spot { position, look_at, intensity, cutoff, beam_width } => {
                let axis = *look_at - *position;
                if !(axis.is_finite() && axis.length_squared() > 0.0) {
                    return Err(("look_at", format!("`look_at` must be finite and differ from `position`, found {look_at:?}")));
                }
                LightDesc::Spot {
                    position: *position,
                    direction: axis.normalize(),
                    intensity: *intensity,
                    cutoff_deg: *cutoff,
                    beam_width_deg: beam_width.unwrap_or(0.75 * cutoff),
                }
            }
            LightSpec::Directional { direction, irradiance } => {
                if !(direction.is_finite() && direction.length_squared() > 0.0) {
                    return Err(("direction", format!("`direction` must be a finite non-zero vector, found {direction:?}")));
                }
                LightDesc::Directional { direction: direction.normalize(), irradiance: *irradiance }
            }
            LightSpec::Environment { radiance, map, scale, transform } => match (radiance, map) {
                (Some(radiance), None) => {
                    for (field, given) in [("scale", scale.is_some()), ("transform", transform.is_some())] {
                        if given {
                            return Err((field, format!("`{field}` applies to an environment `map`, not to a constant `radiance`")));
                        }
                    }
                    LightDesc::Environment { radiance: *radiance }
                }
                (None, Some(map)) => LightDesc::EnvironmentMap {
                    image: load_map(&base_dir.join(map), map).map_err(|e| ("map", e))?,
                    scale: scale.unwrap_or(1.0),
                    to_world: transform.clone().unwrap_or_default().to_mat3(),
                    source: base_dir.join(map).display().to_string(),
                },
                (Some(_), Some(_)) => return Err(("map", "give `radiance` or `map`, not both".into())),
                (None, None) => return Err(("", "an environment needs `radiance: (r, g, b)` or `map: \"file.exr\"`".into())),
            },
        };
        light.check().map_err(|(field, msg)| {
            let field = match (field, self) {
                ("direction", LightSpec::Spot { .. }) => "look_at",
                ("to_world", _) => "transform",
                (f, _) => f,
            };
            (field, msg)
        })?;
        Ok(light)
    }
}

/// A lat-long environment image: an OpenEXR file (linear radiance), read whole.
fn load_map(path: &Path, written: &str) -> Result<crate::scene::desc::Texture, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read the environment map {}: {e}", path.display()))?;
    // OpenEXR's magic number (the file format's first four bytes): 0x76, 0x2f, 0x31, 0x01.
    if !bytes.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
        return Err(format!("the environment map {written} is not an OpenEXR file (environment maps are linear radiance: .exr)"));
    }
    crate::scene::texture_io::load_texture(path, written).map_err(|e| format!("the environment map {written} does not decode: {e:#}"))
}
