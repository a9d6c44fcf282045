//! Components: small plain structs, one fact each.
use crate::geometry::{self, Ray};
use bevy_ecs::prelude::*;
use glam::Vec3;

/// A pixel of the film (x to the right, y down from the top row). `y` is its row:
/// shading is parallel over rows (the seed's §3.4), and pixels are spawned row-major so
/// that a row is a contiguous run of the table. (A separate `Row(y)` component was
/// dropped: nothing queried it, and each component costs every pixel a write and two
/// change ticks at spawn.)
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Pixel {
    pub y: u32,
    pub x: u32,
}

/// The first camera ray of a pixel and what it hit (the camera-hits stage writes it).
#[derive(Component, Clone, Copy, Debug)]
pub struct Hit {
    pub ray: Ray,
    pub hit: Option<geometry::Hit>,
}

/// Estimated radiance of a pixel (the shading stage writes it).
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct Radiance(pub Vec3);

/// A photon as cast: where it landed, where it came from, what power it carries.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Photon {
    pub position: Vec3,
    /// Unit direction of travel when it arrived (points into the surface).
    pub direction: Vec3,
    /// Power (flux) in watts per RGB channel; negative for antiphotons.
    pub power: Vec3,
    /// Unit geometric normal of the surface it landed on, facing the incoming photon.
    pub normal: Vec3,
    /// Number of bounces before it was stored (0 = direct from the light).
    pub bounce: u8,
}

/// Marker: the photon belongs to the global map.
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct Global;

/// Marker: the photon belongs to the caustic map (light → specular+ → diffuse).
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct Caustic;

/// Marker: a global-map photon whose path was purely specular before it landed
/// (L S+ D): the caustic map holds the same light more densely, so estimates at the first
/// hit skip these, while gather rays read them.
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct CausticPath;

/// Marker: the photon arrived straight from a light (bounce 0).
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct Direct;

/// Marker: a shadow photon (Jensen & Christensen 1995), stored with zero power.
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct ShadowPhoton;

/// The light source a photon came from.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct LightId(pub u16);

/// A precomputed radiance photon (Christensen 1999, "Faster Photon Map Global
/// Illumination", §2): the irradiance at a photon position, estimated once from the
/// global map, so a final-gather ray that lands nearby reads one entry instead of
/// gathering k photons. The albedo is applied at lookup, so textured surfaces keep
/// their texture detail.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct CacheEntry {
    pub position: Vec3,
    /// Unit normal of the surface (the photon's, facing the light it came from).
    pub normal: Vec3,
    /// Irradiance E (W/m² per channel) from every global-map photon, direct ones included.
    pub irradiance: Vec3,
    /// Irradiance from the indirect photons only (for shaders that compute direct light
    /// with shadow rays at the point they look the cache up).
    pub irradiance_indirect: Vec3,
}
