//! Reading albedo textures into linear RGB [`Texture`]s.
//!
//! The seed's textures are binary PPM (P6) files holding **sRGB-encoded** 8-bit values
//! (docs/seed_format.md, "Materials"). Rendering works in linear RGB, so every texel goes through the
//! exact sRGB electro-optical transfer function (IEC 61966-2-1) once, at load time, rather
//! than on every lookup. Rows are flipped so that row 0 is the bottom of the image (t = 0),
//! which is what [`Texture::lookup`] expects.
//!
//! PPM is parsed here (the format is a dozen lines of header logic, and owning it gives
//! precise error messages); other formats an MTL file may name (PNG, EXR, PAM/PGM) go
//! through the `image` crate with the features enabled in `Cargo.toml`.
use std::path::Path;

use anyhow::{Context, Result, bail};
use glam::Vec3;

use super::desc::Texture;

/// The exact sRGB EOTF: encoded value in 0..1 → linear value (IEC 61966-2-1, eq. for
/// `C_linear`). Values above 1 take the power branch, so over-range colours stay
/// monotone.
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}

/// [`srgb_to_linear`] per channel.
pub fn srgb_to_linear_rgb(c: Vec3) -> Vec3 {
    Vec3::new(srgb_to_linear(c.x), srgb_to_linear(c.y), srgb_to_linear(c.z))
}

/// Largest texture accepted, in texels: far above any scene texture, small enough that a
/// corrupt header cannot make us allocate gigabytes.
const MAX_TEXELS: u64 = 1 << 28;

/// Loads an sRGB-encoded image file as a linear-RGB texture named `name`. `.ppm` files use
/// [`parse_ppm`]; anything else goes through the `image` crate.
pub fn load_texture(path: &Path, name: &str) -> Result<Texture> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read texture {}", path.display()))?;
    let is_ppm = path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("ppm")) || bytes.starts_with(b"P6");
    if is_ppm {
        parse_ppm(&bytes, name).with_context(|| format!("texture {}", path.display()))
    } else {
        decode_with_image(&bytes, name).with_context(|| format!("texture {}", path.display()))
    }
}

/// Parses a binary PPM (P6, maxval 1..=65535, one or two bytes per sample, `#` comments
/// allowed in the header) holding sRGB-encoded values.
pub fn parse_ppm(bytes: &[u8], name: &str) -> Result<Texture> {
    let mut pos = 0usize;
    let magic = header_token(bytes, &mut pos).context("empty file")?;
    if magic != b"P6" {
        bail!("not a binary PPM: magic number {:?}, expected \"P6\"", String::from_utf8_lossy(magic));
    }
    let width = header_number(bytes, &mut pos, "width")?;
    let height = header_number(bytes, &mut pos, "height")?;
    let maxval = header_number(bytes, &mut pos, "maxval")?;
    if width == 0 || height == 0 {
        bail!("empty image ({width} x {height})");
    }
    if maxval == 0 || maxval > 65535 {
        bail!("maxval {maxval} outside 1..=65535");
    }
    let texels = width as u64 * height as u64;
    if texels > MAX_TEXELS {
        bail!("image too large ({width} x {height})");
    }
    // Exactly one whitespace byte separates the header from the raster.
    if !bytes.get(pos).is_some_and(|b| b.is_ascii_whitespace()) {
        bail!("missing whitespace after the header");
    }
    pos += 1;
    let bytes_per_sample = if maxval < 256 { 1 } else { 2 };
    let need = texels as usize * 3 * bytes_per_sample;
    let raster = bytes.get(pos..).unwrap_or(&[]);
    if raster.len() < need {
        bail!("truncated raster: {} bytes, expected {need} for {width} x {height}", raster.len());
    }
    // A lookup table makes the decode one load per sample for the common 8-bit case.
    let lut: Vec<f32> = (0..=maxval).map(|v| srgb_to_linear(v as f32 / maxval as f32)).collect();
    let sample = |i: usize| -> f32 {
        let v = if bytes_per_sample == 1 { raster[i] as usize } else { ((raster[2 * i] as usize) << 8) | raster[2 * i + 1] as usize };
        lut[v.min(maxval as usize)]
    };
    let (w, h) = (width as usize, height as usize);
    let mut out = vec![Vec3::ZERO; w * h];
    for (file_row, dst_row) in (0..h).zip((0..h).rev()) {
        let dst = &mut out[dst_row * w..(dst_row + 1) * w];
        for (x, texel) in dst.iter_mut().enumerate() {
            let i = (file_row * w + x) * 3;
            *texel = Vec3::new(sample(i), sample(i + 1), sample(i + 2));
        }
    }
    Ok(Texture::new(name, width, height, out))
}

/// Skips whitespace and `#` comments, then returns the next header token.
fn header_token<'a>(bytes: &'a [u8], pos: &mut usize) -> Option<&'a [u8]> {
    loop {
        match bytes.get(*pos) {
            Some(b) if b.is_ascii_whitespace() => *pos += 1,
            Some(b'#') => {
                while bytes.get(*pos).is_some_and(|&b| b != b'\n' && b != b'\r') {
                    *pos += 1;
                }
            }
            Some(_) => break,
            None => return None,
        }
    }
    let start = *pos;
    while bytes.get(*pos).is_some_and(|b| !b.is_ascii_whitespace() && *b != b'#') {
        *pos += 1;
    }
    Some(&bytes[start..*pos])
}

fn header_number(bytes: &[u8], pos: &mut usize, what: &str) -> Result<u32> {
    let tok = header_token(bytes, pos).with_context(|| format!("truncated header: no {what}"))?;
    std::str::from_utf8(tok).ok().and_then(|s| s.parse::<u32>().ok()).with_context(|| format!("bad {what} {:?} in header", String::from_utf8_lossy(tok)))
}

/// Non-PPM images (PNG, EXR...) via the `image` crate. EXR is already linear; everything
/// else is taken as sRGB-encoded, as MTL `map_Kd` images conventionally are.
fn decode_with_image(bytes: &[u8], name: &str) -> Result<Texture> {
    let format = image::guess_format(bytes).context("unknown image format")?;
    let img = image::load_from_memory_with_format(bytes, format).context("cannot decode image")?;
    let (width, height) = (img.width(), img.height());
    if width == 0 || height == 0 || width as u64 * height as u64 > MAX_TEXELS {
        bail!("unsupported image size {width} x {height}");
    }
    let linear_input = format == image::ImageFormat::OpenExr;
    let rgb = img.into_rgb32f();
    let (w, h) = (width as usize, height as usize);
    let mut out = vec![Vec3::ZERO; w * h];
    for (y, row) in rgb.as_raw().chunks_exact(3 * w).enumerate() {
        let dst_row = h - 1 - y;
        for (x, px) in row.chunks_exact(3).enumerate() {
            let c = Vec3::new(px[0], px[1], px[2]);
            out[dst_row * w + x] = if linear_input { c } else { srgb_to_linear_rgb(c) };
        }
    }
    Ok(Texture::new(name, width, height, out))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ppm(w: u32, h: u32, maxval: u32, data: &[u8]) -> Vec<u8> {
        let mut v = format!("P6\n# a comment\n{w} {h}\n{maxval}\n").into_bytes();
        v.extend_from_slice(data);
        v
    }

    #[test]
    fn srgb_eotf_matches_the_standard() {
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-6);
        // Linear segment and the power segment meet continuously at 0.04045.
        let a = srgb_to_linear(0.04045);
        let b = srgb_to_linear(0.04045 + 1e-6);
        assert!((a - 0.04045 / 12.92).abs() < 1e-7 && (b - a).abs() < 1e-6);
        // Known value: sRGB 0.5 is ~0.21404 linear.
        assert!((srgb_to_linear(0.5) - 0.214_041_14).abs() < 1e-5);
        // Monotone.
        let mut prev = -1.0;
        for i in 0..=255 {
            let l = srgb_to_linear(i as f32 / 255.0);
            assert!(l > prev);
            prev = l;
        }
    }

    #[test]
    fn ppm_rows_are_stored_bottom_up_and_decoded() {
        // 2 x 2 image: top row red, white; bottom row black, sRGB 128 grey.
        let data = [255, 0, 0, 255, 255, 255, 0, 0, 0, 128, 128, 128];
        let t = parse_ppm(&ppm(2, 2, 255, &data), "t").unwrap();
        assert_eq!((t.width, t.height), (2, 2));
        // t = 0 is the last row of the file.
        assert_eq!(t.lookup(glam::Vec2::new(0.25, 0.25)), Vec3::ZERO);
        let g = srgb_to_linear(128.0 / 255.0);
        assert!((t.lookup(glam::Vec2::new(0.75, 0.25)) - Vec3::splat(g)).abs().max_element() < 1e-6);
        assert_eq!(t.lookup(glam::Vec2::new(0.25, 0.75)), Vec3::X);
        assert_eq!(t.lookup(glam::Vec2::new(0.75, 0.75)), Vec3::ONE);
    }

    #[test]
    fn sixteen_bit_ppm() {
        let data = [0xff, 0xff, 0, 0, 0x80, 0x00];
        let t = parse_ppm(&ppm(1, 1, 65535, &data), "t").unwrap();
        let expect = Vec3::new(1.0, 0.0, srgb_to_linear(32768.0 / 65535.0));
        assert!((t.texels[0] - expect).abs().max_element() < 1e-6);
    }

    #[test]
    fn bad_ppms_are_errors() {
        assert!(parse_ppm(b"", "t").is_err());
        assert!(parse_ppm(b"P3\n1 1\n255\n0 0 0", "t").is_err());
        assert!(parse_ppm(b"P6\n1", "t").is_err());
        assert!(parse_ppm(b"P6\n0 1 255\n", "t").is_err());
        assert!(parse_ppm(b"P6\n1 1 70000\n", "t").is_err());
        assert!(parse_ppm(&ppm(2, 2, 255, &[0; 11]), "t").is_err());
        assert!(parse_ppm(b"P6\n99999 99999 255\n", "t").is_err());
    }
}
