//! The schema of RON scene files: what each section and field means. Vectors are RON
//! tuples `(x, y, z)`; colours are linear RGB; angles are degrees; paths are relative to
//! the scene file.
use glam::{Vec2, Vec3};
use serde::Deserialize;

pub use super::surface_spec::{ConductorSpec, DielectricSpec, ThinDielectricSpec};

/// `camera: (...)`. Give `fov` for a perspective camera or `size` for an orthographic one.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    /// Eye position.
    pub position: Vec3,
    /// The point the camera looks at (seed: `point_of_interest`).
    pub look_at: Vec3,
    /// Up direction; need not be orthogonal to the view. Default +y.
    #[serde(default = "unit_y")]
    pub up: Vec3,
    /// Perspective: full field of view in degrees across the **smaller** image side.
    #[serde(default)]
    pub fov: Option<f32>,
    /// Orthographic: width of the view across the smaller image side.
    #[serde(default)]
    pub size: Option<f32>,
}

fn unit_y() -> Vec3 {
    Vec3::Y
}

/// One entry of `materials: { "name": (...) }`. BRDF = diffuse/π + one lobe: the seed's
/// `reflective`·δ(mirror) (glossy when `roughness > 0`), a `dielectric`, a
/// `thin_dielectric` or a `conductor` ([`super::surface_spec`]); plus one-sided emission
/// (docs/scene_format.md, "Materials"). Omitted colours are black; if `diffuse +
/// reflective > 1` in a channel the material is clamped with a warning. At most one lobe;
/// a dielectric takes no `diffuse` or `texture` (that would be a plastic); `diffuse` +
/// `conductor` adds the two lobes.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// Lambertian albedo, linear RGB in 0..1. Exclusive with `texture`.
    #[serde(default)]
    pub diffuse: Option<Vec3>,
    /// Albedo texture (binary PPM or PNG, sRGB-encoded), nearest-neighbour with wrap,
    /// `t = 0` at the bottom row. Exclusive with `diffuse`.
    #[serde(default)]
    pub texture: Option<String>,
    /// Mirror reflectance, linear RGB (the seed's mirror lobe).
    #[serde(default)]
    pub reflective: Option<Vec3>,
    /// 0 = perfect mirror; > 0 makes the mirror lobe glossy (the seed's `roughness`).
    #[serde(default)]
    pub roughness: f32,
    /// Emitted radiance, linear RGB, from the front side of faces only (spheres and rings
    /// never emit).
    #[serde(default)]
    pub emitted: Vec3,
    /// A smooth (or, with `roughness > 0`, rough) dielectric: glass.
    #[serde(default)]
    pub dielectric: Option<DielectricSpec>,
    /// A thin dielectric sheet: a window pane.
    #[serde(default)]
    pub thin_dielectric: Option<ThinDielectricSpec>,
    /// A metal: a named preset or eta/k, smooth or GGX-rough.
    #[serde(default)]
    pub conductor: Option<ConductorSpec>,
    /// Scatters from the front side only and is black seen from behind (Mitsuba 3's
    /// one-sided BSDFs). Default false: the same from both sides. Not for dielectrics.
    #[serde(default)]
    pub one_sided: bool,
}

impl MaterialSpec {
    /// Range checks; errors name the offending field.
    pub(super) fn check(&self) -> Result<(), (&'static str, String)> {
        if self.diffuse.is_some() && self.texture.is_some() {
            return Err(("texture", "give `diffuse` or `texture`, not both".into()));
        }
        let colors = [("diffuse", self.diffuse.unwrap_or(Vec3::ZERO)), ("reflective", self.reflective.unwrap_or(Vec3::ZERO)), ("emitted", self.emitted)];
        for (field, c) in colors {
            if !c.is_finite() || c.min_element() < 0.0 {
                return Err((field, format!("`{field}` must be finite and >= 0, found {c:?}")));
            }
        }
        if !(self.roughness.is_finite() && self.roughness >= 0.0) {
            return Err(("roughness", format!("roughness must be >= 0, found {}", self.roughness)));
        }
        self.check_lobes()
    }
}

/// One entry of `shapes: [...]`, written `sphere(...)`, `ring(...)`, `quad(...)`,
/// `triangle(...)` or `mesh(...)`.
#[derive(Clone, Debug, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeSpec {
    /// A two-sided sphere (never emits).
    Sphere { center: Vec3, radius: f32, material: String },
    /// The seed's closed thin-walled ring around the vertical axis through
    /// (center.x, center.z), spanning center.y ± height/2, walls at `r_in` and `r_out`.
    Ring { center: Vec3, height: f32, r_in: f32, r_out: f32, material: String },
    /// The parallelogram `corner`, `corner+u`, `corner+u+v`, `corner+v`, split into two
    /// triangles like the seed's `f`. Its front side (and the side it emits from) is
    /// `u × v`. uv runs 0..1 along `u` and `v`.
    Quad {
        corner: Vec3,
        u: Vec3,
        v: Vec3,
        material: String,
        /// Visible from behind too. Default false, like the seed's faces.
        #[serde(default)]
        two_sided: bool,
        #[serde(default)]
        transform: TransformSpec,
    },
    /// One triangle; front side by the right-hand rule of `p`.
    Triangle {
        /// Exactly three points.
        p: Vec<Vec3>,
        /// Texture coordinates of the three points (default all zero).
        #[serde(default)]
        uv: Option<Vec<Vec2>>,
        material: String,
        /// Default false, like the seed's faces.
        #[serde(default)]
        two_sided: bool,
    },
    /// A triangle mesh from a Wavefront OBJ file (+ its MTL).
    Mesh {
        /// Path of the `.obj` file.
        obj: String,
        /// Use this material for every face; `None` keeps the MTL materials.
        #[serde(default)]
        material: Option<String>,
        #[serde(default)]
        transform: TransformSpec,
        /// Default **true**: OBJ models are rarely oriented consistently enough for
        /// one-sided culling.
        #[serde(default = "yes")]
        two_sided: bool,
    },
}

fn yes() -> bool {
    true
}

impl ShapeSpec {
    /// Range and finiteness checks; errors name the offending field.
    pub(super) fn check(&self) -> Result<(), (&'static str, String)> {
        let finite = |field: &'static str, ok: bool| {
            if ok { Ok(()) } else { Err((field, format!("`{field}` must be finite"))) }
        };
        match self {
            ShapeSpec::Sphere { center, radius, .. } => {
                finite("center", center.is_finite())?;
                if !(radius.is_finite() && *radius > 0.0) {
                    return Err(("radius", format!("sphere radius must be > 0, found {radius}")));
                }
            }
            ShapeSpec::Ring { center, height, r_in, r_out, .. } => {
                finite("center", center.is_finite())?;
                if !(height.is_finite() && *height > 0.0) {
                    return Err(("height", format!("ring height must be > 0, found {height}")));
                }
                if !(r_in.is_finite() && *r_in >= 0.0) {
                    return Err(("r_in", format!("ring r_in must be >= 0, found {r_in}")));
                }
                if !(r_out.is_finite() && r_out > r_in) {
                    return Err(("r_out", format!("ring r_out {r_out} must exceed r_in {r_in}")));
                }
            }
            ShapeSpec::Quad { corner, u, v, transform, .. } => {
                finite("corner", corner.is_finite())?;
                finite("u", u.is_finite())?;
                finite("v", v.is_finite())?;
                transform.check()?;
            }
            ShapeSpec::Triangle { p, uv, .. } => {
                if p.len() != 3 {
                    return Err(("p", format!("a triangle needs 3 points, found {}", p.len())));
                }
                finite("p", p.iter().all(|x| x.is_finite()))?;
                if let Some(uv) = uv {
                    if uv.len() != 3 {
                        return Err(("uv", format!("`uv` needs 3 entries, found {}", uv.len())));
                    }
                    finite("uv", uv.iter().all(|x| x.is_finite()))?;
                }
            }
            ShapeSpec::Mesh { transform, .. } => transform.check()?,
        }
        Ok(())
    }
}

/// `transform: (...)`, applied to quads and meshes: scale, then rotate about x, then y,
/// then z, then translate. Every field is optional.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TransformSpec {
    /// Offset added last.
    pub translate: Vec3,
    /// `scale: 2.0` (uniform) or `scale: (1, 2, 1)` (per axis); no zero factors. Negative
    /// factors mirror (the face order is reversed to keep each face's front side).
    pub scale: ScaleSpec,
    /// Rotation about +x, degrees, right-handed.
    pub rotate_x_deg: f32,
    /// Rotation about +y, degrees, right-handed.
    pub rotate_y_deg: f32,
    /// Rotation about +z, degrees, right-handed.
    pub rotate_z_deg: f32,
}

impl Default for TransformSpec {
    fn default() -> Self {
        TransformSpec { translate: Vec3::ZERO, scale: ScaleSpec::Uniform(1.0), rotate_x_deg: 0.0, rotate_y_deg: 0.0, rotate_z_deg: 0.0 }
    }
}

impl TransformSpec {
    fn check(&self) -> Result<(), (&'static str, String)> {
        let s = match self.scale {
            ScaleSpec::Uniform(s) => Vec3::splat(s),
            ScaleSpec::PerAxis(s) => s,
        };
        if !s.is_finite() || s.x * s.y * s.z == 0.0 {
            return Err(("scale", format!("scale factors must be finite and non-zero, found {s:?}")));
        }
        let angles = [self.rotate_x_deg, self.rotate_y_deg, self.rotate_z_deg];
        if !self.translate.is_finite() || angles.iter().any(|a| !a.is_finite()) {
            return Err(("", "transform values must be finite".into()));
        }
        Ok(())
    }
}

/// A uniform or per-axis scale factor.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(untagged)]
pub enum ScaleSpec {
    Uniform(f32),
    PerAxis(Vec3),
}
