//! The framework's own systems: the setup stage spawns the pixels, the output stage
//! assembles the film. They are not swappable.
use super::components::{Hit, Pixel, Radiance, Row};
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
    commands.spawn_batch((0..h).flat_map(move |y| (0..w).map(move |x| (Pixel { y, x }, Row(y), blank, Radiance::default()))));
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
