//! Mesh files of `obj` and `ply` shapes, read into an object-space [`Mesh`]: OBJ through
//! `tobj` (after [`crate::scene::obj::find_obj_problem`] names a malformed line, as the
//! plain-OBJ loader does), PLY (ASCII and binary) through `ply-rs-bw`.
//!
//! As Mitsuba 3 reads them: polygons are split into fans; an OBJ's materials (`mtllib`,
//! `usemtl`) are ignored (the shape's BSDF applies); vertex normals are kept for
//! interpolated shading; texture coordinates: Mitsuba flips an OBJ's v
//! (`flip_tex_coords`, default true) and keeps a PLY's (default false), so photonlab's
//! t is the OBJ's v and 1 − the PLY's v (see [`super::textures`]).
use std::path::Path;

use anyhow::Result;
use glam::{Vec2, Vec3};
use ply_rs_bw::parser::Parser;
use ply_rs_bw::ply::{DefaultElement, Property};

use super::tessellate::Mesh;
use super::xml::Attr;
use crate::error::ParseError;

/// Reads an OBJ; `at` is the XML `filename` attribute (missing files are reported there).
pub fn load_obj(path: &Path, flip_tex_coords: bool, at: &Attr) -> Result<Mesh> {
    if !path.is_file() {
        return Err(at.loc.error(format!("shape `obj`: no mesh file {}", path.display())));
    }
    let text = crate::scene::load::read_scene_text(path)?;
    if let Some((line, col, msg)) = crate::scene::obj::find_obj_problem(&text) {
        return Err(ParseError::new(path, line, col, msg).into());
    }
    // tobj reads `mtllib` / `usemtl` only when split by a space (see scene::obj).
    let text = text.replace('\t', " ");
    let opts = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
    let (models, _) = tobj::load_obj_buf(&mut text.as_bytes(), &opts, |_| Ok((Vec::new(), Default::default())))
        .map_err(|e| at.loc.error(format!("shape `obj`: {}: {e}", path.display())))?;
    let mut m = Mesh::default();
    let all_normals = models.iter().all(|md| !md.mesh.normals.is_empty() && md.mesh.normals.len() == md.mesh.positions.len());
    let all_uvs = models.iter().all(|md| !md.mesh.texcoords.is_empty() && md.mesh.texcoords.len() / 2 == md.mesh.positions.len() / 3);
    for md in &models {
        let mesh = &md.mesh;
        let base = m.positions.len() as u32;
        let count = mesh.positions.len() / 3;
        m.positions.extend(mesh.positions.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2])));
        if all_normals {
            m.normals.extend(mesh.normals.chunks_exact(3).map(|n| Vec3::new(n[0], n[1], n[2])));
        }
        if all_uvs {
            m.uvs.extend(mesh.texcoords.chunks_exact(2).map(|t| Vec2::new(t[0], if flip_tex_coords { t[1] } else { 1.0 - t[1] })));
        }
        for f in mesh.indices.chunks_exact(3) {
            if f.iter().any(|&i| i as usize >= count) {
                return Err(at.loc.error(format!("shape `obj`: {}: a face index is out of range", path.display())));
            }
            m.faces.push([base + f[0], base + f[1], base + f[2]]);
        }
    }
    Ok(m)
}

/// Reads a PLY (ASCII or binary); errors name the PLY's line where the reader knows it.
pub fn load_ply(path: &Path, flip_tex_coords: bool, at: &Attr) -> Result<Mesh> {
    let file = std::fs::File::open(path).map_err(|e| at.loc.error(format!("shape `ply`: cannot open mesh file {}: {e}", path.display())))?;
    let mut reader = std::io::BufReader::new(file);
    let ply = Parser::<DefaultElement>::new().read_ply(&mut reader).map_err(|e| match e.line() {
        Some(line) => anyhow::Error::new(ParseError::new(path, line, 1, format!("PLY: {e}"))),
        None => at.loc.error(format!("shape `ply`: {}: {e}", path.display())),
    })?;
    let bad = |msg: String| at.loc.error(format!("shape `ply`: {}: {msg}", path.display()));
    let vertices = ply.payload.get("vertex").ok_or_else(|| bad("no `vertex` element".into()))?;
    let first = vertices.first();
    let has = |k: &str| first.is_some_and(|v| v.contains_key(k));
    let uv_keys = [("u", "v"), ("s", "t"), ("texture_u", "texture_v"), ("texture_s", "texture_t")].into_iter().find(|(u, v)| has(u) && has(v));
    let with_normals = has("nx") && has("ny") && has("nz");
    let mut m = Mesh::default();
    for (i, v) in vertices.iter().enumerate() {
        let get = |k: &str| -> Result<f32> {
            v.get(k).and_then(scalar).filter(|x| x.is_finite()).ok_or_else(|| bad(format!("vertex {i}: `{k}` is missing or not a finite number")))
        };
        m.positions.push(Vec3::new(get("x")?, get("y")?, get("z")?));
        if with_normals {
            m.normals.push(Vec3::new(get("nx")?, get("ny")?, get("nz")?));
        }
        if let Some((u, vk)) = uv_keys {
            let (s, t) = (get(u)?, get(vk)?);
            m.uvs.push(Vec2::new(s, if flip_tex_coords { t } else { 1.0 - t }));
        }
    }
    let n = m.positions.len() as u64;
    for (i, f) in ply.payload.get("face").map_or(&[][..], |f| &f[..]).iter().enumerate() {
        let list =
            f.get("vertex_indices").or_else(|| f.get("vertex_index")).and_then(index_list).ok_or_else(|| bad(format!("face {i}: no `vertex_indices` list")))?;
        if list.len() < 3 {
            return Err(bad(format!("face {i} has {} vertices (at least 3)", list.len())));
        }
        if let Some(&k) = list.iter().find(|&&k| k >= n) {
            return Err(bad(format!("face {i}: vertex index {k} out of range ({n} vertices)")));
        }
        for w in 1..list.len() - 1 {
            m.faces.push([list[0] as u32, list[w] as u32, list[w + 1] as u32]);
        }
    }
    Ok(m)
}

fn scalar(p: &Property) -> Option<f32> {
    Some(match *p {
        Property::Char(x) => x as f32,
        Property::UChar(x) => x as f32,
        Property::Short(x) => x as f32,
        Property::UShort(x) => x as f32,
        Property::Int(x) => x as f32,
        Property::UInt(x) => x as f32,
        Property::Float(x) => x,
        Property::Double(x) => x as f32,
        _ => return None,
    })
}

/// A face's index list; negative indices give `u64::MAX` (out of range).
fn index_list(p: &Property) -> Option<Vec<u64>> {
    let neg = |x: i64| u64::try_from(x).unwrap_or(u64::MAX);
    Some(match p {
        Property::ListChar(v) => v.iter().map(|&x| neg(x as i64)).collect(),
        Property::ListUChar(v) => v.iter().map(|&x| x as u64).collect(),
        Property::ListShort(v) => v.iter().map(|&x| neg(x as i64)).collect(),
        Property::ListUShort(v) => v.iter().map(|&x| x as u64).collect(),
        Property::ListInt(v) => v.iter().map(|&x| neg(x as i64)).collect(),
        Property::ListUInt(v) => v.iter().map(|&x| x as u64).collect(),
        _ => return None,
    })
}
