//! A loaded scene as plain data: what every scene format (the seed dialect, the native
//! RON format, OBJ meshes) is parsed into before any acceleration structure is built.
//!
//! Keeping loading separate from building means a loader can be tested on its own and a
//! new format only has to fill this struct.

use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

pub use super::light_desc::LightDesc;
pub use super::surface::Surface;

/// Where a material takes its Lambertian albedo from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Albedo {
    /// Linear RGB albedo in 0..1.
    Constant(Vec3),
    /// Index into [`SceneDesc::textures`].
    Texture(u32),
}

/// One material, as in the seed dialect's `material` block (docs/seed_format.md): BRDF =
/// diffuse/π + reflective·δ(mirror), the mirror lobe made glossy when `roughness > 0`,
/// plus one-sided emission.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MaterialDesc {
    pub name: String,
    pub diffuse: Albedo,
    /// Mirror reflectance, linear RGB.
    pub reflective: Vec3,
    /// 0 = perfect mirror; > 0 = glossy lobe (see `material`).
    pub roughness: f32,
    /// Emitted radiance, linear RGB, on the front side of faces only.
    pub emitted: Vec3,
    /// The scattering added to the Lambertian base; [`Surface::Seed`] reads `reflective`
    /// and `roughness`, the others ignore them.
    pub surface: Surface,
    /// The material scatters from its front side only and is black seen from behind
    /// (Mitsuba 3's one-sided BSDFs); `false`: the same from both sides (the seed's).
    pub front_only: bool,
}

impl Default for MaterialDesc {
    fn default() -> Self {
        MaterialDesc {
            name: String::new(),
            diffuse: Albedo::Constant(Vec3::splat(0.5)),
            reflective: Vec3::ZERO,
            roughness: 0.0,
            emitted: Vec3::ZERO,
            surface: Surface::Seed,
            front_only: false,
        }
    }
}

/// A decoded texture: linear RGB texels, row 0 at the **bottom** (t = 0), so that
/// `texel(floor(s*W) mod W, floor(t*H) mod H)` is the seed's lookup.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    pub name: String,
    pub width: u32,
    pub height: u32,
    /// `width * height` texels, row-major from the bottom row up.
    pub texels: Vec<Vec3>,
    /// How [`Texture::lookup`] reads the texels; the default is the seed's lookup.
    pub sampling: TextureSampling,
}

/// How texels are reconstructed between texel centres.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TextureFilter {
    /// The texel the point falls in (the seed's lookup).
    #[default]
    Nearest,
    /// Bilinear interpolation between the four nearest texel centres (texel (i, j) has
    /// its centre at ((i + ½)/W, (j + ½)/H)), as Mitsuba 3's `bitmap` `filter_type`.
    Bilinear,
}

/// What lies outside the unit square of texture coordinates (applied to texel indices).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum WrapMode {
    /// The image repeats (the seed's lookup).
    #[default]
    Repeat,
    /// The edge texels extend outward.
    Clamp,
    /// The image repeats mirrored every other period.
    Mirror,
}

/// Texture lookup options beyond the seed's nearest + repeat lookup (Mitsuba 3's `bitmap`
/// `filter_type`, `wrap_mode` and `to_uv`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TextureSampling {
    pub filter: TextureFilter,
    pub wrap: WrapMode,
    /// Affine map applied to (s, t) before the lookup, `[a, b, c, d, e, f]`:
    /// s' = a·s + b·t + c, t' = d·s + e·t + f (in this texture's coordinates, t = 0 at the
    /// bottom row). `None`: the identity.
    pub uv_transform: Option<[f32; 6]>,
}

impl Texture {
    /// A texture with the seed's lookup.
    pub fn new(name: impl Into<String>, width: u32, height: u32, texels: Vec<Vec3>) -> Texture {
        Texture { name: name.into(), width, height, texels, sampling: TextureSampling::default() }
    }

    /// The texel colour at `uv`. With the default [`TextureSampling`] this is the seed's
    /// nearest-neighbour lookup with wrap (docs/seed_format.md): column `floor(s*W) mod W`, row
    /// `floor(t*H) mod H` counted from the bottom.
    pub fn lookup(&self, uv: Vec2) -> Vec3 {
        if self.sampling == TextureSampling::default() {
            return self.nearest_repeat(uv);
        }
        let uv = match self.sampling.uv_transform {
            Some([a, b, c, d, e, f]) => Vec2::new(a * uv.x + b * uv.y + c, d * uv.x + e * uv.y + f),
            None => uv,
        };
        let (w, h) = (self.width.max(1) as i64, self.height.max(1) as i64);
        match self.sampling.filter {
            TextureFilter::Nearest => {
                let fx = (uv.x as f64 * w as f64).floor();
                let fy = (uv.y as f64 * h as f64).floor();
                self.texel(fx, fy)
            }
            TextureFilter::Bilinear => {
                // Texel centres at half-integers: the four around (s·W − ½, t·H − ½).
                let px = uv.x as f64 * w as f64 - 0.5;
                let py = uv.y as f64 * h as f64 - 0.5;
                let (x0, y0) = (px.floor(), py.floor());
                let (fx, fy) = ((px - x0) as f32, (py - y0) as f32);
                let row = |y: f64| self.texel(x0, y) * (1.0 - fx) + self.texel(x0 + 1.0, y) * fx;
                row(y0) * (1.0 - fy) + row(y0 + 1.0) * fy
            }
        }
    }

    /// The seed's lookup, exactly as it has always been.
    fn nearest_repeat(&self, uv: Vec2) -> Vec3 {
        let w = self.width.max(1) as i64;
        let h = self.height.max(1) as i64;
        let fx = (uv.x as f64 * w as f64).floor();
        let fy = (uv.y as f64 * h as f64).floor();
        // Non-finite uv (should not happen) falls back to texel 0 instead of panicking.
        let x = if fx.is_finite() { (fx as i64).rem_euclid(w) } else { 0 };
        let y = if fy.is_finite() { (fy as i64).rem_euclid(h) } else { 0 };
        self.texels.get((y * w + x) as usize).copied().unwrap_or(Vec3::ZERO)
    }

    /// The texel at integer coordinates (given as floats, possibly outside the image),
    /// wrapped by the sampling's [`WrapMode`]; non-finite coordinates read texel 0.
    fn texel(&self, fx: f64, fy: f64) -> Vec3 {
        let (w, h) = (self.width.max(1) as i64, self.height.max(1) as i64);
        let wrap = |f: f64, n: i64| -> i64 {
            if !f.is_finite() {
                return 0;
            }
            // Clamped to a range where the cast is exact; far outside, every mode still
            // lands inside the image.
            let i = f.clamp(-1e15, 1e15) as i64;
            match self.sampling.wrap {
                WrapMode::Repeat => i.rem_euclid(n),
                WrapMode::Clamp => i.clamp(0, n - 1),
                WrapMode::Mirror => {
                    let m = i.rem_euclid(2 * n);
                    if m < n { m } else { 2 * n - 1 - m }
                }
            }
        };
        let (x, y) = (wrap(fx, w), wrap(fy, h));
        self.texels.get((y * w + x) as usize).copied().unwrap_or(Vec3::ZERO)
    }
}

/// A triangle. The geometric normal follows the right-hand rule of `p`:
/// `normalize((p1 - p0) × (p2 - p1))`.
#[derive(Clone, Debug, PartialEq)]
pub struct TriangleDesc {
    pub p: [Vec3; 3],
    pub uv: [Vec2; 3],
    pub material: u32,
    /// Seed-dialect faces are one-sided for every ray: a ray meeting the face from behind
    /// passes through. RON scenes may ask for two-sided faces.
    pub two_sided: bool,
    /// Per-vertex shading normals (unit), interpolated across the face; `None`: the face
    /// is shaded with its geometric normal.
    pub normals: Option<[Vec3; 3]>,
}

/// A sphere, two-sided, never emitting.
#[derive(Clone, Debug, PartialEq)]
pub struct SphereDesc {
    pub center: Vec3,
    pub radius: f32,
    pub material: u32,
}

/// The seed's closed thin-walled ring (tube) with a vertical axis through (center.x,
/// center.z): outer wall of radius `r_out` (normal outward), inner wall `r_in` (normal
/// toward the axis), top annulus at `center.y + height/2` (normal +y), bottom annulus at
/// `center.y - height/2` (normal −y).
#[derive(Clone, Debug, PartialEq)]
pub struct RingDesc {
    pub center: Vec3,
    pub height: f32,
    pub r_in: f32,
    pub r_out: f32,
    pub material: u32,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Projection {
    /// `fov_deg` is the full field of view across the **smaller** image dimension.
    Perspective { fov_deg: f32 },
    /// `size` is the width of the view across the smaller image side.
    Orthographic { size: f32 },
    /// A perspective camera as Mitsuba 3's `perspective` sensor: `fov_deg` across the image
    /// axis `fov_axis`, and camera rays starting on the plane at camera-space depth
    /// `near_clip` in front of the eye (so nothing nearer is seen).
    PerspectiveAxis { fov_deg: f32, fov_axis: FovAxis, near_clip: f32 },
}

/// The image axis a field of view spans (Mitsuba 3's `fov_axis`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FovAxis {
    /// The image width.
    X,
    /// The image height.
    Y,
    /// The image diagonal.
    Diagonal,
    /// The smaller of width and height.
    Smaller,
    /// The larger of width and height.
    Larger,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CameraDesc {
    pub position: Vec3,
    pub look_at: Vec3,
    pub up: Vec3,
    pub projection: Projection,
}

impl Default for CameraDesc {
    fn default() -> Self {
        CameraDesc { position: Vec3::new(0.0, 0.0, 5.0), look_at: Vec3::ZERO, up: Vec3::Y, projection: Projection::Perspective { fov_deg: 30.0 } }
    }
}

/// Everything a scene file describes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneDesc {
    /// A short name (the file stem).
    pub name: String,
    pub materials: Vec<MaterialDesc>,
    pub textures: Vec<Texture>,
    pub triangles: Vec<TriangleDesc>,
    pub spheres: Vec<SphereDesc>,
    pub rings: Vec<RingDesc>,
    pub camera: CameraDesc,
    /// Linear RGB backdrop seen by rays that miss, directly or via specular bounces. It
    /// never lights diffuse surfaces (an environment light in `lights` does).
    pub background: Vec3,
    /// Point, spot, directional and environment lights, besides the emissive faces.
    pub lights: Vec<LightDesc>,
    /// Non-fatal problems found while loading (skipped degenerate faces, clamped
    /// non-energy-conserving materials...), for the run report.
    pub warnings: Vec<String>,
    /// What the file suggests for rendering it (a Mitsuba film's size, its sampler's
    /// samples per pixel); commands may take them where the user gave no value.
    pub hints: RenderHints,
}

/// Rendering settings a scene file suggests (Mitsuba 3's film, sampler and integrator),
/// which photonlab's own stages are free to ignore.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RenderHints {
    /// The film's width and height in pixels.
    pub resolution: Option<(u32, u32)>,
    /// The sampler's samples per pixel.
    pub spp: Option<u32>,
    /// The integrator's maximum path depth (Mitsuba's `max_depth`: −1 unbounded, 1 only
    /// emitters seen directly).
    pub max_depth: Option<i32>,
    /// The integrator the file names, as it names it (e.g. `path`).
    pub integrator: Option<String>,
}

impl TriangleDesc {
    /// True when the triangle has (numerically) no area, so it has no well-defined normal
    /// and must not enter the scene: `|(p1-p0) × (p2-p1)| <= 1e-7 · (longest edge)²`, or
    /// the cross product is not finite. Loaders skip such faces with a warning.
    pub fn is_degenerate(&self) -> bool {
        let [a, b, c] = self.p;
        let n = (b - a).cross(c - b);
        let longest = (b - a).length_squared().max((c - b).length_squared()).max((a - c).length_squared());
        let len = n.length();
        !len.is_finite() || !longest.is_finite() || longest == 0.0 || len <= 1e-7 * longest
    }
}

impl MaterialDesc {
    /// Enforces energy conservation, diffuse + reflective ≤ 1 per channel (docs/seed_format.md: "If
    /// diffuse + reflective exceeds 1 in a channel, the scene is not energy-conserving: warn,
    /// and clamp"). A constant albedo is scaled together with the mirror part so their sum
    /// is 1 (the ratio of the two lobes is kept); for a textured albedo, whose texels cannot
    /// be changed per material, the mirror part is lowered to `1 - max texel`. Returns the
    /// warning to report when something was clamped.
    pub fn conserve_energy(&mut self, textures: &[Texture]) -> Option<String> {
        let before = (self.diffuse.clone(), self.reflective);
        match &mut self.diffuse {
            Albedo::Constant(d) => {
                let sum = *d + self.reflective;
                for c in 0..3 {
                    if sum[c] > 1.0 {
                        d[c] /= sum[c];
                        self.reflective[c] /= sum[c];
                    }
                }
            }
            Albedo::Texture(t) => {
                let max = textures.get(*t as usize).map(|t| t.texels.iter().fold(Vec3::ZERO, |m, &x| m.max(x))).unwrap_or(Vec3::ZERO);
                self.reflective = self.reflective.min((Vec3::ONE - max).max(Vec3::ZERO));
            }
        }
        (before != (self.diffuse.clone(), self.reflective)).then(|| {
            format!(
                "material `{}`: diffuse + reflective exceeds 1 (not energy-conserving); clamped to diffuse {:?}, reflective {:?}",
                self.name, self.diffuse, self.reflective
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two texels, black then white: bilinear blends between their centres (s = ¼, ¾);
    /// past the edge repeat wraps to the other texel, clamp holds the edge, mirror
    /// reflects; the default sampling is the seed's nearest + repeat.
    #[test]
    fn filters_and_wrap_modes() {
        let mut t = Texture::new("t", 2, 1, vec![Vec3::ZERO, Vec3::ONE]);
        let at = |t: &Texture, s: f32| t.lookup(Vec2::new(s, 0.5)).x;
        assert_eq!((at(&t, 0.1), at(&t, 0.6), at(&t, 1.1), at(&t, -0.1)), (0.0, 1.0, 0.0, 1.0));
        for (wrap, left_of_first_centre, right_of_last_centre) in [(WrapMode::Repeat, 0.5, 0.5), (WrapMode::Clamp, 0.0, 1.0), (WrapMode::Mirror, 0.0, 1.0)] {
            t.sampling = TextureSampling { filter: TextureFilter::Bilinear, wrap, uv_transform: None };
            assert!((at(&t, 0.5) - 0.5).abs() < 1e-6 && (at(&t, 0.25)).abs() < 1e-6 && (at(&t, 0.75) - 1.0).abs() < 1e-6);
            assert!((at(&t, 0.0) - left_of_first_centre).abs() < 1e-6, "{wrap:?} at s = 0: {}", at(&t, 0.0));
            assert!((at(&t, 1.0) - right_of_last_centre).abs() < 1e-6, "{wrap:?} at s = 1: {}", at(&t, 1.0));
        }
        t.sampling = TextureSampling { filter: TextureFilter::Nearest, wrap: WrapMode::Mirror, uv_transform: Some([2.0, 0.0, 0.0, 0.0, 1.0, 0.0]) };
        // s' = 2s: s = 0.6 → 1.2, texel 2 mirrored back onto texel 1 (white); s = 0.9 → 1.8, texel 3 → 0.
        assert_eq!((at(&t, 0.6), at(&t, 0.9)), (1.0, 0.0));
    }
}
