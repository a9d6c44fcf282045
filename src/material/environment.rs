//! Environment lights at infinity: constant radiance, or a lat-long image read exactly as
//! Mitsuba 3's `envmap` reads it, importance-sampled by luminance.
//!
//! **The lookup** (Mitsuba 3.9 `src/emitters/envmap.cpp`, `direction_to_uv` and
//! `eval_spectrum`; pinned by this module's tests against values Mitsuba returned, `tests/fixtures/environment/`). A
//! world direction `d` (pointing away from the scene, towards the light) becomes the
//! local direction (x, y, z) = `to_world⁻¹ d`, y up, and
//! `u = atan2(x, −z) / 2π` (wrapped to [0, 1)), `v = θ / π` with `θ = acos(y)`: v = 0 is
//! local +y and the image's **top** row; u = 0 is local −z, u = ¼ is +x, u = ½ (the
//! image's centre column) is +z, u = ¾ is −x. The radiance is bilinear in the texels:
//! across u between texel centres (column i sits at `u = (i + ½)/W`, wrapping from the
//! last column to the first); across v between **rows placed on a grid that reaches the
//! poles**, row j at `v = j/(H − 1)` (row 0 *is* the north pole, row H − 1 the south
//! pole, not half a texel inside). The result is multiplied by `scale`. Mitsuba refuses
//! images narrower than 2 or lower than 3 texels; here a 1-row image is constant in v and
//! a 1-column one constant in u.
//!
//! **Sampling.** The sampled cells are the cells of that interpolation grid: W columns
//! between neighbouring texel centres × `max(H − 1, 1)` latitude bands between rows. Each
//! cell's weight is the exact integral of its bilinear luminance over its solid angle
//! (the "luminance × sin θ" of pbrt-v3's `InfiniteAreaLight`, integrated rather than taken
//! at the cell centre), chosen by a [`PiecewiseConstant2D`]; inside the cell the direction
//! is uniform in φ and in cos θ. So the density is constant per solid angle in each cell:
//! `pdf(ω) = p(u, w) / (2π · bands · (cos θ_j − cos θ_{j+1}))`, which is pbrt's
//! `p(u, v) / (2π² sin θ)` with sin θ averaged over the band. It stays finite at the poles
//! (no 1/sin θ), and it is > 0 wherever the radiance is, since a cell whose four corners
//! are black is the only cell with weight 0. Mapping and trigonometry run in f64.
//!
//! **Photons** ([`Environment::emit`], pbrt-v4 §12.5.2): a direction by that pdf, then a
//! point on the disc of the scene's bounding radius facing it, so that every ray of the
//! parallel beam that can reach the scene is sampled; the photon carries
//! `L π r² / p(ω)`, whose mean is [`Environment::power`].
use std::f64::consts::PI;

use glam::{DVec3, Mat3, Vec2, Vec3};

use super::luminance;
use crate::sampling::distribution::PiecewiseConstant2D;
use crate::sampling::{Frame, concentric_disk, uniform_sphere};
use crate::scene::desc::Texture;
use crate::scene::light_desc::LightDesc;

/// A direction towards the environment with its radiance and solid-angle pdf.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvSample {
    /// Unit world direction, pointing away from the scene.
    pub dir: Vec3,
    /// Radiance arriving from `dir`, `radiance(dir)`.
    pub radiance: Vec3,
    /// Density per unit solid angle, > 0 and finite.
    pub pdf: f32,
}

/// A photon leaving an environment light towards a scene inside a bounding sphere
/// (pbrt-v4 `ImageInfiniteLight::SampleLe`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvPhoton {
    /// On the disc of the sphere's radius, perpendicular to `dir`, centred one radius
    /// from the sphere's centre on the light's side: outside the sphere, so the photon
    /// crosses all of the scene.
    pub origin: Vec3,
    /// Unit direction of travel, into the scene: the negated sampled direction.
    pub dir: Vec3,
    /// Power carried, `L(−dir) / (p_pos · p_dir)` with `p_pos = 1 / (π r²)` on the disc
    /// and `p_dir` the solid-angle pdf of [`Environment::sample`]; its expectation is
    /// [`Environment::power`].
    pub weight: Vec3,
}

/// An environment light: plain data, read from many threads.
#[derive(Clone, Debug, PartialEq)]
pub struct Environment {
    kind: Kind,
}

#[derive(Clone, Debug, PartialEq)]
enum Kind {
    Constant(Vec3),
    Map(Box<LatLong>),
}

/// A lat-long map with its sampling distribution.
#[derive(Clone, Debug, PartialEq)]
struct LatLong {
    width: usize,
    height: usize,
    /// Row-major, row 0 the image's **top** row (v = 0, local +y).
    texels: Vec<Vec3>,
    scale: f32,
    to_world: Mat3,
    to_local: Mat3,
    /// Latitude bands between rows: `max(height − 1, 1)`.
    bands: usize,
    /// `cos θ_k` at band edge k, θ_k = π k / bands (`bands + 1` entries).
    cos_edge: Vec<f64>,
    /// `cos θ_k − cos θ_{k+1}`, without cancellation near the poles.
    band_dcos: Vec<f64>,
    /// Over (u', w): u' = u − ½/W columns, w = bands (uniform in cos θ inside each).
    distribution: PiecewiseConstant2D,
    /// ∫ L(ω) dω over the sphere, scale included.
    integral: Vec3,
    black: bool,
}

/// Non-finite or negative components count as 0 ([`LightDesc::check`] refuses them).
fn sanitize(c: Vec3) -> Vec3 {
    Vec3::select(c.cmpgt(Vec3::ZERO) & c.is_finite_mask(), c, Vec3::ZERO)
}

/// The rotation (or mirror) part of `m`: `m` itself when orthonormal, else Gram–Schmidt on
/// its columns keeping its handedness; only an orthonormal map keeps the pdf a density.
fn orthonormal(m: Mat3) -> Mat3 {
    if m.is_finite() && (m.transpose() * m).abs_diff_eq(Mat3::IDENTITY, 1e-5) {
        return m;
    }
    let x = m.x_axis.normalize_or_zero();
    let y = (m.y_axis - x * x.dot(m.y_axis)).normalize_or_zero();
    if x == Vec3::ZERO || y == Vec3::ZERO || !m.is_finite() {
        return Mat3::IDENTITY;
    }
    let z = x.cross(y) * if m.determinant() < 0.0 { -1.0 } else { 1.0 };
    Mat3::from_cols(x, y, z)
}

/// Mitsuba's `direction_to_uv` in f64, with θ from atan2 (accurate near the poles,
/// where acos of an f32 y is not): `(u in (−½, ½], θ in [0, π])`.
fn direction_to_u_theta(l: Vec3) -> (f64, f64) {
    let (x, y, z) = (l.x as f64, l.y as f64, l.z as f64);
    (x.atan2(-z) / (2.0 * PI), x.hypot(z).atan2(y))
}

impl Environment {
    /// Constant radiance from every direction.
    pub fn constant(radiance: Vec3) -> Environment {
        Environment { kind: Kind::Constant(sanitize(radiance)) }
    }

    /// A lat-long map (rows of `image` bottom first, as [`Texture`] stores them; its
    /// `sampling` options are not used: the lookup is Mitsuba's envmap lookup) times
    /// `scale`, turned by `to_world` (a rotation; see [`orthonormal`]).
    pub fn from_map(image: &Texture, scale: f32, to_world: Mat3) -> Environment {
        let (width, height) = (image.width.max(1) as usize, image.height.max(1) as usize);
        let texels: Vec<Vec3> = (0..height)
            .flat_map(|y| (0..width).map(move |x| (height - 1 - y) * width + x))
            .map(|i| sanitize(image.texels.get(i).copied().unwrap_or(Vec3::ZERO)))
            .collect();
        let scale = if scale.is_finite() && scale > 0.0 { scale } else { 0.0 };
        let to_world = orthonormal(to_world);
        let bands = (height - 1).max(1);
        let theta = |k: usize| PI * k as f64 / bands as f64;
        let mut cos_edge: Vec<f64> = (0..=bands).map(|k| theta(k).cos()).collect();
        (cos_edge[0], cos_edge[bands]) = (1.0, -1.0);
        // cos a − cos b = 2 sin((a + b)/2) sin((b − a)/2).
        let band_dcos: Vec<f64> = (0..bands).map(|j| 2.0 * ((theta(j) + theta(j + 1)) / 2.0).sin() * (PI / bands as f64 / 2.0).sin()).collect();
        // ∫ over band j of (1 − t) sin θ dθ and of t sin θ dθ, t = (θ − θ_j)/Δθ: the
        // weights of the band's upper and lower row in any integral over it.
        let (upper, lower): (Vec<f64>, Vec<f64>) = (0..bands)
            .map(|j| {
                let (t0, t1) = (theta(j), theta(j + 1));
                let b = ((t1.sin() - t0.sin()) / (t1 - t0) - t1.cos()).clamp(0.0, band_dcos[j]);
                (band_dcos[j] - b, b)
            })
            .unzip();
        let row = |j: usize| j.min(height - 1) * width;
        let lum: Vec<f64> = texels.iter().map(|&t| luminance(t) as f64).collect();
        let mut weights = vec![0.0f64; width * bands];
        let mut integral = DVec3::ZERO;
        for j in 0..bands {
            let (r0, r1) = (row(j), row(j + 1));
            for i in 0..width {
                let i1 = (i + 1) % width;
                weights[j * width + i] = 0.5 * (lum[r0 + i] + lum[r0 + i1]) * upper[j] + 0.5 * (lum[r1 + i] + lum[r1 + i1]) * lower[j];
            }
            // The periodic linear interpolation in u integrates to the row's mean.
            let mean = |r: usize| texels[r..r + width].iter().map(|t| t.as_dvec3()).sum::<DVec3>() / width as f64;
            integral += 2.0 * PI * (mean(r0) * upper[j] + mean(r1) * lower[j]);
        }
        // Normalised to a maximum of 1 so that f32 storage neither overflows nor flushes
        // the dim cells of a map with a huge dynamic range.
        let max = weights.iter().copied().fold(0.0f64, f64::max);
        let w32: Vec<f32> = weights.iter().map(|&w| if max > 0.0 { (w / max) as f32 } else { 0.0 }).collect();
        let distribution = PiecewiseConstant2D::new(&w32, width, bands);
        let black = scale == 0.0 || distribution.integral() == 0.0;
        let integral = (integral * scale as f64).as_vec3();
        let to_local = to_world.transpose();
        let map = LatLong { width, height, texels, scale, to_world, to_local, bands, cos_edge, band_dcos, distribution, integral, black };
        Environment { kind: Kind::Map(Box::new(map)) }
    }

    /// The environment a scene light describes; `None` for lights of other kinds.
    pub fn from_desc(desc: &LightDesc) -> Option<Environment> {
        match desc {
            LightDesc::Environment { radiance } => Some(Environment::constant(*radiance)),
            LightDesc::EnvironmentMap { image, scale, to_world, .. } => Some(Environment::from_map(image, *scale, *to_world)),
            _ => None,
        }
    }

    /// Whether this is a constant environment.
    pub fn is_constant(&self) -> bool {
        matches!(self.kind, Kind::Constant(_))
    }

    /// Radiance arriving from world direction `d` (unit, pointing away from the scene):
    /// Mitsuba's envmap lookup (module doc). Non-finite `d` sees black.
    pub fn radiance(&self, d: Vec3) -> Vec3 {
        match &self.kind {
            Kind::Constant(c) => *c,
            Kind::Map(m) => m.radiance(d),
        }
    }

    /// A direction by importance (constant: uniform on the sphere; map: module doc), its
    /// radiance and solid-angle pdf; `None` only for a black environment.
    pub fn sample(&self, u: Vec2) -> Option<EnvSample> {
        match &self.kind {
            Kind::Constant(c) if *c == Vec3::ZERO => None,
            Kind::Constant(c) => Some(EnvSample { dir: uniform_sphere(u), radiance: *c, pdf: 1.0 / (4.0 * std::f32::consts::PI) }),
            Kind::Map(m) if m.black => None,
            Kind::Map(m) => m.sample(u),
        }
    }

    /// The solid-angle density [`Environment::sample`] draws `d` with (0 for a black
    /// environment or a non-finite `d`).
    pub fn pdf(&self, d: Vec3) -> f32 {
        match &self.kind {
            Kind::Constant(c) if *c == Vec3::ZERO || !d.is_finite() => 0.0,
            Kind::Constant(_) => 1.0 / (4.0 * std::f32::consts::PI),
            Kind::Map(m) if m.black || !d.is_finite() => 0.0,
            Kind::Map(m) => m.pdf(d),
        }
    }

    /// Power through a disc of radius `scene_radius` facing each direction, per RGB
    /// channel: π r² ∫ L(ω) dω (pbrt-v4's `ImageInfiniteLight::Phi`); the integral is
    /// exact for the bilinear map.
    pub fn power(&self, scene_radius: f32) -> Vec3 {
        let disc = std::f32::consts::PI * scene_radius * scene_radius;
        match &self.kind {
            Kind::Constant(c) => disc * 4.0 * std::f32::consts::PI * *c,
            Kind::Map(m) => disc * m.integral,
        }
    }

    /// A photon entering a scene bounded by the sphere (`center`, `radius`): a direction by
    /// [`Environment::sample`] from `u_dir`, a point uniform on the disc of radius `radius`
    /// facing it from `u_disk` (pbrt-v4 §12.5.2: every parallel ray that can reach the
    /// sphere starts on that disc, with positional density 1/(π r²)). `None` for a black
    /// environment, a sample that carries no power, or a radius that is not a positive
    /// finite number; the caller still counts it as one emitted photon, so the mean of the
    /// weights over all emitted photons stays an unbiased estimate of
    /// [`Environment::power`].
    pub fn emit(&self, center: Vec3, radius: f32, u_dir: Vec2, u_disk: Vec2) -> Option<EnvPhoton> {
        if !(radius.is_finite() && radius > 0.0 && center.is_finite()) {
            return None;
        }
        let s = self.sample(u_dir)?;
        let weight = s.radiance * (std::f32::consts::PI * radius * radius / s.pdf);
        if !(weight.is_finite() && weight.max_element() > 0.0) {
            return None;
        }
        let dir = -s.dir;
        let disk = concentric_disk(u_disk);
        let lateral = Frame::from_normal(dir).to_world(Vec3::new(disk.x, disk.y, 0.0));
        Some(EnvPhoton { origin: center + radius * (s.dir + lateral), dir, weight })
    }
}

impl LatLong {
    fn radiance(&self, d: Vec3) -> Vec3 {
        let l = self.to_local * d;
        if !l.is_finite() {
            return Vec3::ZERO;
        }
        let (u, theta) = direction_to_u_theta(l);
        let (w, h) = (self.width, self.height);
        // Columns: texel centres at (i + ½)/W, wrapping (Mitsuba's extra periodic column).
        let mut x = u - 0.5 / w as f64;
        x = (x - x.floor()) * w as f64;
        let ix = (x as usize).min(w - 1);
        let fx = (x - ix as f64).clamp(0.0, 1.0) as f32;
        // Rows: row j at v = j/(H − 1), the first and last on the poles.
        let y = (theta / PI).clamp(0.0, 1.0) * self.bands as f64;
        let iy = (y as usize).min(self.bands - 1);
        let fy = (y - iy as f64).clamp(0.0, 1.0) as f32;
        let (r0, r1) = (iy * w, (iy + 1).min(h - 1) * w);
        let (c0, c1) = (ix, (ix + 1) % w);
        let t = &self.texels;
        let top = t[r0 + c0] * (1.0 - fx) + t[r0 + c1] * fx;
        let bottom = t[r1 + c0] * (1.0 - fx) + t[r1 + c1] * fx;
        (top * (1.0 - fy) + bottom * fy) * self.scale
    }

    /// Solid-angle density of cell (iu, band j) whose (u', w) density is `p`.
    fn solid_angle_pdf(&self, p: f32, j: usize) -> f32 {
        (p as f64 / (2.0 * PI * self.bands as f64 * self.band_dcos[j])) as f32
    }

    fn sample(&self, u: Vec2) -> Option<EnvSample> {
        let (x, p, [iu, j]) = self.distribution.sample(u);
        if !(p > 0.0) {
            return None;
        }
        let (w, bands) = (self.width as f64, self.bands as f64);
        let ox = (x.x as f64 * w - iu as f64).clamp(0.0, 1.0);
        let oy = (x.y as f64 * bands - j as f64).clamp(0.0, 1.0);
        let phi = 2.0 * PI * ((iu as f64 + ox) / w + 0.5 / w);
        let cos_theta = (self.cos_edge[j] - oy * self.band_dcos[j]).clamp(-1.0, 1.0);
        let sin_theta = ((1.0 - cos_theta) * (1.0 + cos_theta)).max(0.0).sqrt();
        let local = DVec3::new(phi.sin() * sin_theta, cos_theta, -phi.cos() * sin_theta).as_vec3();
        let dir = (self.to_world * local).normalize_or(Vec3::Y);
        Some(EnvSample { dir, radiance: self.radiance(dir), pdf: self.solid_angle_pdf(p, j) })
    }

    fn pdf(&self, d: Vec3) -> f32 {
        let (u, theta) = direction_to_u_theta(self.to_local * d);
        let w = self.width as f64;
        let mut x = u - 0.5 / w;
        x = (x - x.floor()) * w;
        let iu = (x as usize).min(self.width - 1);
        let j = ((theta / PI).clamp(0.0, 1.0) * self.bands as f64) as usize;
        let j = j.min(self.bands - 1);
        self.solid_angle_pdf(self.distribution.cell_pdf(iu, j), j)
    }
}

#[cfg(test)]
mod tests;
