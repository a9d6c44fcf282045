//! One entry point for every scene format: [`load_scene`] looks at the file and hands it
//! to the right loader.
//!
//! Dispatch:
//! - `.ron`, or a file whose first significant character is `(`: the native RON format
//!   ([`super::ron_scene`]).
//! - otherwise (normally `.obj`), if any line starts with a keyword only the seed dialect
//!   has (`material`, `diffuse`, `texture_file`, `reflective`, `roughness`, `emitted`, `m`,
//!   `f3`, `r`, `background_color`, a camera block, or `s` with four fields, which an OBJ
//!   smoothing group `s 1` / `s off` never has): the seed dialect ([`super::seed`]).
//! - else a plain Wavefront OBJ (+MTL) through `tobj` ([`super::obj::load_obj_scene`]):
//!   two-sided faces, a default camera framing the mesh. A plain OBJ without an emitting
//!   (`Ke`) material still loads, with a warning, because meshes are also loaded for
//!   geometry-only work (BVH benchmarks, visibility tests); to light one, wrap it in a
//!   RON scene with a `mesh(...)` shape and an emitter.
use std::path::Path;

use anyhow::{Context, Result};

use super::desc::SceneDesc;
use crate::error::ParseError;

/// The formats [`load_scene`] recognises.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SceneFormat {
    Seed,
    Ron,
    Obj,
}

/// Loads any supported scene file into a [`SceneDesc`] (see the module doc for how the
/// format is chosen). Errors wrap a [`ParseError`] with file, line and column where the
/// problem has a place in a file.
pub fn load_scene(path: &Path) -> Result<SceneDesc> {
    if super::mitsuba::is_mitsuba_file(path) {
        return super::mitsuba::parse_mitsuba(path, &[]);
    }
    let text = read_scene_text(path)?;
    let base_dir = path.parent().unwrap_or(Path::new("."));
    match detect_format(path, &text) {
        SceneFormat::Ron => super::ron_scene::parse_ron_scene(&text, path, base_dir),
        SceneFormat::Seed => super::seed::parse_seed(&text, path, base_dir),
        SceneFormat::Obj => super::obj::load_obj_scene(path),
    }
}

/// Chooses the loader for `text` read from `path`.
pub fn detect_format(path: &Path, text: &str) -> SceneFormat {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if ext.as_deref() == Some("ron") {
        return SceneFormat::Ron;
    }
    let first_significant = text.lines().map(str::trim_start).find(|l| !l.is_empty() && !l.starts_with('#') && !l.starts_with("//"));
    if first_significant.is_some_and(|l| l.starts_with('(')) {
        return SceneFormat::Ron;
    }
    if text.lines().any(is_seed_line) { SceneFormat::Seed } else { SceneFormat::Obj }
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

/// Reads a scene file as UTF-8 text; invalid UTF-8 is a [`ParseError`] at the first bad
/// byte.
pub fn read_scene_text(path: &Path) -> Result<String> {
    read_text_file(path, "scene file")
}

/// Reads a text input (`what`: "scene file", "experiment file", ...) as UTF-8; invalid
/// UTF-8 is a [`ParseError`] at the first bad byte.
pub fn read_text_file(path: &Path, what: &str) -> Result<String> {
    let mut bytes = std::fs::read(path).with_context(|| format!("cannot read {what} {}", path.display()))?;
    // A UTF-8 byte-order mark (what some Windows editors write first) is not text: left
    // in, it made the first keyword `\u{feff}material`, an unknown keyword that prints
    // exactly like a known one.
    if bytes.starts_with(&[0xEF, 0xBB, 0xBF]) {
        bytes.drain(..3);
    }
    String::from_utf8(bytes).map_err(|e| {
        let valid = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        // The prefix is valid UTF-8 by construction.
        let prefix = std::str::from_utf8(valid).unwrap_or("");
        let line = prefix.matches('\n').count() + 1;
        let col = prefix.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        anyhow::Error::new(ParseError::new(path, line, col, format!("invalid UTF-8 in a {what}")))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn scenes_dir() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes")
    }

    #[test]
    fn formats_are_detected() {
        let p = Path::new("x.obj");
        assert_eq!(detect_format(p, "v 0 0 0\nf3 1 1 1\n"), SceneFormat::Seed);
        assert_eq!(detect_format(p, "mtllib a.mtl\nv 0 0 0\ns off\ns 1\nf 1 2 3\n"), SceneFormat::Obj);
        assert_eq!(detect_format(p, "s 0 0 0 1\n"), SceneFormat::Seed);
        assert_eq!(detect_format(p, "PerspectiveCamera {\n}\n"), SceneFormat::Seed);
        assert_eq!(detect_format(Path::new("x.RON"), ""), SceneFormat::Ron);
        assert_eq!(detect_format(Path::new("x.scene"), "// c\n(\n shapes: [])"), SceneFormat::Ron);
    }

    #[test]
    fn every_shipped_scene_loads() {
        let mut n = 0;
        for entry in std::fs::read_dir(scenes_dir()).unwrap() {
            let path = entry.unwrap().path();
            let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
            if ext == "obj" || ext == "ron" {
                let scene = load_scene(&path).unwrap_or_else(|e| panic!("{}: {e:#}", path.display()));
                assert!(!scene.triangles.is_empty(), "{}", path.display());
                n += 1;
            }
        }
        assert!(n >= 6, "expected the five seed scenes and the RON Cornell box, found {n}");
    }

    #[test]
    fn invalid_utf8_names_the_line() {
        let dir = std::env::temp_dir().join(format!("photonlab-load-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bad.obj");
        std::fs::write(&path, b"material\ndiffuse 1 1 1\nv 0 \xff 0\n").unwrap();
        let err = load_scene(&path).unwrap_err();
        let pe = err.downcast_ref::<ParseError>().unwrap();
        assert_eq!((pe.line, pe.column), (3, 5));
        assert!(load_scene(&dir.join("missing.obj")).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// A shipped scene saved with a UTF-8 byte-order mark and CRLF line ends (a Windows
    /// editor) loads as the original does.
    #[test]
    fn byte_order_mark_and_crlf_are_accepted() {
        let dir = std::env::temp_dir().join(format!("photonlab-bom-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let original = scenes_dir().join("cornell_box.obj");
        let text = std::fs::read_to_string(&original).unwrap();
        let mut bytes = vec![0xEF, 0xBB, 0xBF];
        bytes.extend(text.replace('\n', "\r\n").into_bytes());
        let path = dir.join("cornell_box.obj");
        std::fs::write(&path, bytes).unwrap();
        let (a, b) = (load_scene(&original).unwrap(), load_scene(&path).unwrap_or_else(|e| panic!("{e:#}")));
        assert_eq!((a.triangles, a.materials), (b.triangles, b.materials));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
