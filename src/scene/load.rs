//! One entry point for every scene format: [`load_scene`] picks the loader from the file's
//! extension and, for `.obj`, from its content, and refuses a file that is not a scene.
//!
//! | extension | format | loader |
//! |---|---|---|
//! | `.obj` with a line only the seed dialect has | seed dialect | [`super::seed`] |
//! | any other `.obj` | Wavefront OBJ + MTL | [`super::obj`] (tobj) |
//! | `.ron` | photonlab's RON scenes | [`super::ron_scene`] |
//! | `.xml` | Mitsuba 3 scenes | [`super::mitsuba`] (roxmltree) |
//! | `.ply` | PLY meshes | refused: a mesh, read by the scenes that use it |
//!
//! Seed-only lines: `material`, `diffuse`, `texture_file`, `reflective`, `roughness`,
//! `emitted`, `m`, `f3`, `r`, `background_color`, a camera block, or `s` with four fields
//! (an OBJ smoothing group `s 1` / `s off` never has four). Any other extension is an
//! error that names these formats; a file is never handed to a loader of another format
//! (tobj skips what it does not know, so an XML scene read as OBJ used to load as an empty
//! scene and render the white backdrop). A loader plugs in as one arm of
//! [`SceneFormat::loader`].
//!
//! Two checks follow every loader:
//! - **Nothing recognised is an error.** A file that yields no shape (face, sphere, ring)
//!   is refused at its first line the loader did not understand (1:1 if none):
//!   `junk.obj:1:1: not a scene: no vertex, face or shape found`. Lines a loader skipped are
//!   a warning that counts them and gives the first few line numbers (the OBJ loader; the
//!   seed dialect and RON scenes skip nothing: an unknown keyword or field is an error).
//! - **No light source is a warning.** With no emitting face and no light in
//!   [`SceneDesc::lights`]: "the image will be black" over a black background, "only the
//!   backdrop will be visible" over any other. [`camera_sees_nothing`] is the third case,
//!   checked once the scene is built: no camera ray meets a surface.
use std::path::Path;

use anyhow::{Context, Result};

use super::desc::{LightDesc, SceneDesc};
use crate::error::ParseError;

/// The scene formats by what the files hold (see the module doc for how one is chosen).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SceneFormat {
    /// The seed project's dialect: `.obj` with material blocks, spheres, rings, a camera.
    Seed,
    /// Wavefront OBJ with its MTL materials (`.obj`).
    Obj,
    /// photonlab's RON scenes (`.ron`).
    Ron,
    /// Mitsuba 3 XML scenes (`.xml`).
    Mitsuba,
    /// PLY meshes (`.ply`).
    Ply,
}

/// A loader: the file's bytes and path (for errors, and the directory its textures and
/// meshes are found in) to a scene description.
pub type Loader = fn(&[u8], &Path, &Defines) -> Result<SceneDesc>;

impl SceneFormat {
    /// Every format, in the order error messages list them.
    pub const ALL: [SceneFormat; 5] = [SceneFormat::Seed, SceneFormat::Obj, SceneFormat::Ron, SceneFormat::Mitsuba, SceneFormat::Ply];

    /// The loader of the format, `None` while photonlab has none (the file is refused,
    /// never read as another format). A new loader is one arm here.
    pub fn loader(self) -> Option<Loader> {
        match self {
            SceneFormat::Seed => Some(|bytes, path, _| super::seed::parse_seed(&decode_text(path, bytes, "scene file")?, path, base_dir(path))),
            SceneFormat::Obj => Some(|bytes, path, _| super::obj::parse_obj_scene(&decode_text(path, bytes, "scene file")?, path, base_dir(path))),
            SceneFormat::Ron => Some(|bytes, path, _| super::ron_scene::parse_ron_scene(&decode_text(path, bytes, "scene file")?, path, base_dir(path))),
            // Its `<include>`s and meshes are found from its path.
            SceneFormat::Mitsuba => Some(|bytes, path, defines| {
                let list: Vec<(String, String)> = defines.iter().map(|(k, v)| (k.clone(), v.clone())).collect();
                super::mitsuba::parse_mitsuba_text(path, decode_text(path, bytes, "scene file")?, &list)
            }),
            // A PLY file is a mesh without materials, lights or camera: Mitsuba scenes
            // (`<shape type="ply">`) read it.
            SceneFormat::Ply => None,
        }
    }

    /// The file extension (lower case, no dot).
    pub fn extension(self) -> &'static str {
        match self {
            SceneFormat::Seed | SceneFormat::Obj => "obj",
            SceneFormat::Ron => "ron",
            SceneFormat::Mitsuba => "xml",
            SceneFormat::Ply => "ply",
        }
    }

    /// What the files hold, for messages.
    pub fn describe(self) -> &'static str {
        match self {
            SceneFormat::Seed => "seed-dialect scenes",
            SceneFormat::Obj => "Wavefront OBJ + MTL",
            SceneFormat::Ron => "photonlab RON scenes",
            SceneFormat::Mitsuba => "Mitsuba 3 XML scenes",
            SceneFormat::Ply => "PLY meshes",
        }
    }
}

/// The formats photonlab reads as scenes and those it reads only as parts of one, for
/// messages that follow "photonlab reads": "`.obj` (...), `.ron` (...) and `.xml` (...);
/// `.ply` (...) only as shapes of a Mitsuba scene".
pub fn formats_read() -> String {
    let list = |supported: bool| {
        let mut out: Vec<String> = Vec::new();
        for f in SceneFormat::ALL.into_iter().filter(|f| f.loader().is_some() == supported) {
            let ext = format!("`.{}`", f.extension());
            match out.iter_mut().find(|s| s.starts_with(&ext)) {
                // `.obj` holds two formats: "`.obj` (seed-dialect scenes or Wavefront OBJ + MTL)".
                Some(s) => *s = format!("{} or {})", s.trim_end_matches(')'), f.describe()),
                None => out.push(format!("{ext} ({})", f.describe())),
            }
        }
        match out.split_last() {
            Some((last, rest)) if !rest.is_empty() => format!("{} and {last}", rest.join(", ")),
            _ => out.join(""),
        }
    };
    let (read, not_yet) = (list(true), list(false));
    if not_yet.is_empty() { read } else { format!("{read}; {not_yet} only as shapes of a Mitsuba scene") }
}

/// Loads any scene file into a [`SceneDesc`] (see the module doc for how the format is
/// chosen and what is refused). Errors wrap a [`ParseError`] with file, line and column
/// where the problem has a place in a file.
pub fn load_scene(path: &Path) -> Result<SceneDesc> {
    load_scene_with_defines(path, &Defines::new())
}

/// Scene parameters given on the command line (`-D name=value`), for the formats that
/// have them (Mitsuba's `$name`).
pub type Defines = std::collections::BTreeMap<String, String>;

/// [`load_scene`] with scene parameters; a format without parameters refuses them.
pub fn load_scene_with_defines(path: &Path, defines: &Defines) -> Result<SceneDesc> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read scene file {}", path.display()))?;
    load_scene_bytes_with(&bytes, path, defines)
}

/// [`load_scene`] on a file's contents already read (`path` names it and gives the
/// directory its textures and meshes are found in).
pub fn load_scene_bytes(bytes: &[u8], path: &Path) -> Result<SceneDesc> {
    load_scene_bytes_with(bytes, path, &Defines::new())
}

fn load_scene_bytes_with(bytes: &[u8], path: &Path, defines: &Defines) -> Result<SceneDesc> {
    let format = detect_format(path, bytes)?;
    let Some(loader) = format.loader() else {
        let msg = format!("{} are not scenes of their own (no camera, light or material); photonlab reads {}", format.describe(), formats_read());
        return Err(ParseError::new(path, 1, 1, msg).into());
    };
    if !defines.is_empty() && format != SceneFormat::Mitsuba {
        anyhow::bail!("scene parameters (-D) apply to Mitsuba XML scenes, and {} is not one", path.display());
    }
    let mut desc = loader(bytes, path, defines)?;
    if desc.triangles.is_empty() && desc.spheres.is_empty() && desc.rings.is_empty() {
        // The OBJ loader refuses an empty mesh itself, at its first skipped line.
        let text = String::from_utf8_lossy(bytes);
        let (line, col) = match format {
            SceneFormat::Ron => field_line_col(&text, "shapes").unwrap_or((1, 1)),
            _ => (1, 1),
        };
        return Err(ParseError::new(path, line, col, "not a scene: no face, sphere or ring found").into());
    }
    if let Some(w) = no_light_warning(&desc, path) {
        desc.warnings.push(w);
    }
    Ok(desc)
}

/// Chooses the format of the file at `path` from its extension, and for `.obj` from its
/// `bytes`. An extension photonlab does not know is a [`ParseError`] at 1:1 naming the
/// formats it reads.
pub fn detect_format(path: &Path, bytes: &[u8]) -> Result<SceneFormat, ParseError> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("obj") => Ok(if String::from_utf8_lossy(bytes).lines().any(is_seed_line) { SceneFormat::Seed } else { SceneFormat::Obj }),
        Some(e) => SceneFormat::ALL
            .into_iter()
            .find(|f| f.extension() == e)
            .ok_or_else(|| ParseError::new(path, 1, 1, format!("not a scene: photonlab does not read `.{e}` files; it reads {}", formats_read()))),
        None => Err(ParseError::new(path, 1, 1, format!("not a scene: the file name has no extension; photonlab reads {}", formats_read()))),
    }
}

/// Whether a line can only come from the seed dialect.
fn is_seed_line(line: &str) -> bool {
    let mut words = line.split_whitespace();
    let Some(kw) = words.next() else { return false };
    match kw {
        "material" | "diffuse" | "texture_file" | "reflective" | "roughness" | "emitted" | "m" | "f3" | "r" | "background_color" => true,
        "s" => words.count() == 4,
        _ => kw.starts_with("PerspectiveCamera") || kw.starts_with("OrthographicCamera"),
    }
}

/// (line, column) of the first `name:` in RON `text` outside comments, if any.
fn field_line_col(text: &str, name: &str) -> Option<(usize, usize)> {
    text.lines().enumerate().find_map(|(i, l)| {
        let code = l.split("//").next().unwrap_or("");
        let at = code.find(name)?;
        code[at + name.len()..].trim_start().starts_with(':').then(|| (i + 1, code[..at].chars().count() + 1))
    })
}

/// The warning for a scene without any light source: no emitting face and no light of
/// [`SceneDesc::lights`] with positive power. `None` when it has one.
pub fn no_light_warning(desc: &SceneDesc, path: &Path) -> Option<String> {
    let emitting_faces = desc.triangles.iter().any(|t| desc.materials.get(t.material as usize).is_some_and(|m| m.emitted.max_element() > 0.0));
    if emitting_faces || desc.lights.iter().any(emits) {
        return None;
    }
    Some(if desc.background.max_element() > 0.0 {
        format!(
            "{}: only the backdrop will be visible: the scene has no light source (no emitting face, no light), so every surface renders black against the background",
            path.display()
        )
    } else {
        format!("{}: the image will be black: the scene has no light source (no emitting face, no light, and a black background)", path.display())
    })
}

/// Whether a light sends out any power.
fn emits(light: &LightDesc) -> bool {
    match light {
        LightDesc::Point { intensity, .. } | LightDesc::Spot { intensity, .. } => intensity.max_element() > 0.0,
        LightDesc::Directional { irradiance, .. } => irradiance.max_element() > 0.0,
        LightDesc::Environment { radiance } => radiance.max_element() > 0.0,
        LightDesc::EnvironmentMap { image, scale, .. } => *scale > 0.0 && image.texels.iter().any(|t| t.max_element() > 0.0),
    }
}

/// Probe rays per side of the image in [`camera_sees_nothing`]: 32 x 32 pixel centres
/// (~1,000 rays, well under a millisecond), so an object a thirtieth of the image wide is
/// still met.
const PROBE: u32 = 32;

/// The warning for the built scene of the file at `path` when its camera sees no surface
/// at `width` x `height`: no ray through a grid of [`PROBE`] pixel centres across (as many
/// down as the aspect ratio gives) meets a primitive, so only the backdrop will be visible
/// (a camera looking away from the scene, or at the back of one-sided faces).
pub fn camera_sees_nothing(scene: &super::Scene, width: u32, height: u32, path: &Path) -> Option<String> {
    let rows = (PROBE as u64 * height as u64 / width.max(1) as u64).clamp(1, 4 * PROBE as u64) as u32;
    let camera = super::Camera::new(&scene.camera, PROBE, rows);
    let mut stats = crate::geometry::TraversalStats::default();
    let mut rays = (0..rows).flat_map(|y| (0..PROBE).map(move |x| (x, y)));
    let hit = rays.any(|(x, y)| scene.bvh.closest_hit(&camera.generate_ray(x, y, glam::Vec2::splat(0.5)), f32::INFINITY, &mut stats).is_some());
    (!hit).then(|| {
        format!(
            "{}: only the backdrop will be visible: no camera ray meets a surface ({PROBE} x {rows} rays across the image); check the camera's position and look_at",
            path.display()
        )
    })
}

fn base_dir(path: &Path) -> &Path {
    path.parent().unwrap_or(Path::new("."))
}

/// Reads a scene file as UTF-8 text; invalid UTF-8 is a [`ParseError`] at the first bad
/// byte.
pub fn read_scene_text(path: &Path) -> Result<String> {
    read_text_file(path, "scene file")
}

/// Reads a text input (`what`: "scene file", "experiment file", ...) as UTF-8; invalid
/// UTF-8 is a [`ParseError`] at the first bad byte.
pub fn read_text_file(path: &Path, what: &str) -> Result<String> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {what} {}", path.display()))?;
    decode_text(path, &bytes, what)
}

/// `bytes` of the file at `path` as UTF-8 text (see [`read_text_file`]).
pub fn decode_text(path: &Path, bytes: &[u8], what: &str) -> Result<String> {
    // A UTF-8 byte-order mark (what some Windows editors write first) is not text: left
    // in, it made the first keyword `\u{feff}material`, an unknown keyword that prints
    // exactly like a known one.
    let bytes = bytes.strip_prefix(&[0xEF, 0xBB, 0xBF]).unwrap_or(bytes);
    String::from_utf8(bytes.to_vec()).map_err(|e| {
        let valid = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        // The prefix is valid UTF-8 by construction.
        let prefix = std::str::from_utf8(valid).unwrap_or("");
        let line = prefix.matches('\n').count() + 1;
        let col = prefix.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        anyhow::Error::new(ParseError::new(path, line, col, format!("invalid UTF-8 in a {what}")))
    })
}

#[cfg(test)]
mod tests;
