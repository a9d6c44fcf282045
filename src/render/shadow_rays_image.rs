//! What a shading variant needs for the shadow-photon test, as one system parameter, and
//! the `shadow_rays` debug picture: the render with the pixels that cast shadow rays
//! tinted blue (the seed's Figures 3 and 4).
use super::photon_maps::{GatherRes, PhotonMaps};
use super::shadow_classify::{ShadowClassifier, ShadowTest};
use crate::ecs::{DebugImages, DebugRequests, Pixel, Radiance, RunSettings};
use crate::film::Film;
use bevy_ecs::prelude::*;
use bevy_ecs::system::SystemParam;
use glam::Vec3;
use std::sync::atomic::{AtomicBool, Ordering};

/// The name of the debug picture (`output: (debug: ["shadow_rays"])`).
pub const SHADOW_RAYS_IMAGE: &str = "shadow_rays";

/// The shadow-photon test of the run and the debug picture request.
#[derive(SystemParam)]
pub struct ShadowShading<'w> {
    pub test: Option<Res<'w, ShadowTest>>,
    pub requests: Res<'w, DebugRequests>,
    pub debug: ResMut<'w, DebugImages>,
}

impl ShadowShading<'_> {
    /// The classifier for this pass (`Off` unless the test is on and its map was built).
    pub fn classifier<'a>(&self, maps: Option<&'a PhotonMaps>, gather: Option<&'a GatherRes>, num_lights: usize) -> ShadowClassifier<'a> {
        ShadowClassifier::new(self.test.as_deref(), maps, gather, num_lights)
    }

    /// Per-pixel "shadow rays were cast" flags, if the picture was asked for.
    pub fn marks(&self, settings: &RunSettings) -> Option<PixelMarks> {
        self.requests.wants(SHADOW_RAYS_IMAGE).then(|| PixelMarks::new(settings.width, settings.height))
    }

    /// Adds the picture (the radiance with marked pixels tinted blue) to the run's debug
    /// images.
    pub fn finish<'a>(&mut self, marks: Option<PixelMarks>, pixels: impl Iterator<Item = (&'a Pixel, &'a Radiance)>) {
        if let Some(m) = marks {
            self.debug.0.push((SHADOW_RAYS_IMAGE.to_string(), m.tinted(pixels)));
        }
    }
}

/// One flag per pixel, set from any worker (each pixel is shaded by one thread, so the
/// relaxed stores never contend).
pub struct PixelMarks {
    width: u32,
    height: u32,
    flags: Vec<AtomicBool>,
}

impl PixelMarks {
    pub fn new(width: u32, height: u32) -> PixelMarks {
        PixelMarks { width, height, flags: (0..width as usize * height as usize).map(|_| AtomicBool::new(false)).collect() }
    }

    /// Marks `p` when `cast` (a pixel is marked if any of its samples cast a shadow ray).
    #[inline]
    pub fn mark(&self, p: Pixel, cast: bool) {
        if cast && let Some(f) = self.flags.get(p.y as usize * self.width as usize + p.x as usize) {
            f.store(true, Ordering::Relaxed);
        }
    }

    pub fn is_marked(&self, p: Pixel) -> bool {
        self.flags.get(p.y as usize * self.width as usize + p.x as usize).is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// The render with marked pixels tinted blue.
    pub fn tinted<'a>(&self, pixels: impl Iterator<Item = (&'a Pixel, &'a Radiance)>) -> Film {
        const BLUE: Vec3 = Vec3::new(0.05, 0.15, 1.0);
        let mut film = Film::new(self.width, self.height);
        for (p, r) in pixels {
            if p.x >= self.width || p.y >= self.height {
                continue;
            }
            let base = if r.0.is_finite() { r.0.clamp(Vec3::ZERO, Vec3::ONE) } else { Vec3::ZERO };
            film.pixels[(p.y * self.width + p.x) as usize] = if self.is_marked(*p) { base * 0.35 + BLUE * 0.65 } else { base };
        }
        film
    }
}
