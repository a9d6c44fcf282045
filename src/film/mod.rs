//! The film: a linear-RGB image buffer, and its reading and writing (EXR, PNG).
pub mod exr_write;
pub mod io;
pub mod srgb8;
pub use io::{read_exr, write_exr, write_png};
pub use srgb8::linear_to_srgb8;

use glam::Vec3;

#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    /// Row-major from the top row, linear RGB radiance.
    pub pixels: Vec<Vec3>,
}

impl Film {
    pub fn new(width: u32, height: u32) -> Film {
        Film { width, height, pixels: vec![Vec3::ZERO; width as usize * height as usize] }
    }
    pub fn get(&self, x: u32, y: u32) -> Vec3 {
        self.pixels[(y * self.width + x) as usize]
    }
    pub fn mean(&self) -> Vec3 {
        let s = self.pixels.iter().fold(glam::DVec3::ZERO, |a, p| a + p.as_dvec3());
        (s / self.pixels.len().max(1) as f64).as_vec3()
    }
    pub fn count_nan_inf(&self) -> (usize, usize) {
        let nan = self.pixels.iter().filter(|p| p.is_nan()).count();
        let inf = self.pixels.iter().filter(|p| !p.is_nan() && !p.is_finite()).count();
        (nan, inf)
    }
    /// Area-weighted box resampling to `w`×`h` (each output pixel averages the input
    /// over its footprint, with fractional overlaps weighted): the exact box filter for
    /// any size ratio, equal to [`Film::downsample`] for integer factors.
    pub fn resample(&self, w: u32, h: u32) -> Film {
        let mut out = Film::new(w, h);
        let (sx, sy) = (self.width as f64 / w as f64, self.height as f64 / h as f64);
        let spans = |n_out: u32, scale: f64, n_in: u32| -> Vec<Vec<(u32, f64)>> {
            (0..n_out)
                .map(|o| {
                    let (a, b) = (o as f64 * scale, (o as f64 + 1.0) * scale);
                    let (i0, i1) = (a.floor() as u32, (b.ceil() as u32).min(n_in));
                    (i0..i1).map(|i| (i, ((i as f64 + 1.0).min(b) - (i as f64).max(a)) / scale)).filter(|(_, wgt)| *wgt > 0.0).collect()
                })
                .collect()
        };
        let (xs, ys) = (spans(w, sx, self.width), spans(h, sy, self.height));
        for (y, yspan) in ys.iter().enumerate() {
            for (x, xspan) in xs.iter().enumerate() {
                let mut acc = glam::DVec3::ZERO;
                for &(iy, wy) in yspan {
                    for &(ix, wx) in xspan {
                        acc += self.get(ix, iy).as_dvec3() * (wx * wy);
                    }
                }
                out.pixels[y * w as usize + x] = acc.as_vec3();
            }
        }
        out
    }

    /// Box-filter downsampling by an integer factor (for comparing against a reference
    /// made at a larger size).
    pub fn downsample(&self, factor: u32) -> Film {
        let f = factor.max(1);
        let (w, h) = (self.width / f, self.height / f);
        let mut out = Film::new(w, h);
        let inv = 1.0 / (f * f) as f32;
        for y in 0..h {
            for x in 0..w {
                let mut acc = Vec3::ZERO;
                for dy in 0..f {
                    for dx in 0..f {
                        acc += self.get(x * f + dx, y * f + dy);
                    }
                }
                out.pixels[(y * w + x) as usize] = acc * inv;
            }
        }
        out
    }
}

/// The sRGB opto-electronic transfer function (IEC 61966-2-1).
#[inline]
pub fn linear_to_srgb(c: f32) -> f32 {
    if c <= 0.003_130_8 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 }
}

/// Its inverse.
#[inline]
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.040_45 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}
