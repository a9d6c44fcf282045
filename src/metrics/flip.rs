//! FLIP (Andersson, Nilsson, Akenine-Möller, Oskarsson, Åström and Fairchild 2020, "FLIP: A
//! Difference Evaluator for Alternating Images", Proc. ACM Comput. Graph. Interact. Tech.
//! 3(2)): the perceived difference between a test image and its reference when a viewer
//! flips between them, per pixel in [0, 1], and its mean over the image — the single
//! number the authors recommend and rendering papers report.
//!
//! Computed by NVIDIA's reference implementation (the C++ FLIP, through the `nv-flip`
//! crate), as **LDR-FLIP on the sRGB 8-bit images** a reader sees: the run's `image.png`
//! (its `output.exposure`, clamped, sRGB-encoded) against the reference tone-mapped the
//! same way. Why not HDR-FLIP: the binding exposes only the LDR path, and the images
//! compared here are the ones people look at (the blotches of a first-hit photon lookup
//! are visible in the PNG, whatever the linear values); LDR-FLIP on tone-mapped images is
//! also what most rendering papers report. At 67 pixels per degree (the FLIP default: a
//! 0.7 m wide 4K monitor seen from 0.7 m).
use anyhow::{Result, bail};

/// Pixels per degree of visual angle at which differences are judged.
pub const PIXELS_PER_DEGREE: f32 = nv_flip::DEFAULT_PIXELS_PER_DEGREE;

/// A FLIP error map and its mean.
#[derive(Clone, Debug)]
pub struct FlipError {
    /// Mean over pixels (in f64, in pixel order).
    pub mean: f64,
    /// Per-pixel FLIP in [0, 1], row-major from the top left.
    pub map: Vec<f32>,
    pub width: u32,
    pub height: u32,
}

/// LDR-FLIP of `test` against `reference` (sRGB 8-bit, same size).
pub fn flip_srgb8(test: &image::RgbImage, reference: &image::RgbImage) -> Result<FlipError> {
    let (w, h) = test.dimensions();
    if reference.dimensions() != (w, h) {
        bail!("FLIP: the test image is {w}x{h}, the reference {}x{}", reference.width(), reference.height());
    }
    if w == 0 || h == 0 {
        bail!("FLIP: empty image");
    }
    let r = nv_flip::FlipImageRgb8::with_data(w, h, reference.as_raw());
    let t = nv_flip::FlipImageRgb8::with_data(w, h, test.as_raw());
    let map = nv_flip::flip(r, t, PIXELS_PER_DEGREE).to_vec();
    let mean = map.iter().map(|&v| v as f64).sum::<f64>() / map.len() as f64;
    Ok(FlipError { mean, map, width: w, height: h })
}

impl FlipError {
    /// The error map in the magma colour map (black: no visible difference; yellow-white:
    /// FLIP 1), FLIP's own visualisation, so maps read as in the FLIP paper and tool.
    pub fn picture(&self) -> Result<image::RgbImage> {
        let values = nv_flip::FlipImageFloat::with_data(self.width, self.height, &self.map);
        let rgb = values.apply_color_lut(&nv_flip::magma_lut()).to_vec();
        image::RgbImage::from_raw(self.width, self.height, rgb).ok_or_else(|| anyhow::anyhow!("FLIP map buffer size"))
    }

    /// Writes [`FlipError::picture`] as a PNG.
    pub fn write_picture(&self, path: &std::path::Path) -> Result<()> {
        let map = self.picture()?;
        crate::film::io::write_atomically(path, |tmp| Ok(map.save_with_format(tmp, image::ImageFormat::Png)?))
    }
}

/// A horizontal bar of the FLIP map's colours, 0 (left) to 1 (right), for reports.
pub fn write_colour_bar(path: &std::path::Path, width: u32, height: u32) -> Result<()> {
    let ramp: Vec<f32> = (0..width).map(|x| x as f32 / (width.max(2) - 1) as f32).collect();
    let row = FlipError { mean: 0.0, map: ramp, width, height: 1 }.picture()?;
    let bar = image::RgbImage::from_fn(width, height, |x, _| *row.get_pixel(x, 0));
    crate::film::io::write_atomically(path, |tmp| Ok(bar.save_with_format(tmp, image::ImageFormat::Png)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_images_have_no_difference_and_sizes_must_agree() {
        let a = image::RgbImage::from_fn(16, 12, |x, y| image::Rgb([(x * 15) as u8, (y * 20) as u8, 128]));
        let f = flip_srgb8(&a, &a).unwrap();
        assert_eq!(f.mean, 0.0);
        assert!(f.map.iter().all(|&v| v == 0.0));
        let mut b = a.clone();
        b.put_pixel(8, 6, image::Rgb([255, 0, 0]));
        let f = flip_srgb8(&b, &a).unwrap();
        // Seen where it is: the map peaks at the changed pixel.
        let peak = (0..f.map.len()).max_by(|&a, &b| f.map[a].total_cmp(&f.map[b])).unwrap();
        assert!(f.mean > 0.0 && peak == 6 * 16 + 8 && f.map[peak] > 0.1, "peak {peak}: {}", f.map[peak]);
        assert!(flip_srgb8(&a, &image::RgbImage::new(16, 11)).is_err());
        // The picture: magma's black where nothing differs.
        let p = f.picture().unwrap();
        assert_eq!(p.dimensions(), (16, 12));
        assert!(p.get_pixel(0, 0).0.iter().all(|&c| c < 8), "{:?}", p.get_pixel(0, 0));
    }
}
