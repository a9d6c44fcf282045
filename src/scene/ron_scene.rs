//! photonlab's native scene format, in RON: named materials, explicit shapes, meshes from
//! OBJ files, transforms. `scenes/cornell_mirror.ron` is a worked example; the schema is
//! the `*Spec` types below (every field documented, unknown fields rejected).
//!
//! ```ron
//! (
//!   camera: (position: (0, 0, 5), look_at: (0, 0, 0), up: (0, 1, 0), fov: 30),
//!   background: (1, 1, 1),                      // linear RGB
//!   materials: {
//!     "white": (diffuse: (0.8, 0.8, 0.8)),
//!     "light": (emitted: (10, 10, 10)),
//!     "mirror": (reflective: (0.9, 0.9, 0.9)),
//!   },
//!   shapes: [
//!     sphere(center: (0, 0, 0), radius: 0.5, material: "mirror"),
//!     quad(corner: (-1, 1, -1), u: (2, 0, 0), v: (0, 0, 2), material: "light"),
//!     mesh(obj: "bunny.obj", material: "white", transform: (scale: 2, rotate_y_deg: 90)),
//!   ],
//! )
//! ```
//! Colours here are **linear** RGB (unlike the seed dialect's sRGB `background_color`);
//! texture files are sRGB-encoded as in the seed. Materials are numbered in file order.
//!
//! Error positions: the materials and shapes are first captured as raw RON text
//! (`ron::value::RawValue`, which borrows from the source), then each is parsed on its
//! own, so every error, including semantic ones such as an unknown material name, is
//! reported at a line and column of the file.
use std::collections::HashMap;
use std::fmt;
use std::path::Path;

use anyhow::Result;
use glam::{Affine3A, Quat, Vec2, Vec3};
use ron::value::RawValue;
use serde::Deserialize;
use serde::de::{MapAccess, Visitor};

use super::desc::{Albedo, CameraDesc, MaterialDesc, Projection, RingDesc, SceneDesc, SphereDesc, TriangleDesc};
use super::obj::{ObjOptions, load_obj_into};
use super::texture_io::load_texture;
use crate::error::ParseError;

mod light_spec;
mod spec;
mod surface_spec;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_lobes;

pub use light_spec::{LightSpec, RotationSpec};
pub use spec::{CameraSpec, ConductorSpec, DielectricSpec, MaterialSpec, ScaleSpec, ShapeSpec, ThinDielectricSpec, TransformSpec};

/// Loads a RON scene file; textures and meshes are looked up relative to it.
pub fn load_ron_scene(path: &Path) -> Result<SceneDesc> {
    let text = super::load::read_scene_text(path)?;
    let base_dir = path.parent().unwrap_or(Path::new("."));
    parse_ron_scene(&text, path, base_dir)
}

/// The top level of a scene file, with sections kept as raw text for precise errors.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile<'a> {
    /// See [`CameraSpec`]. Absent: [`CameraDesc::default`], with a warning.
    #[serde(borrow, default)]
    camera: Option<&'a RawValue>,
    /// Linear RGB backdrop (docs/seed_format.md's `background_color`, but linear). Default white,
    /// like the seed.
    #[serde(default)]
    background: Option<Vec3>,
    /// Name → [`MaterialSpec`], in file order.
    #[serde(borrow, default)]
    materials: MaterialTable<'a>,
    /// [`ShapeSpec`]s.
    #[serde(borrow, default)]
    shapes: Vec<&'a RawValue>,
    /// [`LightSpec`]s: lights other than emissive faces.
    #[serde(borrow, default)]
    lights: Vec<&'a RawValue>,
}

/// The materials map, keeping file order and refusing duplicate names.
#[derive(Default)]
struct MaterialTable<'a>(Vec<(String, &'a RawValue)>);

impl<'de: 'a, 'a> Deserialize<'de> for MaterialTable<'a> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<'a>(std::marker::PhantomData<&'a ()>);
        impl<'de: 'a, 'a> Visitor<'de> for V<'a> {
            type Value = MaterialTable<'a>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a map from material names to materials")
            }
            fn visit_map<M: MapAccess<'de>>(self, mut map: M) -> Result<Self::Value, M::Error> {
                let mut out: Vec<(String, &'a RawValue)> = Vec::new();
                while let Some(name) = map.next_key::<String>()? {
                    if out.iter().any(|(n, _)| *n == name) {
                        return Err(serde::de::Error::custom(format!("material `{name}` defined twice")));
                    }
                    let value: &'a RawValue = map.next_value()?;
                    out.push((name, value));
                }
                Ok(MaterialTable(out))
            }
        }
        d.deserialize_map(V(std::marker::PhantomData))
    }
}

fn ron_options() -> ron::Options {
    // `Some(...)` may be omitted for optional fields: `material: "white"`.
    ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
}

/// Maps positions in the source text (and in raw sub-values of it) to [`ParseError`]s.
struct Source<'a> {
    text: &'a str,
    file: &'a Path,
}

impl Source<'_> {
    /// Byte offset of `part` in the text, when it is a sub-slice of it.
    fn offset_of(&self, part: &str) -> Option<usize> {
        let (s, p) = (self.text.as_ptr() as usize, part.as_ptr() as usize);
        (p >= s && p + part.len() <= s + self.text.len()).then(|| p - s)
    }

    fn line_col(&self, offset: usize) -> (usize, usize) {
        let before = self.text.get(..offset).unwrap_or(self.text);
        let line = before.matches('\n').count() + 1;
        let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        (line, col)
    }

    /// An error at `needle` inside `raw`, else at `raw`'s start. A needle starting with a
    /// quote is searched as is; otherwise it is a field name, found as `name:`, or a
    /// dotted path of nested fields (`dielectric.ior`: `ior:` after `dielectric:`, at
    /// the outer field if the inner one is not written).
    fn error_at(&self, raw: &str, needle: &str, msg: impl Into<String>) -> ParseError {
        let base = self.offset_of(raw).unwrap_or(0);
        let inner = if needle.is_empty() {
            None
        } else if needle.starts_with('"') {
            raw.find(needle)
        } else {
            let mut at: Option<usize> = None;
            for part in needle.split('.') {
                let from = at.unwrap_or(0);
                match find_field(&raw[from..], part) {
                    Some(i) => at = Some(from + i),
                    None => break,
                }
            }
            at
        };
        let skip = raw.len() - raw.trim_start().len();
        let (line, col) = self.line_col(base + inner.unwrap_or(skip));
        ParseError::new(self.file, line, col, msg)
    }

    /// Parses a raw sub-value, shifting ron's positions (relative to `raw`) to the file.
    fn parse<'r, T: Deserialize<'r>>(&self, raw: &'r RawValue) -> Result<T, ParseError> {
        ron_options().from_str(raw.get_ron()).map_err(|e| {
            let (bl, bc) = self.line_col(self.offset_of(raw.get_ron()).unwrap_or(0));
            let p = e.span.start;
            let (line, col) = if p.line <= 1 { (bl, bc + p.col.saturating_sub(1)) } else { (bl + p.line - 1, p.col) };
            ParseError::new(self.file, line, col, e.code.to_string())
        })
    }
}

/// Offset of `field:` in `raw` (an identifier, not part of a longer one, and not inside a
/// comment or a string).
fn find_field(raw: &str, field: &str) -> Option<usize> {
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    let code = blank_comments_and_strings(raw);
    code.match_indices(field).map(|(i, _)| i).find(|&i| {
        let before_ok = !code[..i].chars().next_back().is_some_and(ident);
        let after = code[i + field.len()..].trim_start();
        before_ok && after.starts_with(':')
    })
}

/// `text` with the bytes of `//` and `/* */` comments and of string literals' contents
/// replaced by spaces: the same length and offsets, only code left to search.
fn blank_comments_and_strings(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = b.to_vec();
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'/' if b.get(i + 1) == Some(&b'/') => {
                while i < b.len() && b[i] != b'\n' {
                    out[i] = b' ';
                    i += 1;
                }
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                while i < b.len() && !(b[i] == b'*' && b.get(i + 1) == Some(&b'/')) {
                    out[i] = if b[i] == b'\n' { b'\n' } else { b' ' };
                    i += 1;
                }
                for k in i..(i + 2).min(b.len()) {
                    out[k] = b' ';
                }
                i += 2;
            }
            b'"' => {
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    let escaped = b[i] == b'\\';
                    out[i] = b' ';
                    i += 1;
                    if escaped && i < b.len() {
                        out[i] = b' ';
                        i += 1;
                    }
                }
                i += 1;
            }
            _ => i += 1,
        }
    }
    // Only whole multi-byte characters were replaced (their bytes are never `/`, `*`,
    // `"` or a newline), so this is valid UTF-8; fall back to the text itself if not.
    String::from_utf8(out).unwrap_or_else(|_| text.to_string())
}

/// Parses RON scene `text`; `file` names it in errors, relative paths start at `base_dir`.
pub fn parse_ron_scene(text: &str, file: &Path, base_dir: &Path) -> Result<SceneDesc> {
    let src = Source { text, file };
    let top: SceneFile = ron_options().from_str(text).map_err(|e| {
        let p = e.span.start;
        ParseError::new(file, p.line.max(1), p.col.max(1), e.code.to_string())
    })?;
    let name = file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let mut scene = SceneDesc { name, background: Vec3::ONE, ..SceneDesc::default() };

    match top.camera {
        Some(raw) => {
            let spec: CameraSpec = src.parse(raw)?;
            scene.camera = spec.to_desc().map_err(|(field, msg)| src.error_at(raw.get_ron(), field, msg))?;
        }
        None => scene.warnings.push(format!("{}: no camera: using the default camera", file.display())),
    }
    if let Some(bg) = top.background {
        if !bg.is_finite() || bg.min_element() < 0.0 {
            let at = find_field(text, "background").unwrap_or(0);
            let raw = &text[at..];
            return Err(src.error_at(raw, "", format!("background must be finite and >= 0, found {bg:?}")).into());
        }
        scene.background = bg;
    }

    // Materials, in file order.
    let mut index: HashMap<&str, u32> = HashMap::new();
    let mut textures: HashMap<std::path::PathBuf, u32> = HashMap::new();
    for (name, raw) in &top.materials.0 {
        let spec: MaterialSpec = src.parse(raw)?;
        let r = raw.get_ron();
        let fail = |field: &str, msg: String| src.error_at(r, field, format!("material `{name}`: {msg}"));
        spec.check().map_err(|(field, msg)| fail(field, msg))?;
        let diffuse = match &spec.texture {
            Some(tex) => {
                let path = base_dir.join(tex);
                let k = match textures.get(&path) {
                    Some(&k) => k,
                    None => {
                        let t = load_texture(&path, tex).map_err(|e| fail("texture", format!("{e:#}")))?;
                        scene.textures.push(t);
                        let k = scene.textures.len() as u32 - 1;
                        textures.insert(path, k);
                        k
                    }
                };
                Albedo::Texture(k)
            }
            None => Albedo::Constant(spec.diffuse.unwrap_or(Vec3::ZERO)),
        };
        let surface = surface_spec::surface(&spec).map_err(|(field, msg)| fail(&field, msg))?;
        let mut m = MaterialDesc {
            name: name.clone(),
            diffuse,
            reflective: spec.reflective.unwrap_or(Vec3::ZERO),
            roughness: spec.roughness,
            emitted: spec.emitted,
            surface,
            front_only: spec.one_sided,
        };
        if let Some(w) = m.conserve_energy(&scene.textures) {
            scene.warnings.push(format!("{}: {w}", file.display()));
        }
        if let Some(w) = surface_spec::excess_reflectance(&m, &scene.textures) {
            let at = src.error_at(r, "conductor", "");
            scene.warnings.push(format!("{}:{}:{}: material `{name}`: {w}", file.display(), at.line, at.column));
        }
        index.insert(name.as_str(), scene.materials.len() as u32);
        scene.materials.push(m);
    }
    let lookup = |raw: &str, name: &str| -> Result<u32, ParseError> {
        index.get(name).copied().ok_or_else(|| {
            let defined: Vec<&str> = top.materials.0.iter().map(|(n, _)| n.as_str()).collect();
            let msg = format!("unknown material `{name}` (defined: {})", defined.join(", "));
            src.error_at(raw, &format!("\"{name}\""), msg)
        })
    };

    for raw in &top.shapes {
        let r = raw.get_ron();
        let shape: ShapeSpec = src.parse(raw)?;
        shape.check().map_err(|(field, msg)| src.error_at(r, field, msg))?;
        add_shape(&mut scene, shape, r, base_dir, &src, &lookup)?;
    }

    for raw in &top.lights {
        let r = raw.get_ron();
        let spec: LightSpec = src.parse(raw)?;
        let light = spec.to_desc(base_dir).map_err(|(field, msg)| src.error_at(r, field, msg))?;
        scene.lights.push(light);
    }
    // Rays that miss see the environment, and the white default backdrop would be seen
    // on top of it: with an environment light the default backdrop is black.
    if top.background.is_none() && scene.lights.iter().any(|l| l.is_environment()) {
        scene.background = Vec3::ZERO;
    }
    warn_one_sided_dielectrics(&mut scene, file);
    Ok(scene)
}

/// Rays meeting a one-sided face from behind pass through it, so a dielectric on one-sided
/// faces lets light in but never out again (the inside of a glass slab sees through its
/// walls): a warning per such material.
fn warn_one_sided_dielectrics(scene: &mut SceneDesc, file: &Path) {
    let mut seen = vec![false; scene.materials.len()];
    for t in scene.triangles.iter().filter(|t| !t.two_sided) {
        if let Some(m) = scene.materials.get(t.material as usize) {
            if m.surface.transmits() && !std::mem::replace(&mut seen[t.material as usize], true) {
                let name = m.name.clone();
                scene.warnings.push(format!(
                    "{}: material `{name}` (a dielectric) is on one-sided faces: rays from inside pass through them; write `two_sided: true` on its shapes",
                    file.display()
                ));
            }
        }
    }
}

fn add_shape(
    scene: &mut SceneDesc,
    shape: ShapeSpec,
    raw: &str,
    base_dir: &Path,
    src: &Source,
    lookup: &dyn Fn(&str, &str) -> Result<u32, ParseError>,
) -> Result<()> {
    match shape {
        ShapeSpec::Sphere { center, radius, material } => {
            let material = lookup(raw, &material)?;
            scene.spheres.push(SphereDesc { center, radius, material });
        }
        ShapeSpec::Ring { center, height, r_in, r_out, material } => {
            let material = lookup(raw, &material)?;
            scene.rings.push(RingDesc { center, height, r_in, r_out, material });
        }
        ShapeSpec::Quad { corner, u, v, material, two_sided, transform } => {
            let material = lookup(raw, &material)?;
            let xf = transform.to_affine();
            let p = [corner, corner + u, corner + u + v, corner + v].map(|p| xf.transform_point3(p));
            let uv = [Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y];
            // Split (A,B,C), (A,C,D) like the seed's `f`; a mirroring transform reverses
            // the order so the front side stays the front side.
            let tris = if xf.matrix3.determinant() < 0.0 { [[0, 2, 1], [0, 3, 2]] } else { [[0, 1, 2], [0, 2, 3]] };
            for t in tris {
                let tri = TriangleDesc { p: t.map(|i| p[i]), uv: t.map(|i| uv[i]), material, two_sided, normals: None };
                push_triangle(scene, tri, src, raw);
            }
        }
        ShapeSpec::Triangle { p, uv, material, two_sided } => {
            let material = lookup(raw, &material)?;
            let uv = uv.map_or([Vec2::ZERO; 3], |uv| [uv[0], uv[1], uv[2]]);
            push_triangle(scene, TriangleDesc { p: [p[0], p[1], p[2]], uv, material, two_sided, normals: None }, src, raw);
        }
        ShapeSpec::Mesh { obj, material, transform, two_sided } => {
            let material_override = material.map(|m| lookup(raw, &m)).transpose()?;
            let opts = ObjOptions { transform: transform.to_affine(), material_override, two_sided };
            let path = base_dir.join(&obj);
            load_obj_into(scene, &path, &opts).map_err(|e| {
                let at = src.error_at(raw, "obj", format!("mesh `{obj}`"));
                e.context(at)
            })?;
        }
    }
    Ok(())
}

fn push_triangle(scene: &mut SceneDesc, tri: TriangleDesc, src: &Source, raw: &str) {
    if tri.is_degenerate() {
        let at = src.error_at(raw, "", "");
        scene.warnings.push(format!("{}:{}: skipped a degenerate (zero-area) triangle", at.file.display(), at.line));
    } else {
        scene.triangles.push(tri);
    }
}

impl CameraSpec {
    /// Validates and converts; errors name the offending field.
    fn to_desc(&self) -> Result<CameraDesc, (&'static str, String)> {
        let dir = self.look_at - self.position;
        if !(self.position.is_finite() && self.look_at.is_finite() && self.up.is_finite()) {
            return Err(("", "camera vectors must be finite".into()));
        }
        if dir.length_squared() == 0.0 {
            return Err(("look_at", "look_at equals position".into()));
        }
        if dir.cross(self.up).length_squared() <= 1e-12 * dir.length_squared() * self.up.length_squared() {
            return Err(("up", "`up` is zero or parallel to the viewing direction".into()));
        }
        let projection = match (self.fov, self.size) {
            (Some(fov), None) if fov > 0.0 && fov < 180.0 => Projection::Perspective { fov_deg: fov },
            (Some(fov), None) => {
                return Err(("fov", format!("fov must be in (0, 180) degrees, found {fov}")));
            }
            (None, Some(size)) if size > 0.0 && size.is_finite() => Projection::Orthographic { size },
            (None, Some(size)) => return Err(("size", format!("size must be > 0, found {size}"))),
            _ => {
                return Err(("", "give exactly one of `fov` (perspective) and `size` (orthographic)".into()));
            }
        };
        Ok(CameraDesc { position: self.position, look_at: self.look_at, up: self.up, projection })
    }
}

impl TransformSpec {
    /// `translate · Rz · Ry · Rx · scale`: scale first, then rotate about x, y, z (in that
    /// order, degrees, right-handed), then translate.
    pub fn to_affine(&self) -> Affine3A {
        let scale = match self.scale {
            ScaleSpec::Uniform(s) => Vec3::splat(s),
            ScaleSpec::PerAxis(s) => s,
        };
        let r = Quat::from_rotation_z(self.rotate_z_deg.to_radians())
            * Quat::from_rotation_y(self.rotate_y_deg.to_radians())
            * Quat::from_rotation_x(self.rotate_x_deg.to_radians());
        Affine3A::from_scale_rotation_translation(scale, r, self.translate)
    }
}
