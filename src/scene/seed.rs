//! The seed project's scene dialect: Wavefront-OBJ-like text with material blocks,
//! spheres, rings and a camera block. Every keyword and its physical meaning is specified
//! in docs/seed_format.md; this parser follows it line by line.
//!
//! Design choices the page leaves open, made here on purpose:
//! - Faces are stored as vertex indices and turned into triangles at the end of the file,
//!   so a `vt` always reaches "the most recently read `v`" even if a face using that vertex
//!   came first. An index must refer to a vertex already read (no forward references).
//! - A material keyword given twice in one block is an error (one of the two is a typo).
//! - A primitive before any `m` uses material 0, with a warning (the seed's default).
//! - The camera block needs all its fields; a missing camera gives
//!   [`CameraDesc::default`] with a warning.
//!
//! Errors are [`ParseError`]s (1-based line and column); nothing here panics on any input.
use std::collections::HashMap;
use std::path::{Path, PathBuf};

use anyhow::Result;
use glam::{Vec2, Vec3};

use super::desc::{Albedo, CameraDesc, MaterialDesc, RingDesc, SceneDesc, SphereDesc, TriangleDesc};
use super::texture_io::{load_texture, srgb_to_linear_rgb};
use crate::error::ParseError;
pub(crate) use lexer::{Tok, number, tokenize};

mod camera;
mod lexer;
#[cfg(test)]
mod tests;

/// Loads a seed-dialect scene file; textures are looked up next to it.
pub fn load_seed(path: &Path) -> Result<SceneDesc> {
    let text = super::load::read_scene_text(path)?;
    let base_dir = path.parent().unwrap_or(Path::new("."));
    parse_seed(&text, path, base_dir)
}

/// Parses seed-dialect `text`. `file` names the source in errors and warnings (and gives
/// the scene its name); textures are read from `base_dir`.
pub fn parse_seed(text: &str, file: &Path, base_dir: &Path) -> Result<SceneDesc> {
    let mut parser = Parser::new(file, base_dir);
    parser.parse(text)?;
    Ok(parser.finish())
}

/// One material's bookkeeping beyond [`MaterialDesc`]: where each keyword was seen.
struct MaterialState {
    line: usize,
    albedo_line: Option<usize>,
    reflective_line: Option<usize>,
    roughness_line: Option<usize>,
    emitted_line: Option<usize>,
}

/// A face awaiting the end of the file (see the module doc), 0-based vertex indices.
struct PendingTri {
    v: [usize; 3],
    material: u32,
    line: usize,
}

struct Parser<'a> {
    file: &'a Path,
    base_dir: &'a Path,
    scene: SceneDesc,
    states: Vec<MaterialState>,
    positions: Vec<Vec3>,
    uvs: Vec<Vec2>,
    faces: Vec<PendingTri>,
    current: Option<u32>,
    warned_no_m: bool,
    camera_line: Option<usize>,
    background_line: Option<usize>,
    textures_by_path: HashMap<PathBuf, u32>,
}

impl<'a> Parser<'a> {
    fn new(file: &'a Path, base_dir: &'a Path) -> Self {
        let name = file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        Parser {
            file,
            base_dir,
            scene: SceneDesc { name, background: Vec3::ONE, ..SceneDesc::default() },
            states: Vec::new(),
            positions: Vec::new(),
            uvs: Vec::new(),
            faces: Vec::new(),
            current: None,
            warned_no_m: false,
            camera_line: None,
            background_line: None,
            textures_by_path: HashMap::new(),
        }
    }

    fn err(&self, t: &Tok, msg: impl Into<String>) -> ParseError {
        ParseError::new(self.file, t.line, t.col, msg)
    }

    fn warn(&mut self, line: usize, msg: impl std::fmt::Display) {
        let w = format!("{}:{line}: {msg}", self.file.display());
        self.scene.warnings.push(w);
    }

    fn parse(&mut self, text: &str) -> Result<(), ParseError> {
        let lines: Vec<&str> = text.lines().collect();
        let mut toks = Vec::new();
        let mut i = 0;
        while i < lines.len() {
            tokenize(lines[i], i + 1, false, &mut toks);
            if let Some(kw) = toks.first() {
                if kw.text.starts_with("PerspectiveCamera") || kw.text.starts_with("OrthographicCamera") {
                    i = self.camera_block(&lines, i)?;
                    continue;
                }
                self.line(&toks)?;
            }
            i += 1;
        }
        Ok(())
    }

    /// Checks that `toks` (keyword first) has exactly `n` fields.
    fn fields<'t>(&self, toks: &'t [Tok<'t>], n: usize, what: &str) -> Result<&'t [Tok<'t>], ParseError> {
        let kw = &toks[0];
        let got = toks.len() - 1;
        if got == n {
            return Ok(&toks[1..]);
        }
        let msg = format!("`{}` takes {n} field(s) ({what}), found {got}", kw.text);
        Err(match toks.get(n + 1) {
            Some(extra) => self.err(extra, msg),
            None => {
                let last = toks[toks.len() - 1];
                ParseError::new(self.file, last.line, last.end_col(), msg)
            }
        })
    }

    fn vec3(&self, toks: &[Tok], what: &str) -> Result<Vec3, ParseError> {
        let f = self.fields(toks, 3, what)?;
        Ok(Vec3::new(number(self.file, &f[0], what)?, number(self.file, &f[1], what)?, number(self.file, &f[2], what)?))
    }

    /// A non-negative linear colour.
    fn color(&self, toks: &[Tok]) -> Result<Vec3, ParseError> {
        let what = "R G B";
        let c = self.vec3(toks, what)?;
        for (k, t) in toks[1..].iter().enumerate() {
            if c[k] < 0.0 {
                return Err(self.err(t, format!("`{}`: negative colour component {}", toks[0].text, c[k])));
            }
        }
        Ok(c)
    }

    fn line(&mut self, toks: &[Tok]) -> Result<(), ParseError> {
        let kw = toks[0];
        match kw.text {
            "material" => {
                self.fields(toks, 0, "none")?;
                let index = self.scene.materials.len();
                self.scene.materials.push(MaterialDesc { name: format!("material {index}"), diffuse: Albedo::Constant(Vec3::ZERO), ..MaterialDesc::default() });
                self.states.push(MaterialState { line: kw.line, albedo_line: None, reflective_line: None, roughness_line: None, emitted_line: None });
            }
            "diffuse" => {
                let c = self.color(toks)?;
                self.material_field(&kw, |s| &mut s.albedo_line)?.diffuse = Albedo::Constant(c);
            }
            "texture_file" => {
                let f = self.fields(toks, 1, "file name")?;
                let tex = self.texture(&f[0])?;
                self.material_field(&kw, |s| &mut s.albedo_line)?.diffuse = Albedo::Texture(tex);
            }
            "reflective" => {
                let c = self.color(toks)?;
                self.material_field(&kw, |s| &mut s.reflective_line)?.reflective = c;
            }
            "emitted" => {
                let c = self.color(toks)?;
                self.material_field(&kw, |s| &mut s.emitted_line)?.emitted = c;
            }
            "roughness" => {
                let f = self.fields(toks, 1, "X")?;
                let x = number(self.file, &f[0], "roughness")?;
                if x < 0.0 {
                    return Err(self.err(&f[0], format!("roughness must be >= 0, found {x}")));
                }
                self.material_field(&kw, |s| &mut s.roughness_line)?.roughness = x;
            }
            "m" => {
                let f = self.fields(toks, 1, "material index")?;
                let n = self.scene.materials.len();
                if n == 0 {
                    return Err(self.err(&kw, "`m` before any `material` block"));
                }
                match f[0].text.parse::<usize>() {
                    Ok(k) if k < n => self.current = Some(k as u32),
                    Ok(k) => {
                        return Err(self.err(&f[0], format!("material {k} does not exist ({n} defined so far, numbered from 0)")));
                    }
                    Err(_) => {
                        return Err(self.err(&f[0], format!("expected a material index, found `{}`", f[0].text)));
                    }
                }
            }
            "v" => {
                let p = self.vec3(toks, "X Y Z")?;
                self.positions.push(p);
                self.uvs.push(Vec2::ZERO);
            }
            "vt" => {
                let f = self.fields(toks, 2, "S T")?;
                let uv = Vec2::new(number(self.file, &f[0], "S")?, number(self.file, &f[1], "T")?);
                match self.uvs.last_mut() {
                    Some(last) => *last = uv,
                    None => {
                        return Err(self.err(&kw, "`vt` before any `v` (it sets the uv of the latest vertex)"));
                    }
                }
            }
            "f" | "f3" => {
                let n = if kw.text == "f" { 4 } else { 3 };
                let f = self.fields(toks, n, if n == 4 { "A B C D" } else { "A B C" })?;
                let mut idx = [0usize; 4];
                for (k, t) in f.iter().enumerate() {
                    idx[k] = self.vertex_index(t)?;
                }
                let material = self.material_for(&kw)?;
                self.faces.push(PendingTri { v: [idx[0], idx[1], idx[2]], material, line: kw.line });
                if n == 4 {
                    self.faces.push(PendingTri { v: [idx[0], idx[2], idx[3]], material, line: kw.line });
                }
            }
            "s" => {
                let f = self.fields(toks, 4, "X Y Z R")?;
                let center = self.vec3(&toks[..4], "X Y Z")?;
                let radius = number(self.file, &f[3], "radius")?;
                if radius <= 0.0 {
                    return Err(self.err(&f[3], format!("sphere radius must be > 0, found {radius}")));
                }
                let material = self.material_for(&kw)?;
                self.scene.spheres.push(SphereDesc { center, radius, material });
            }
            "r" => {
                let f = self.fields(toks, 6, "X Y Z H RIN ROUT")?;
                let center = self.vec3(&toks[..4], "X Y Z")?;
                let height = number(self.file, &f[3], "height")?;
                let r_in = number(self.file, &f[4], "inner radius")?;
                let r_out = number(self.file, &f[5], "outer radius")?;
                if height <= 0.0 {
                    return Err(self.err(&f[3], format!("ring height must be > 0, found {height}")));
                }
                if r_in < 0.0 {
                    return Err(self.err(&f[4], format!("ring inner radius must be >= 0, found {r_in}")));
                }
                if r_out <= r_in {
                    return Err(self.err(&f[5], format!("ring outer radius {r_out} must exceed the inner radius {r_in}")));
                }
                let material = self.material_for(&kw)?;
                self.scene.rings.push(RingDesc { center, height, r_in, r_out, material });
            }
            "background_color" => {
                let c = self.color(toks)?;
                if let Some(prev) = self.background_line {
                    return Err(self.err(&kw, format!("second `background_color` (first at line {prev})")));
                }
                self.background_line = Some(kw.line);
                self.scene.background = srgb_to_linear_rgb(c);
            }
            other => return Err(self.err(&kw, format!("unknown keyword `{other}`"))),
        }
        Ok(())
    }

    /// The current material for a property keyword, recording the keyword's line and
    /// refusing duplicates.
    fn material_field(&mut self, kw: &Tok, slot: impl Fn(&mut MaterialState) -> &mut Option<usize>) -> Result<&mut MaterialDesc, ParseError> {
        let file = self.file;
        let Some(state) = self.states.last_mut() else {
            return Err(ParseError::new(file, kw.line, kw.col, format!("`{}` outside a `material` block", kw.text)));
        };
        let block_line = state.line;
        let seen = slot(state);
        if let Some(prev) = *seen {
            let msg = format!("`{}` given twice for the material at line {block_line} (first at line {prev})", kw.text);
            return Err(ParseError::new(file, kw.line, kw.col, msg));
        }
        *seen = Some(kw.line);
        let last = self.scene.materials.len() - 1;
        Ok(&mut self.scene.materials[last])
    }

    fn material_for(&mut self, kw: &Tok) -> Result<u32, ParseError> {
        if let Some(m) = self.current {
            return Ok(m);
        }
        if self.scene.materials.is_empty() {
            return Err(self.err(kw, "primitive before any `material` block"));
        }
        if !self.warned_no_m {
            self.warned_no_m = true;
            self.warn(kw.line, "primitive before any `m`: using material 0");
        }
        Ok(0)
    }

    /// A 1-based vertex reference that must name a vertex already read.
    fn vertex_index(&self, t: &Tok) -> Result<usize, ParseError> {
        let n = self.positions.len();
        match t.text.parse::<usize>() {
            Ok(k) if (1..=n).contains(&k) => Ok(k - 1),
            Ok(k) => Err(self.err(t, format!("vertex index {k} out of range (1..={n}: {n} vertices read so far)"))),
            Err(_) => Err(self.err(t, format!("expected a vertex index (1-based), found `{}`", t.text))),
        }
    }

    fn texture(&mut self, t: &Tok) -> Result<u32, ParseError> {
        let path = self.base_dir.join(t.text);
        if let Some(&k) = self.textures_by_path.get(&path) {
            return Ok(k);
        }
        let tex = load_texture(&path, t.text).map_err(|e| self.err(t, format!("texture_file: {e:#}")))?;
        let k = self.scene.textures.len() as u32;
        self.scene.textures.push(tex);
        self.textures_by_path.insert(path, k);
        Ok(k)
    }

    fn camera_block(&mut self, lines: &[&str], start: usize) -> Result<usize, ParseError> {
        let (camera, next) = camera::parse_block(self.file, lines, start)?;
        if let Some(prev) = self.camera_line {
            return Err(ParseError::new(self.file, start + 1, 1, format!("second camera block (first at line {prev})")));
        }
        self.camera_line = Some(start + 1);
        self.scene.camera = camera;
        Ok(next)
    }

    fn finish(mut self) -> SceneDesc {
        for k in 0..self.scene.materials.len() {
            let line = self.states[k].line;
            if self.states[k].albedo_line.is_none() {
                self.warn(line, format_args!("material {k} has neither `diffuse` nor `texture_file`: black diffuse"));
            }
            let textures = &self.scene.textures;
            if let Some(w) = self.scene.materials[k].conserve_energy(textures) {
                self.warn(line, w);
            }
        }
        let mut triangles = Vec::with_capacity(self.faces.len());
        let mut skipped = Vec::new();
        for f in &self.faces {
            let tri = TriangleDesc { p: f.v.map(|i| self.positions[i]), uv: f.v.map(|i| self.uvs[i]), material: f.material, two_sided: false, normals: None };
            let repeated = f.v[0] == f.v[1] || f.v[1] == f.v[2] || f.v[0] == f.v[2];
            if repeated || tri.is_degenerate() {
                skipped.push((f.line, repeated));
            } else {
                triangles.push(tri);
            }
        }
        for (line, repeated) in skipped {
            let why = if repeated { "repeats a vertex" } else { "has zero area" };
            self.warn(line, format_args!("skipped a degenerate triangle: it {why}"));
        }
        self.scene.triangles = triangles;
        if self.camera_line.is_none() {
            let c = CameraDesc::default();
            self.scene.warnings.push(format!("{}: no camera block: using the default camera {c:?}", self.file.display()));
        }
        self.scene
    }
}
