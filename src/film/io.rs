//! EXR (linear, f32) and PNG (sRGB, exposure, clamp) output; EXR input for references.
//! Files are written to a temporary name and renamed, so an interrupted run never leaves
//! a half-written image under the final name.
use super::{Film, linear_to_srgb8};
use anyhow::{Context, Result};
use glam::Vec3;
use std::path::{Path, PathBuf};

fn tmp_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(".partial");
    path.with_file_name(name)
}

/// Writes `bytes_writer` to a temporary file next to `path`, then renames it into place.
pub fn write_atomically(path: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let tmp = tmp_path(path);
    if let Err(e) = write(&tmp) {
        // A failed write leaves neither a file under the final name nor a stray temporary.
        let _ = std::fs::remove_file(&tmp);
        return Err(e.context(format!("writing {}", tmp.display())));
    }
    std::fs::rename(&tmp, path).with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))
}

/// Linear RGB, f32, uncompressed scan lines ([`super::exr_write`]: any EXR reader,
/// including [`read_exr`], reads it).
pub fn write_exr(film: &Film, path: &Path) -> Result<()> {
    anyhow::ensure!(film.pixels.len() == film.width as usize * film.height as usize, "image buffer size");
    let bytes = super::exr_write::encode(film);
    write_atomically(path, |tmp| Ok(std::fs::write(tmp, &bytes)?))
}

/// sRGB PNG of `film · 2^exposure`, clamped to [0, 1]; NaN shows as magenta so it is seen.
pub fn write_png(film: &Film, path: &Path, exposure: f32) -> Result<()> {
    let img = to_srgb8(film, exposure);
    write_atomically(path, |tmp| {
        img.save_with_format(tmp, image::ImageFormat::Png)?;
        Ok(())
    })
}

/// The film as 8-bit sRGB after `exposure` stops, clamped; non-finite pixels magenta.
/// Rows in parallel (on the caller's rayon pool: the output jobs' own).
pub fn to_srgb8(film: &Film, exposure: f32) -> image::RgbImage {
    use rayon::prelude::*;
    let scale = exposure.exp2();
    let (w, h) = (film.width as usize, film.height as usize);
    let mut bytes = vec![0u8; w * h * 3];
    bytes.par_chunks_mut((w * 3).max(1)).zip(film.pixels.par_chunks(w.max(1))).for_each(|(out, row)| {
        for (o, p) in out.chunks_exact_mut(3).zip(row) {
            let rgb = if p.is_finite() { (*p * scale).to_array().map(linear_to_srgb8) } else { [255, 0, 255] };
            o.copy_from_slice(&rgb);
        }
    });
    // The buffer is exactly w·h·3 bytes, which is all `from_raw` checks.
    image::RgbImage::from_raw(film.width, film.height, bytes).unwrap_or_else(|| image::RgbImage::new(film.width, film.height))
}

/// Refuses a file that is not OpenEXR (by its magic number): references and compared
/// images must hold linear radiance, and a PNG or JPEG (display-encoded, 8 bits, clamped)
/// read as if it did gives error figures that look plausible and are wrong.
pub fn ensure_exr(path: &Path) -> Result<()> {
    use std::io::Read;
    let mut magic = [0u8; 4];
    let mut f = std::fs::File::open(path).with_context(|| format!("reading image {}", path.display()))?;
    if f.read_exact(&mut magic).is_err() || magic != [0x76, 0x2f, 0x31, 0x01] {
        anyhow::bail!("{} is not an OpenEXR file: a reference or compared image must be linear radiance (.exr), not a display image", path.display());
    }
    Ok(())
}

pub fn read_exr(path: &Path) -> Result<Film> {
    ensure_exr(path)?;
    let img = image::open(path).with_context(|| format!("reading image {}", path.display()))?.to_rgb32f();
    let (w, h) = img.dimensions();
    let pixels = img.pixels().map(|p| Vec3::new(p[0], p[1], p[2])).collect();
    Ok(Film { width: w, height: h, pixels })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exr_round_trip_is_exact() {
        let dir = std::env::temp_dir().join(format!("photonlab-exr-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut f = Film::new(3, 2);
        for (i, p) in f.pixels.iter_mut().enumerate() {
            *p = Vec3::new(i as f32 * 0.37, 1e-3 * i as f32, 12.5);
        }
        let path = dir.join("a.exr");
        write_exr(&f, &path).unwrap();
        assert_eq!(read_exr(&path).unwrap(), f);
        assert!(!tmp_path(&path).exists());
        write_png(&f, &dir.join("a.png"), 0.0).unwrap();
        assert!(dir.join("a.png").exists());
        std::fs::remove_dir_all(&dir).ok();
    }
}
