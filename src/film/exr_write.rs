//! An uncompressed, single-part, scan-line OpenEXR file of linear RGB `f32` pixels,
//! written straight from the film (OpenEXR file layout: "The OpenEXR File Layout",
//! openexr.com, sections "Header", "Offset Tables", "Scan Line Based Images").
//!
//! Why not the `image`/`exr` crates' writer: it built the file through per-pixel
//! callbacks and several intermediate copies, and ~16–28 ms of a 500x500 run's output
//! went to it (the longest of a run's output jobs; RLE, its default, found almost no runs
//! in rendered float pixels: 2.99 MB against 3.00 MB raw). This is one pass that lays the
//! bytes out in their final order, a few milliseconds. Reading stays with the `exr` crate
//! (through `image`), which also checks this writer in the tests.
use super::Film;

/// `FLOAT` in a channel list (OpenEXR pixel types: 0 UINT, 1 HALF, 2 FLOAT).
const PIXEL_TYPE_FLOAT: i32 = 2;

fn attribute(out: &mut Vec<u8>, name: &str, kind: &str, value: &[u8]) {
    out.extend_from_slice(name.as_bytes());
    out.push(0);
    out.extend_from_slice(kind.as_bytes());
    out.push(0);
    out.extend_from_slice(&(value.len() as i32).to_le_bytes());
    out.extend_from_slice(value);
}

fn box2i(w: u32, h: u32) -> Vec<u8> {
    [0i32, 0, w as i32 - 1, h as i32 - 1].iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// The file's bytes. Channels are stored in the header's (alphabetical) order B, G, R,
/// one scan line per block (uncompressed files use blocks of one line).
pub fn encode(film: &Film) -> Vec<u8> {
    let (w, h) = (film.width as usize, film.height as usize);
    let mut out = Vec::with_capacity(512 + h * (16 + 12 * w));
    out.extend_from_slice(&20000630i32.to_le_bytes()); // magic number
    out.extend_from_slice(&2u32.to_le_bytes()); // version 2, single-part scan lines
    let mut channels = Vec::new();
    for name in ["B", "G", "R"] {
        channels.extend_from_slice(name.as_bytes());
        channels.push(0);
        channels.extend_from_slice(&PIXEL_TYPE_FLOAT.to_le_bytes());
        channels.extend_from_slice(&[0, 0, 0, 0]); // pLinear, reserved
        channels.extend_from_slice(&1i32.to_le_bytes()); // x sampling
        channels.extend_from_slice(&1i32.to_le_bytes()); // y sampling
    }
    channels.push(0);
    attribute(&mut out, "channels", "chlist", &channels);
    attribute(&mut out, "compression", "compression", &[0]); // NO_COMPRESSION
    attribute(&mut out, "dataWindow", "box2i", &box2i(film.width, film.height));
    attribute(&mut out, "displayWindow", "box2i", &box2i(film.width, film.height));
    attribute(&mut out, "lineOrder", "lineOrder", &[0]); // INCREASING_Y
    attribute(&mut out, "pixelAspectRatio", "float", &1.0f32.to_le_bytes());
    attribute(&mut out, "screenWindowCenter", "v2f", &[0u8; 8]);
    attribute(&mut out, "screenWindowWidth", "float", &1.0f32.to_le_bytes());
    out.push(0); // end of header
    // Offset table: where each line's block starts, from the start of the file.
    let line_bytes = 12 * w;
    let first = out.len() + 8 * h;
    for y in 0..h {
        out.extend_from_slice(&((first + y * (8 + line_bytes)) as u64).to_le_bytes());
    }
    for (y, row) in film.pixels.chunks(w.max(1)).take(h).enumerate() {
        out.extend_from_slice(&(y as i32).to_le_bytes());
        out.extend_from_slice(&(line_bytes as i32).to_le_bytes());
        for channel in [2usize, 1, 0] {
            for p in row {
                out.extend_from_slice(&p[channel].to_le_bytes());
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// The `exr` crate (through `image`) reads every pixel back to the bit, for odd sizes,
    /// a single pixel and special values (negative, zero signs, subnormal, huge, Inf, NaN).
    #[test]
    fn exr_crate_reads_back_every_bit() {
        let specials = [-1.5, -0.0, 0.0, 1e-42, 3.4e38, f32::INFINITY, f32::NEG_INFINITY, 0.25];
        for (w, h) in [(1, 1), (3, 2), (17, 5), (64, 33)] {
            let mut film = Film::new(w, h);
            for (i, p) in film.pixels.iter_mut().enumerate() {
                *p = Vec3::new(specials[i % specials.len()], i as f32 * 0.37, -(i as f32) * 1e-3);
            }
            film.pixels[0].y = f32::NAN;
            let bytes = encode(&film);
            let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::OpenExr).unwrap_or_else(|e| panic!("{w}x{h}: {e}")).to_rgb32f();
            assert_eq!(img.dimensions(), (w, h));
            for (i, (q, p)) in img.pixels().zip(&film.pixels).enumerate() {
                for c in 0..3 {
                    let (a, b) = (q[c], p[c]);
                    assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()), "{w}x{h} pixel {i} channel {c}: {a} != {b}");
                }
            }
        }
    }
}
