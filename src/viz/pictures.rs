//! The three pictures of the photon map (after the seed's OpenGL viewer, its
//! Figures 1–4), as pure functions of the data so tests can count what they draw.
use glam::Vec3;

use super::RadiusMap;
use super::raster::{display, false_colour, line_3d, plot};
use crate::film::Film;
use crate::photon_map::{Bounds, MapPhoton, PhotonTree};
use crate::scene::Camera;

/// Colour of caustic-map photons (display sRGB), scaled by their brightness.
pub const CAUSTIC_COLOUR: Vec3 = Vec3::new(1.0, 0.85, 0.1);
/// Colour of shadow photons.
pub const SHADOW_COLOUR: Vec3 = Vec3::new(0.15, 0.35, 1.0);
/// Colour of antiphotons (negative power).
pub const ANTI_COLOUR: Vec3 = Vec3::new(1.0, 0.1, 0.1);
/// Colour of kd-tree cell edges.
pub const CELL_COLOUR: Vec3 = Vec3::new(0.3, 1.0, 0.3);

/// How many photons a picture put on the image and how many fell off it (behind the
/// camera or outside the frame).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DrawCounts {
    pub drawn: u64,
    pub offscreen: u64,
}

/// Every photon of each map as one point over black: global photons in the colour of
/// their power (chromaticity, brightness relative to the map's mean), caustic photons in
/// yellow, shadow photons blue, antiphotons red. Maps are drawn in order, shadow photons
/// and antiphotons last so they stay visible.
pub fn photons_picture(camera: &Camera, width: u32, height: u32, maps: &[(&dyn PhotonTree, bool)]) -> (Film, DrawCounts) {
    let mut film = Film::new(width, height);
    let mut counts = DrawCounts::default();
    for special in [false, true] {
        for &(tree, caustic) in maps {
            let photons = &tree.photons().to_vec()[..];
            let mean = mean_luminance(photons);
            for p in photons {
                let is_special = p.has(MapPhoton::FLAG_SHADOW) || p.has(MapPhoton::FLAG_ANTI) || p.power().min_element() < 0.0;
                if is_special != special {
                    continue;
                }
                let colour = photon_colour(p, caustic, mean);
                if plot(&mut film, camera, p.position(), display(colour)) {
                    counts.drawn += 1;
                } else {
                    counts.offscreen += 1;
                }
            }
        }
    }
    (film, counts)
}

fn luminance(c: Vec3) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

fn mean_luminance(photons: &[MapPhoton]) -> f32 {
    let (sum, n) = photons.iter().map(|p| luminance(p.power())).filter(|l| *l > 0.0 && l.is_finite()).fold((0.0f64, 0u64), |(s, n), l| (s + l as f64, n + 1));
    if n > 0 { (sum / n as f64) as f32 } else { 1.0 }
}

/// The display colour of one photon (see [`photons_picture`]).
pub fn photon_colour(p: &MapPhoton, caustic: bool, mean_lum: f32) -> Vec3 {
    if p.has(MapPhoton::FLAG_SHADOW) {
        return SHADOW_COLOUR;
    }
    let power = p.power();
    if p.has(MapPhoton::FLAG_ANTI) || power.min_element() < 0.0 {
        return ANTI_COLOUR;
    }
    let brightness = (luminance(power) / (2.0 * mean_lum.max(1e-30))).clamp(0.3, 1.0);
    if caustic {
        return CAUSTIC_COLOUR * brightness;
    }
    let m = power.max_element();
    if m > 0.0 && m.is_finite() { power / m * brightness } else { Vec3::splat(0.3) }
}

/// The edges of `boxes` (a tree's leaf cells) over `background` dimmed to a quarter, or
/// over black: the seed's Figure 1 view of where a tree puts its planes.
pub fn kdtree_picture(camera: &Camera, width: u32, height: u32, boxes: &[Bounds], background: Option<&Film>) -> Film {
    let mut film = match background {
        Some(b) if (b.width, b.height) == (width, height) => {
            Film { width, height, pixels: b.pixels.iter().map(|p| if p.is_finite() { *p * 0.25 } else { Vec3::ZERO }).collect() }
        }
        _ => Film::new(width, height),
    };
    let c = display(CELL_COLOUR);
    for b in boxes {
        if b.is_empty() || !b.min.is_finite() || !b.max.is_finite() {
            continue;
        }
        let corner = |i: usize| {
            Vec3::new(if i & 1 == 0 { b.min.x } else { b.max.x }, if i & 2 == 0 { b.min.y } else { b.max.y }, if i & 4 == 0 { b.min.z } else { b.max.z })
        };
        for i in 0..8usize {
            for bit in [1usize, 2, 4] {
                if i & bit == 0 {
                    line_3d(&mut film, camera, corner(i), corner(i | bit), 8, c);
                }
            }
        }
    }
    film
}

/// The radius map as false colour, 0 (blue) to the largest radius (red); pixels
/// without a radius (NaN) are black. Returns the picture and the largest radius.
pub fn radius_picture(map: &RadiusMap) -> (Film, f32) {
    let r_max = map.radius.iter().copied().filter(|r| r.is_finite()).fold(0.0f32, f32::max);
    let mut film = Film::new(map.width, map.height);
    for (o, &r) in film.pixels.iter_mut().zip(&map.radius) {
        *o = if r.is_finite() && r_max > 0.0 { display(false_colour(r / r_max)) } else { Vec3::ZERO };
    }
    (film, r_max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::photon_map::synthetic;
    use crate::scene::{CameraDesc, Projection};
    use crate::systems::photon_tree::median;
    use glam::Vec2;

    fn camera(w: u32, h: u32) -> Camera {
        let d = CameraDesc {
            position: Vec3::new(0.5, 0.5, 3.0),
            look_at: Vec3::new(0.5, 0.5, 0.0),
            up: Vec3::Y,
            projection: Projection::Perspective { fov_deg: 30.0 },
        };
        Camera::new(&d, w, h)
    }

    /// Every photon is drawn or counted off-screen, and the drawn ones land on exactly
    /// the pixels their projections fall in.
    #[test]
    fn draws_every_photon_on_screen() {
        let (w, h) = (64, 48);
        let cam = camera(w, h);
        // A grid of photons, one per pixel-sized step, partly outside the view, plus
        // some behind the camera.
        let mut photons: Vec<MapPhoton> = Vec::new();
        for i in 0..40 {
            for j in 0..40 {
                let p = Vec3::new(-0.5 + i as f32 * 0.05, -0.5 + j as f32 * 0.05, 0.0);
                photons.push(synthetic::photon(p, Vec3::Z, i * 40 + j));
            }
        }
        for i in 0..10 {
            photons.push(synthetic::photon(Vec3::new(0.5, 0.5, 5.0 + i as f32), Vec3::Z, 9000 + i));
        }
        let expected =
            photons.iter().filter(|p| cam.project(p.position()).is_some_and(|f| f.x >= 0.0 && f.y >= 0.0 && f.x < w as f32 && f.y < h as f32)).count() as u64;
        let n = photons.len() as u64;
        let tree = median::build(photons, &Default::default());
        let (film, counts) = photons_picture(&cam, w, h, &[(&tree as &dyn PhotonTree, false)]);
        assert_eq!((film.width, film.height), (w, h));
        assert_eq!(counts.drawn, expected);
        assert_eq!(counts.drawn + counts.offscreen, n);
        assert!(counts.offscreen >= 10);
        // Distinct photons 0.05 apart are more than a pixel apart here: one lit pixel each.
        let lit = film.pixels.iter().filter(|p| p.max_element() > 0.0).count() as u64;
        assert_eq!(lit, expected);
    }

    #[test]
    fn colours_tell_the_kinds_apart() {
        let mut p = synthetic::photon(Vec3::ZERO, Vec3::Z, 3); // i % 4 == 3: no flags
        let global = photon_colour(&p, false, 1.0);
        let caustic = photon_colour(&p, true, 1.0);
        assert_ne!(global, caustic);
        p.set_flags(MapPhoton::FLAG_SHADOW);
        assert_eq!(photon_colour(&p, false, 1.0), SHADOW_COLOUR);
        let anti = MapPhoton::new(Vec3::ZERO, -Vec3::Z, Vec3::Z, Vec3::splat(-1.0), MapPhoton::FLAG_ANTI, 0, 0);
        assert_eq!(photon_colour(&anti, false, 1.0), ANTI_COLOUR);
    }

    /// A single box in front of the camera draws its edges: the corners' pixels are lit.
    #[test]
    fn box_edges_reach_the_projected_corners() {
        let (w, h) = (80, 80);
        let cam = camera(w, h);
        let b = Bounds::new(Vec3::new(0.2, 0.2, -0.2), Vec3::new(0.8, 0.8, 0.2));
        let film = kdtree_picture(&cam, w, h, &[b], None);
        for corner in [Vec3::new(0.2, 0.2, 0.2), Vec3::new(0.8, 0.8, -0.2)] {
            let f: Vec2 = cam.project(corner).unwrap();
            let near = (-1i32..=1).flat_map(|dx| (-1i32..=1).map(move |dy| (dx, dy))).any(|(dx, dy)| {
                let (x, y) = ((f.x as i32 + dx).clamp(0, w as i32 - 1) as u32, (f.y as i32 + dy).clamp(0, h as i32 - 1) as u32);
                film.get(x, y).max_element() > 0.0
            });
            assert!(near, "corner {corner} at {f} not drawn");
        }
        let lit = film.pixels.iter().filter(|p| p.max_element() > 0.0).count();
        assert!(lit > 4 * 20 && lit < (w * h / 3) as usize, "{lit} pixels lit");
    }

    #[test]
    fn radius_picture_has_the_map_size_and_black_holes() {
        let map = RadiusMap { width: 3, height: 2, radius: vec![0.0, 0.5, 1.0, f32::NAN, 0.25, 2.0], what: "test".into() };
        let (film, r_max) = radius_picture(&map);
        assert_eq!((film.width, film.height, r_max), (3, 2, 2.0));
        assert_eq!(film.get(0, 1), Vec3::ZERO);
        assert!(film.get(2, 1).x > film.get(2, 1).z, "largest radius is red");
    }
}
