//! Mitsuba 3 textures → [`Texture`]s: `bitmap` (PNG / JPEG decoded from sRGB, EXR linear,
//! `raw` to keep 8-bit values as they are; `filter_type` bilinear (the default) or
//! nearest; `wrap_mode` repeat, mirror or clamp; `to_uv`) and `checkerboard` (a 2 × 2
//! nearest, repeating texture: exactly Mitsuba's pattern).
//!
//! Texture coordinates: Mitsuba looks a bitmap up with v = 0 on the image's **top** row;
//! photonlab's textures keep row 0 at the bottom (t = 0). Every loader here therefore
//! stores t = 1 − v_Mitsuba on its vertices (an OBJ's `vt` v is flipped by Mitsuba's OBJ
//! reader already, so t = vt there), and a `to_uv` matrix M is conjugated by that flip:
//! with M = [a b c; d e f] on (u, v), photonlab applies [a −b b+c; −d e 1−e−f] on (s, t).
use anyhow::{Context, Result};
use glam::Vec3;

use super::Builder;
use super::props::Obj;
use super::xml::Element;
use crate::scene::desc::{Texture, TextureFilter, TextureSampling, WrapMode};

/// The texture types photonlab reads.
pub const SUPPORTED: &[&str] = &["bitmap", "checkerboard"];

/// The index of the texture for `el` scaled by `weight`, loaded once per element.
pub fn texture(b: &mut Builder, el: &Element, weight: f32) -> Result<u32> {
    let key = (el as *const Element as usize, weight.to_bits());
    if let Some(&t) = b.textures.get(&key) {
        return Ok(t);
    }
    let base_key = (key.0, 1f32.to_bits());
    let base = match b.textures.get(&base_key) {
        Some(&t) => t,
        None => {
            let t = load(b, el)?;
            b.desc.textures.push(t);
            let i = b.desc.textures.len() as u32 - 1;
            b.textures.insert(base_key, i);
            i
        }
    };
    let i = if weight == 1.0 { base } else { scaled_copy(b, base, weight) };
    b.textures.insert(key, i);
    Ok(i)
}

/// A copy of texture `t` with every texel times `weight`; returns its index.
pub fn scaled_copy(b: &mut Builder, t: u32, weight: f32) -> u32 {
    let mut copy = b.desc.textures[t as usize].clone();
    copy.texels.iter_mut().for_each(|x| *x *= weight);
    copy.name = format!("{} x {weight}", copy.name);
    b.desc.textures.push(copy);
    b.desc.textures.len() as u32 - 1
}

fn load(b: &mut Builder, el: &Element) -> Result<Texture> {
    let o = Obj::new(el, b.ids)?;
    let tex = match o.ty {
        "bitmap" => {
            let f = o.string("filename")?.ok_or_else(|| o.loc().error("texture `bitmap` needs a `filename`"))?;
            let path = f.loc.dir().join(&f.value);
            let raw = o.boolean("raw")?.unwrap_or(false);
            let mut t = if raw { load_raw(&path, &f.value) } else { crate::scene::texture_io::load_texture(&path, &f.value) }
                .map_err(|e| f.loc.error(format!("texture `bitmap`: {e:#}")))?;
            let filter = match o.string("filter_type")? {
                None => TextureFilter::Bilinear,
                Some(a) => match a.value.as_str() {
                    "bilinear" => TextureFilter::Bilinear,
                    "nearest" => TextureFilter::Nearest,
                    v => return Err(a.loc.error(format!("unknown filter_type `{v}` (Mitsuba's: bilinear, nearest)"))),
                },
            };
            let wrap = match o.string("wrap_mode")? {
                None => WrapMode::Repeat,
                Some(a) => match a.value.as_str() {
                    "repeat" => WrapMode::Repeat,
                    "mirror" => WrapMode::Mirror,
                    "clamp" => WrapMode::Clamp,
                    v => return Err(a.loc.error(format!("unknown wrap_mode `{v}` (Mitsuba's: repeat, mirror, clamp)"))),
                },
            };
            t.sampling = TextureSampling { filter, wrap, uv_transform: uv_transform(&o)? };
            t
        }
        "checkerboard" => {
            let c0 = o.color("color0")?.unwrap_or(Vec3::splat(0.4));
            let c1 = o.color("color1")?.unwrap_or(Vec3::splat(0.2));
            // Mitsuba: color0 where frac(u) > ½ and frac(v) > ½ agree. Rows bottom-up:
            // the bottom row is v ∈ (½, 1).
            let mut t = Texture::new(format!("checkerboard at {}", o.loc().short()), 2, 2, vec![c1, c0, c0, c1]);
            t.sampling = TextureSampling { filter: TextureFilter::Nearest, wrap: WrapMode::Repeat, uv_transform: uv_transform(&o)? };
            t
        }
        other => return Err(o.loc().unsupported("texture", other, SUPPORTED)),
    };
    o.finish()?;
    Ok(tex)
}

/// `to_uv` in photonlab's (s, t) coordinates (see the module doc).
fn uv_transform(o: &Obj) -> Result<Option<[f32; 6]>> {
    let Some(m) = o.transform("to_uv")? else { return Ok(None) };
    // Mitsuba reads a 2-D affine map from the 4 × 4 matrix's rows and columns 0, 1, 3.
    let (a, b, c) = (m.x_axis.x, m.y_axis.x, m.w_axis.x);
    let (d, e, f) = (m.x_axis.y, m.y_axis.y, m.w_axis.y);
    Ok(Some([a, -b, b + c, -d, e, 1.0 - e - f]))
}

/// An image's values as stored, without the sRGB decode (`raw = true`); rows bottom-up.
fn load_raw(path: &std::path::Path, name: &str) -> Result<Texture> {
    let img = image::open(path).with_context(|| format!("cannot read {}", path.display()))?;
    let (w, h) = (img.width(), img.height());
    if w == 0 || h == 0 {
        anyhow::bail!("empty image {}", path.display());
    }
    let rgb = img.into_rgb32f();
    let mut texels = vec![Vec3::ZERO; (w * h) as usize];
    for (y, row) in rgb.as_raw().chunks_exact(3 * w as usize).enumerate() {
        let dst = (h as usize - 1 - y) * w as usize;
        for (x, px) in row.chunks_exact(3).enumerate() {
            texels[dst + x] = Vec3::new(px[0], px[1], px[2]);
        }
    }
    Ok(Texture::new(name, w, h, texels))
}
