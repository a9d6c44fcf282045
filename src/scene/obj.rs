//! Triangle meshes from plain Wavefront OBJ (+MTL) files, read with `tobj` (triangulated,
//! single index).
//!
//! MTL → [`MaterialDesc`]: `Kd` → diffuse, `map_Kd` → textured diffuse (sRGB-decoded like
//! every albedo texture), `Ks` → mirror reflectance, `Ke` → emitted radiance; the
//! transparency models (`illum 4, 6, 7`, `Ni`, `d`, `Tf`) → glass and the PBR extension's
//! `Pm`/`Pr` → a metal ([`mtl_surface`], each with a warning where it approximates); `Ns`
//! and the rest have no counterpart and are ignored. Phong's
//! `Ks` is not a mirror reflectance, so a physically tidy scene should set it on purpose;
//! the usual exporter values (`Kd + Ks > 1`) are clamped with a warning like any material.
//!
//! Mesh faces are **two-sided by default**: OBJ models found in the wild are not
//! consistently oriented, and one-sided culling (the seed's rule for its own faces) would
//! punch holes in them. RON scenes can ask for one-sided meshes.
//!
//! `tobj` reports errors without positions and lets some malformed input through, so
//! [`find_obj_problem`] checks the text first and names the offending line and column.
//! tobj also skips every keyword it does not know: those lines (and `l` polylines, which
//! tobj would read as faces) are counted in a warning, and a mesh that yields no triangle
//! is an error at its first skipped line (see [`super::load`]).
use std::path::Path;

use anyhow::Result;
use glam::{Affine3A, Vec2, Vec3};

use super::desc::{Albedo, CameraDesc, MaterialDesc, Projection, SceneDesc, TriangleDesc};
use super::texture_io::load_texture;
use crate::error::ParseError;

/// How a mesh enters a scene.
#[derive(Clone, Debug)]
pub struct ObjOptions {
    /// Object-to-world transform applied to every vertex. A mirroring transform
    /// (negative determinant) also reverses the vertex order, so each face keeps its side.
    pub transform: Affine3A,
    /// Use this scene material for every face instead of the MTL materials.
    pub material_override: Option<u32>,
    /// Faces visible from both sides (the default, see the module doc).
    pub two_sided: bool,
}

impl Default for ObjOptions {
    fn default() -> Self {
        ObjOptions { transform: Affine3A::IDENTITY, material_override: None, two_sided: true }
    }
}

/// Loads a plain OBJ as a whole scene (see [`parse_obj_scene`]).
pub fn load_obj_scene(path: &Path) -> Result<SceneDesc> {
    let text = super::load::read_scene_text(path)?;
    parse_obj_scene(&text, path, path.parent().unwrap_or(Path::new(".")))
}

/// A plain OBJ `text` (read from `path`; its MTL files and textures are found in
/// `base_dir`) as a whole scene: the mesh, its MTL materials, a camera on +z looking at the
/// centre of the mesh's bounds with a 30° field of view that fits its bounding sphere, and
/// the seed's white backdrop.
pub fn parse_obj_scene(text: &str, path: &Path, base_dir: &Path) -> Result<SceneDesc> {
    let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let mut scene = SceneDesc { name, background: Vec3::ONE, ..SceneDesc::default() };
    add_obj_text(&mut scene, text, path, base_dir, &ObjOptions::default())?;
    scene.camera = framing_camera(&scene.triangles);
    scene.warnings.push(format!("{}: plain OBJ: camera placed to frame the mesh", path.display()));
    Ok(scene)
}

/// A camera on the +z side of the mesh's bounding sphere, looking at its centre (30° fov).
fn framing_camera(tris: &[TriangleDesc]) -> CameraDesc {
    let (lo, hi) = tris.iter().flat_map(|t| t.p).fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), p| (lo.min(p), hi.max(p)));
    if !lo.is_finite() || !hi.is_finite() {
        return CameraDesc::default();
    }
    let fov_deg = 30.0f32;
    let center = (lo + hi) * 0.5;
    let radius = ((hi - lo).length() * 0.5).max(1e-3);
    // The bounding sphere just fits the half-angle: distance = r / sin(fov/2), plus 10%.
    let distance = 1.1 * radius / (fov_deg.to_radians() * 0.5).sin();
    CameraDesc { position: center + Vec3::Z * distance, look_at: center, up: Vec3::Y, projection: Projection::Perspective { fov_deg } }
}

/// Appends the triangles of the OBJ at `path` (and, without an override, its MTL
/// materials and textures) to `scene`. Returns the number of triangles added.
pub fn load_obj_into(scene: &mut SceneDesc, path: &Path, opts: &ObjOptions) -> Result<usize> {
    let text = super::load::read_scene_text(path)?;
    add_obj_text(scene, &text, path, path.parent().unwrap_or(Path::new(".")), opts)
}

/// [`load_obj_into`] on the file's text. Lines tobj or photonlab do not read are a warning
/// (see [`skipped_lines`]); a mesh that adds no triangle is an error at its first skipped
/// line (1:1 if none).
fn add_obj_text(scene: &mut SceneDesc, text: &str, path: &Path, base_dir: &Path, opts: &ObjOptions) -> Result<usize> {
    // tobj accepts some malformed input (two-vertex faces, NaN) and reports the rest
    // without a position: validate first so every problem is named by line.
    if let Some((line, col, msg)) = find_obj_problem(text) {
        return Err(ParseError::new(path, line, col, msg).into());
    }
    let skipped = skipped_lines(text);
    // tobj reads `l` as a face of its vertices: a polyline of three points became a
    // triangle. Polylines are not surfaces, so their lines become blank for tobj (the
    // other lines keep their numbers) and count as skipped.
    let text: String = text.lines().map(|l| if keyword(l) == Some("l") { "" } else { l }).collect::<Vec<_>>().join("\n");
    let load_opts = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
    // tobj splits `mtllib` and `usemtl` from their argument on a space only: with a tab
    // the MTL was never read (its emission lost) and the material not found. OBJ allows
    // any whitespace, so tabs become spaces (one for one: positions stay the same).
    let text = text.replace('\t', " ");
    // MTL files are checked before tobj reads them (see `mtl`); a malformed one is kept
    // here and reported as an error at its own line once tobj returns.
    let mtl_problem: std::cell::RefCell<Option<ParseError>> = std::cell::RefCell::new(None);
    let loaded = tobj::load_obj_buf(&mut text.as_bytes(), &load_opts, |p| match mtl::load_checked_mtl(&base_dir.join(p)) {
        Ok(r) => r,
        Err(e) => {
            mtl_problem.borrow_mut().get_or_insert(e);
            Err(tobj::LoadError::MaterialParseError)
        }
    });
    if let Some(e) = mtl_problem.into_inner() {
        return Err(e.into());
    }
    let (models, mtl) = match loaded {
        Ok(x) => x,
        Err(e) => {
            let (line, col, msg) = find_obj_problem(&text).unwrap_or((1, 1, "cannot parse the OBJ".to_string()));
            return Err(ParseError::new(path, line, col, format!("{msg} (tobj: {e})")).into());
        }
    };

    // Scene material for each MTL material, created on first use.
    let mtl = mtl.unwrap_or_else(|e| {
        scene.warnings.push(format!("{}: materials not loaded ({e}): using a default material", path.display()));
        Vec::new()
    });
    let mut scene_material: Vec<Option<u32>> = vec![None; mtl.len()];
    let mut default_material: Option<u32> = None;
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();

    let flip = opts.transform.matrix3.determinant() < 0.0;
    let (mut added, mut degenerate) = (0usize, 0usize);
    for model in &models {
        let mesh = &model.mesh;
        let material = match (opts.material_override, mesh.material_id) {
            (Some(m), _) => m,
            (None, Some(id)) if id < mtl.len() => match scene_material[id] {
                Some(m) => m,
                None => {
                    let m = add_mtl_material(scene, &mtl[id], &stem, base_dir, path, &text)?;
                    scene_material[id] = Some(m);
                    m
                }
            },
            (None, _) => *default_material.get_or_insert_with(|| {
                scene.warnings.push(format!("{}: faces without a material: using a grey diffuse", path.display()));
                scene.materials.push(MaterialDesc { name: format!("{stem}/default"), ..MaterialDesc::default() });
                scene.materials.len() as u32 - 1
            }),
        };
        let positions = &mesh.positions;
        if positions.iter().any(|x| !x.is_finite()) {
            let (line, col, msg) = find_obj_problem(&text).unwrap_or((1, 1, "non-finite vertex coordinate".to_string()));
            return Err(ParseError::new(path, line, col, msg).into());
        }
        let has_uv = mesh.texcoords.len() / 2 == positions.len() / 3 && !mesh.texcoords.is_empty();
        let vertex = |i: u32| -> Option<(Vec3, Vec2)> {
            let i = i as usize;
            let p = Vec3::new(*positions.get(3 * i)?, *positions.get(3 * i + 1)?, *positions.get(3 * i + 2)?);
            let uv = if has_uv { Vec2::new(mesh.texcoords[2 * i], mesh.texcoords[2 * i + 1]) } else { Vec2::ZERO };
            Some((opts.transform.transform_point3(p), uv))
        };
        scene.triangles.reserve(mesh.indices.len() / 3);
        for f in mesh.indices.chunks_exact(3) {
            let order = if flip { [f[0], f[2], f[1]] } else { [f[0], f[1], f[2]] };
            let (Some(a), Some(b), Some(c)) = (vertex(order[0]), vertex(order[1]), vertex(order[2])) else {
                degenerate += 1;
                continue;
            };
            let tri = TriangleDesc { p: [a.0, b.0, c.0], uv: [a.1, b.1, c.1], material, two_sided: opts.two_sided, normals: None };
            if tri.is_degenerate() {
                degenerate += 1;
            } else {
                scene.triangles.push(tri);
                added += 1;
            }
        }
    }
    if added == 0 {
        // Nothing this mesh adds to a scene: refused at its first skipped line.
        let (line, col) = skipped.first().map_or((1, 1), |s| (s.line, s.col));
        let faces = text.lines().filter(|l| keyword(l) == Some("f")).count();
        let vertices = text.lines().filter(|l| keyword(l) == Some("v")).count();
        let what = match (vertices, faces) {
            (0, 0) => "no vertex, face or shape found".to_string(),
            (v, 0) => format!("{v} vertices but no face (`f`)"),
            (_, f) => format!("every face is degenerate ({f} `f` line(s), no triangle with an area)"),
        };
        let skipped_note = if skipped.is_empty() { String::new() } else { format!("; {}", describe_skipped(&skipped)) };
        return Err(ParseError::new(path, line, col, format!("not a scene: {what}{skipped_note}")).into());
    }
    if !skipped.is_empty() {
        scene.warnings.push(format!("{}: {}", path.display(), describe_skipped(&skipped)));
    }
    if degenerate > 0 {
        scene.warnings.push(format!("{}: skipped {degenerate} degenerate triangle(s)", path.display()));
    }
    Ok(added)
}

/// The keywords of OBJ statements that photonlab reads (through tobj); `s` (smoothing
/// groups) is read and has no effect: shading uses the geometric normal.
const READ_KEYWORDS: [&str; 9] = ["v", "vt", "vn", "f", "o", "g", "s", "mtllib", "usemtl"];

/// A line of an OBJ that no loader reads: tobj ignores keywords it does not know
/// (free-form curves and surfaces, `p` points, any misspelling), and `l` polylines are
/// not surfaces.
#[derive(Clone, Debug, PartialEq)]
struct SkippedLine {
    line: usize,
    col: usize,
    keyword: String,
}

/// The first word of a line without its `#` comment.
fn keyword(line: &str) -> Option<&str> {
    line.split('#').next().unwrap_or("").split_whitespace().next()
}

/// Every line of `text` whose keyword is not one photonlab reads (comments and blank
/// lines are read: they say nothing).
fn skipped_lines(text: &str) -> Vec<SkippedLine> {
    text.lines()
        .enumerate()
        .filter_map(|(i, l)| {
            let kw = keyword(l)?;
            (!READ_KEYWORDS.contains(&kw)).then(|| {
                let col = l[..l.find(kw).unwrap_or(0)].chars().count() + 1;
                SkippedLine { line: i + 1, col, keyword: kw.chars().take(24).collect() }
            })
        })
        .collect()
}

/// How many lines were skipped, with the first few line numbers and their keywords.
fn describe_skipped(skipped: &[SkippedLine]) -> String {
    const SHOWN: usize = 5;
    let first: Vec<String> = skipped.iter().take(SHOWN).map(|s| format!("{} `{}`", s.line, s.keyword)).collect();
    let more = if skipped.len() > SHOWN { format!(" and {} more", skipped.len() - SHOWN) } else { String::new() };
    format!("skipped {} line(s) photonlab does not read (line {}{more})", skipped.len(), first.join(", line "))
}

/// Converts one MTL material, loading its `map_Kd` texture, and appends it to `scene`.
fn add_mtl_material(scene: &mut SceneDesc, m: &tobj::Material, stem: &str, base_dir: &Path, obj_path: &Path, obj_text: &str) -> Result<u32> {
    let rgb = |c: Option<[f32; 3]>| c.map_or(Vec3::ZERO, Vec3::from_array).max(Vec3::ZERO);
    let diffuse = match m.diffuse_texture.as_deref().and_then(|t| t.split_whitespace().last()) {
        Some(tex) => {
            let texture = load_texture(&base_dir.join(tex), tex).map_err(|e| {
                // tobj keeps no positions: point at the OBJ line that selects the material.
                let line = obj_text.lines().position(|l| l.split_whitespace().eq(["usemtl", m.name.as_str()])).map_or(1, |i| i + 1);
                ParseError::new(obj_path, line, 1, format!("material `{}`: map_Kd: {e:#}", m.name))
            })?;
            scene.textures.push(texture);
            Albedo::Texture(scene.textures.len() as u32 - 1)
        }
        // `conserve_energy` below scales Kd + Ks down to 1 and says so; a Kd above 1 alone
        // goes the same way (it used to be capped at 1 silently, per channel).
        None => Albedo::Constant(rgb(m.diffuse)),
    };
    let mut desc = MaterialDesc {
        name: format!("{stem}/{}", m.name),
        diffuse,
        reflective: rgb(m.specular),
        roughness: 0.0,
        emitted: rgb(m.emissive),
        ..MaterialDesc::default()
    };
    mtl_surface::apply(m, &mut desc, &mut scene.warnings);
    if let Some(w) = desc.conserve_energy(&scene.textures) {
        scene.warnings.push(w);
    }
    scene.materials.push(desc);
    Ok(scene.materials.len() as u32 - 1)
}

/// Finds the first line of an OBJ text that `tobj` would reject or that holds a
/// non-finite coordinate: `v`/`vn` with fewer than three numbers, non-numeric or
/// non-finite fields, faces with fewer than three vertices or an index (1-based, negative
/// = relative) outside the elements read so far. Returns (line, column, message).
pub fn find_obj_problem(text: &str) -> Option<(usize, usize, String)> {
    let (mut nv, mut nvt, mut nvn) = (0usize, 0usize, 0usize);
    for (i, line) in text.lines().enumerate() {
        let line_no = i + 1;
        let line = line.split('#').next().unwrap_or("");
        let mut fields = fields_with_columns(line);
        let Some((_, kw)) = fields.next() else {
            continue;
        };
        let fields: Vec<(usize, &str)> = fields.collect();
        let numbers = |need: usize| -> Option<(usize, usize, String)> {
            if fields.len() < need {
                return Some((line_no, 1, format!("`{kw}` needs {need} numbers, found {}", fields.len())));
            }
            fields.iter().take(need.max(3).min(fields.len())).find_map(|&(col, f)| match f.parse::<f32>() {
                Ok(x) if x.is_finite() => None,
                Ok(_) => Some((line_no, col, format!("`{kw}`: `{f}` is not a finite number"))),
                Err(_) => Some((line_no, col, format!("`{kw}`: expected a number, found `{f}`"))),
            })
        };
        match kw {
            "v" => {
                if let Some(p) = numbers(3) {
                    return Some(p);
                }
                // As tobj: after x y z, nothing, a weight w ≠ 0, or an RGB colour.
                match fields.len() {
                    3 | 6 => {}
                    4 => match fields[3].1.parse::<f32>() {
                        Ok(w) if w != 0.0 && w.is_finite() => {}
                        _ => return Some((line_no, fields[3].0, format!("`v`: the weight `{}` must be a finite number other than 0", fields[3].1))),
                    },
                    n => return Some((line_no, fields[3].0, format!("`v` takes x y z, then nothing, a weight w or an r g b colour; found {n} values"))),
                }
                nv += 1;
            }
            "vt" => {
                // tobj reads two coordinates (u v); a third (w) is ignored.
                if let Some(p) = numbers(2) {
                    return Some(p);
                }
                nvt += 1;
            }
            "usemtl" if fields.is_empty() => return Some((line_no, 1, "`usemtl` without a material name".to_string())),
            "vn" => {
                if let Some(p) = numbers(3) {
                    return Some(p);
                }
                nvn += 1;
            }
            "f" => {
                if fields.len() < 3 {
                    return Some((line_no, 1, format!("face with {} vertices (at least 3)", fields.len())));
                }
                for &(col, f) in &fields {
                    for (k, (part, n)) in f.split('/').zip([nv, nvt, nvn]).enumerate() {
                        if part.is_empty() && k > 0 {
                            continue;
                        }
                        let ok = part.parse::<i64>().is_ok_and(|x| x != 0 && x.unsigned_abs() as usize <= n);
                        if !ok {
                            let what = ["vertex", "texture coordinate", "normal"][k];
                            return Some((line_no, col, format!("{what} reference `{part}` out of range or malformed ({n} read so far)")));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    None
}

/// Whitespace-separated fields with their 1-based character columns.
fn fields_with_columns(line: &str) -> impl Iterator<Item = (usize, &str)> {
    let mut col = 0;
    let mut rest = line;
    std::iter::from_fn(move || {
        let skipped = rest.len() - rest.trim_start().len();
        col += rest[..skipped].chars().count();
        rest = &rest[skipped..];
        if rest.is_empty() {
            return None;
        }
        let end = rest.find(char::is_whitespace).unwrap_or(rest.len());
        let (field, tail) = rest.split_at(end);
        let start = col + 1;
        col += field.chars().count();
        rest = tail;
        Some((start, field))
    })
}

mod mtl;
mod mtl_surface;
#[cfg(test)]
mod tests;
