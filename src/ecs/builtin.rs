//! The framework's own systems: the setup stage spawns the pixels, the output stage
//! assembles the film. They are not swappable.
use super::components::{Hit, Pixel, Radiance};
use super::resources::{FilmRes, RunSettings};
use crate::film::Film;
use crate::geometry::Ray;
use bevy_ecs::prelude::*;
use glam::Vec3;

/// One entity per pixel, spawned row-major so that the archetype table is in row order
/// (shading then walks it in contiguous row chunks).
pub fn spawn_pixels(mut commands: Commands, settings: Res<RunSettings>) {
    let (w, h) = (settings.width, settings.height);
    let blank = Hit { ray: Ray::new(Vec3::ZERO, Vec3::Z), hit: None };
    // An exact-size iterator (a `flat_map` over rows has none), so that bevy reserves the
    // table and the entities once instead of growing them by doubling and copying.
    let n = w as u64 * h as u64;
    commands.spawn_batch((0..n).map(move |i| {
        let (y, x) = ((i / w.max(1) as u64) as u32, (i % w.max(1) as u64) as u32);
        (Pixel { y, x }, blank, Radiance::default())
    }));
}

/// Copies every pixel's radiance into the film.
pub fn assemble_film(q: Query<(&Pixel, &Radiance)>, settings: Res<RunSettings>, mut commands: Commands) {
    let mut film = Film::new(settings.width, settings.height);
    for (p, r) in &q {
        if p.x < film.width && p.y < film.height {
            film.pixels[(p.y * film.width + p.x) as usize] = r.0;
        }
    }
    commands.insert_resource(FilmRes(film));
}
