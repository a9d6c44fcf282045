//! The little rasteriser behind the debug pictures: points, clipped line segments and a
//! false-colour ramp, all into a linear-RGB [`Film`] (written as sRGB PNG, so colours
//! given here in display terms are converted with [`srgb_to_linear`]).
use glam::{Vec2, Vec3};

use crate::film::{Film, srgb_to_linear};
use crate::scene::Camera;

/// A display-space (sRGB) colour as the linear value that `write_png` shows as it.
pub fn display(c: Vec3) -> Vec3 {
    Vec3::new(srgb_to_linear(c.x), srgb_to_linear(c.y), srgb_to_linear(c.z))
}

/// The pixel a film position falls in, if it is inside the image.
#[inline]
pub fn pixel_of(f: Vec2, w: u32, h: u32) -> Option<(u32, u32)> {
    if f.x >= 0.0 && f.y >= 0.0 && f.x < w as f32 && f.y < h as f32 { Some((f.x as u32, f.y as u32)) } else { None }
}

/// Sets the pixel under world point `p` to `c`; false if `p` is behind the camera or
/// off the image.
pub fn plot(film: &mut Film, camera: &Camera, p: Vec3, c: Vec3) -> bool {
    let Some((x, y)) = camera.project(p).and_then(|f| pixel_of(f, film.width, film.height)) else { return false };
    film.pixels[(y * film.width + x) as usize] = c;
    true
}

/// Clips the 2-D segment a–b to the rectangle [lo, hi] (Liang & Barsky 1984).
pub fn clip_segment(a: Vec2, b: Vec2, lo: Vec2, hi: Vec2) -> Option<(Vec2, Vec2)> {
    let d = b - a;
    let (mut t0, mut t1) = (0.0f32, 1.0f32);
    for (p, q) in [(-d.x, a.x - lo.x), (d.x, hi.x - a.x), (-d.y, a.y - lo.y), (d.y, hi.y - a.y)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    Some((a + d * t0, a + d * t1))
}

/// Draws the film-space segment a–b (a DDA over its longer axis, clipped to the image).
pub fn line_2d(film: &mut Film, a: Vec2, b: Vec2, c: Vec3) {
    let hi = Vec2::new(film.width as f32 - 1e-3, film.height as f32 - 1e-3);
    let Some((a, b)) = clip_segment(a, b, Vec2::ZERO, hi) else { return };
    let steps = (b - a).abs().max_element().ceil().max(1.0) as u32;
    for i in 0..=steps {
        let p = a + (b - a) * (i as f32 / steps as f32);
        if let Some((x, y)) = pixel_of(p, film.width, film.height) {
            film.pixels[(y * film.width + x) as usize] = c;
        }
    }
}

/// Draws the world-space segment a–b seen from `camera`, in `pieces` sub-segments so a
/// segment that passes behind the camera still shows its visible part.
pub fn line_3d(film: &mut Film, camera: &Camera, a: Vec3, b: Vec3, pieces: u32, c: Vec3) {
    let pieces = pieces.max(1);
    let mut prev = camera.project(a);
    for i in 1..=pieces {
        let next = camera.project(a.lerp(b, i as f32 / pieces as f32));
        if let (Some(p), Some(q)) = (prev, next) {
            line_2d(film, p, q, c);
        }
        prev = next;
    }
}

/// A blue → cyan → green → yellow → red ramp for t in [0, 1] (display colours).
pub fn false_colour(t: f32) -> Vec3 {
    const STOPS: [[f32; 3]; 5] = [[0.15, 0.1, 0.6], [0.1, 0.6, 0.95], [0.2, 0.85, 0.3], [0.98, 0.85, 0.1], [0.85, 0.1, 0.05]];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 } * (STOPS.len() - 1) as f32;
    let i = (t.floor() as usize).min(STOPS.len() - 2);
    let f = t - i as f32;
    Vec3::from_array(STOPS[i]).lerp(Vec3::from_array(STOPS[i + 1]), f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_keeps_inside_and_cuts_outside() {
        let (lo, hi) = (Vec2::ZERO, Vec2::splat(10.0));
        assert_eq!(clip_segment(Vec2::new(1.0, 1.0), Vec2::new(2.0, 3.0), lo, hi), Some((Vec2::new(1.0, 1.0), Vec2::new(2.0, 3.0))));
        let (a, b) = clip_segment(Vec2::new(-10.0, 5.0), Vec2::new(20.0, 5.0), lo, hi).unwrap();
        assert!((a - Vec2::new(0.0, 5.0)).length() < 1e-5 && (b - Vec2::new(10.0, 5.0)).length() < 1e-5);
        assert_eq!(clip_segment(Vec2::new(-1.0, -1.0), Vec2::new(-5.0, 20.0), lo, hi), None);
    }

    #[test]
    fn a_horizontal_line_sets_one_pixel_per_column() {
        let mut f = Film::new(16, 8);
        line_2d(&mut f, Vec2::new(-5.0, 3.5), Vec2::new(40.0, 3.5), Vec3::ONE);
        let lit: Vec<usize> = (0..f.pixels.len()).filter(|&i| f.pixels[i] == Vec3::ONE).collect();
        assert_eq!(lit.len(), 16);
        assert!(lit.iter().all(|&i| i / 16 == 3));
    }

    #[test]
    fn ramp_runs_from_blue_to_red() {
        assert!(false_colour(0.0).z > false_colour(0.0).x);
        assert!(false_colour(1.0).x > false_colour(1.0).z);
        assert_eq!(false_colour(f32::NAN), false_colour(0.0));
    }
}
