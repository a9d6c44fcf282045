//! Declarative experiments: a RON file naming a scene, the variant of each stage with its
//! parameters, an optional reference image and sweep.
//!
//! ```ron
//! (
//!     scene: "../scenes/cornell_box_reflective_sphere.obj", // relative to this file
//!     resolution: (500, 500),
//!     seed: 1,
//!     threads: 0,                                           // 0 = every core
//!     reference: "../refs/cornell_box_reflective_sphere_ref.exr",
//!     stages: (shade: path(spp: 64)),
//! )
//! ```
pub mod catalogue;
pub mod overrides;
pub mod stages_macro;

pub use crate::systems::Stages;

use crate::ecs::{Stage, StageSystem};
use crate::error::ParseError;
use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The RON dialect experiments are read with: `Some(..)` may be left out, and
/// `variant(params)` needs no double parentheses.
pub fn ron_options() -> ron::Options {
    ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME | ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES)
}

/// One stage slot of an experiment, as planned.
pub struct SlotInfo<'a> {
    pub slot: &'static str,
    pub stage: Stage,
    pub variant: &'static str,
    pub params: String,
    pub system: &'a dyn StageSystem,
}

fn default_resolution() -> (u32, u32) {
    (500, 500)
}
fn default_seed() -> u64 {
    1
}

/// What to write besides the image.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputOptions {
    /// PNG exposure in stops (the EXR is always linear and unscaled).
    pub exposure: f32,
    /// Debug pictures to write beside the render, by name (e.g. `"shadow_rays"`,
    /// `"photons"`); each stage says which it can make.
    pub debug: Vec<String>,
    /// Write a Chrome trace (`trace.json`).
    pub trace: bool,
}

impl Default for OutputOptions {
    fn default() -> Self {
        OutputOptions { exposure: 0.0, debug: Vec::new(), trace: true }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// Name of the experiment (default: the file stem).
    #[serde(default)]
    pub name: Option<String>,
    /// Scene file (seed dialect `.obj`, native `.ron`, or a plain OBJ), relative to the
    /// experiment file.
    pub scene: PathBuf,
    #[serde(default = "default_resolution")]
    pub resolution: (u32, u32),
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Worker threads; 0 = all cores.
    #[serde(default)]
    pub threads: usize,
    /// Reference image (EXR) to measure error against, relative to the experiment file.
    #[serde(default)]
    pub reference: Option<PathBuf>,
    /// Memory budget for photon maps, in MiB (casting more is refused up front).
    #[serde(default)]
    pub memory_budget_mib: Option<u64>,
    #[serde(default)]
    pub stages: Stages,
    /// How shading points sample the area lights: `solid_angle` (default: triangles that
    /// subtend ≥ 0.1 sr are sampled uniformly in solid angle, Arvo 1995; smaller ones by
    /// area) or `area` (every triangle by area, as pbrt-v3 and the seed did), to measure
    /// what the spherical sampler buys on a scene.
    #[serde(default)]
    pub light_sampling: LightSampling,
    /// How shading points estimate direct light: `mis` (default: light and cosine
    /// samples combined by the power heuristic, Veach 1997) or `ratio` (the closed-form
    /// unshadowed light times the fraction of those samples' shadow rays that reach it,
    /// Heitz, Hill & McGuire 2018: noise only in penumbrae; consistent, not unbiased).
    /// The path tracer and the reference renderer always use MIS.
    #[serde(default)]
    pub direct_light: DirectLight,
    #[serde(default)]
    pub output: OutputOptions,
    /// Optional sweep: several runs of this experiment with overrides (see [`Sweep`]).
    #[serde(default)]
    pub sweep: Option<Sweep>,
    /// Values of a Mitsuba XML scene's `$name` parameters (`-D name=value`), which win over
    /// the file's `<default>`s.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub scene_defines: std::collections::BTreeMap<String, String>,
}

/// Light sampling at shading points (see [`Experiment::light_sampling`]).
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq, Eq, Hash)]
#[serde(rename_all = "snake_case")]
pub enum LightSampling {
    #[default]
    SolidAngle,
    Area,
}

/// Direct-light estimator at shading points (see [`Experiment::direct_light`]).
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq, Eq, Hash)]
#[serde(rename_all = "snake_case")]
pub enum DirectLight {
    #[default]
    Mis,
    Ratio,
}

/// A sweep: the base experiment run several times, each run with its own `--set`
/// overrides. Runs are the explicit `runs` followed by every combination of `grid`
/// (the grid crossed with each explicit run when both are given).
///
/// ```ron
/// sweep: (
///     runs: [(name: "full", set: ["shadow_test=full"]), (name: "off", set: ["shadow_test=off"])],
///     grid: [("photons.count", ["log(1e4, 1e6, 5)"]), ("photon_tree", ["midpoint", "median"])],
/// )
/// ```
/// A grid value `log(FROM, TO, COUNT)` or `lin(FROM, TO, COUNT)` stands for COUNT values
/// spaced evenly in log10 or linearly, ends included ([`crate::sweep::range`]).
/// Paths set in a sweep (`scene=...`, `reference=...`) are relative to the experiment file.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Sweep {
    pub runs: Vec<SweepRun>,
    /// (override path, values as RON text) pairs, crossed.
    pub grid: Vec<(String, Vec<String>)>,
}

#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SweepRun {
    /// Sub-directory name (default: made from the overrides).
    pub name: Option<String>,
    /// `PATH=VALUE` overrides, as for `--set`.
    pub set: Vec<String>,
}

impl Experiment {
    /// Parses an experiment from RON text; `file` is used in error messages and to
    /// resolve relative paths.
    pub fn from_str(text: &str, file: &Path) -> Result<Experiment> {
        let mut e: Experiment = ron_options().from_str(text).map_err(|e| ParseError::new(file, e.span.start.line, e.span.start.col, e.code.to_string()))?;
        let base = file.parent().unwrap_or(Path::new("."));
        e.scene = resolve(base, &e.scene);
        e.reference = e.reference.as_ref().map(|r| resolve(base, r));
        if e.name.is_none() {
            e.name = file.file_stem().map(|s| s.to_string_lossy().into_owned());
        }
        e.validate().map_err(|(field, m)| {
            // Semantic checks point at their field when the file spells it out.
            let (line, col) = field_position(text, field).unwrap_or((1, 1));
            ParseError::new(file, line, col, m)
        })?;
        e.check_sweep_overrides(text, file)?;
        Ok(e)
    }

    /// Every sweep run's overrides applied to a copy of the experiment now, so that a bad
    /// `set` or grid value is an error with its position before anything runs (not a
    /// failed run half way through the sweep).
    fn check_sweep_overrides(&self, text: &str, file: &Path) -> Result<()> {
        let Some(sweep) = &self.sweep else { return Ok(()) };
        for run in crate::sweep::plan::expand(sweep) {
            let mut e = self.clone();
            e.sweep = None;
            for s in &run.set {
                if let Err(err) = e.set(s) {
                    // Point at the override's own text: a `set` entry, else the grid axis.
                    let path = s.split_once('=').map_or(s.as_str(), |(p, _)| p);
                    let at = text.find(&format!("\"{s}\"")).or_else(|| text.find(&format!("\"{path}\""))).unwrap_or(0);
                    let (line, col) = line_col(text, at);
                    return Err(ParseError::new(file, line, col, format!("sweep run {} ({}): {err:#}", run.index, run.name)).into());
                }
            }
        }
        Ok(())
    }

    pub fn load(path: &Path) -> Result<Experiment> {
        let text = crate::scene::load::read_text_file(path, "experiment file")?;
        Experiment::from_str(&text, path)
    }

    pub fn name(&self) -> &str {
        self.name.as_deref().unwrap_or("experiment")
    }

    /// The checks serde cannot make: `Err((field, message))`.
    fn validate(&self) -> std::result::Result<(), (&'static str, String)> {
        let (w, h) = self.resolution;
        if w == 0 || h == 0 || w > 16384 || h > 16384 {
            return Err(("resolution", format!("resolution ({w}, {h}) must be within 1..=16384 on each side")));
        }
        if let Some(bad) = self.output.debug.iter().find(|d| !DEBUG_PICTURES.contains(&d.as_str())) {
            return Err(("debug", format!("unknown debug picture `{bad}`; valid: {}", DEBUG_PICTURES.join(", "))));
        }
        for (path, values) in self.sweep.iter().flat_map(|s| &s.grid) {
            for v in values {
                crate::sweep::range::grid_values(v).map_err(|m| ("grid", format!("sweep grid `{path}`: {m}")))?;
            }
        }
        // A shading variant with `spp` renders at least one sample, so 0 is refused rather
        // than taken as 1 while the report and experiment.ron say 0 (a time budget,
        // `seconds` > 0, replaces spp and may leave it 0).
        let shade = self.stages.shade.params_ron();
        let field = |name: &str| param_value(&shade, name);
        if field("spp") == Some("0") && !field("seconds").and_then(|v| v.parse::<f64>().ok()).is_some_and(|s| s > 0.0) {
            return Err(("spp", format!("shade `{}`: spp must be at least 1 (or set seconds for a time budget)", self.stages.shade.name())));
        }
        if self.memory_budget_mib.is_some_and(|m| m > MAX_MEMORY_BUDGET_MIB) {
            return Err(("memory_budget_mib", format!("memory_budget_mib must be at most {MAX_MEMORY_BUDGET_MIB} (1 PiB)")));
        }
        Ok(())
    }

    /// Applies one `--set PATH=VALUE` override.
    pub fn set(&mut self, assignment: &str) -> Result<()> {
        let Some((path, value)) = assignment.split_once('=') else {
            bail!("--set expects PATH=VALUE, got `{assignment}`");
        };
        let (path, value) = (path.trim(), value.trim());
        let val = || overrides::parse_value(value);
        let num = |v: ron::Value| -> Result<u64> { Ok(v.into_rust::<u64>().with_context(|| format!("--set {path}: expected a whole number, got `{value}`"))?) };
        match path {
            "name" => self.name = Some(value.to_string()),
            "scene" => self.scene = PathBuf::from(value),
            // `reference=none` (or empty) drops an inherited reference, e.g. for a sweep
            // run on a scene that has none.
            "reference" => self.reference = if value.is_empty() || value == "none" { None } else { Some(PathBuf::from(value)) },
            "seed" => self.seed = num(val()?)?,
            "threads" => self.threads = num(val()?)? as usize,
            "memory_budget_mib" => self.memory_budget_mib = Some(num(val()?)?),
            "light_sampling" => {
                self.light_sampling = match value {
                    "solid_angle" => LightSampling::SolidAngle,
                    "area" => LightSampling::Area,
                    _ => bail!("--set light_sampling: unknown value `{value}`; valid: solid_angle, area"),
                }
            }
            "direct_light" => {
                self.direct_light = match value {
                    "mis" => DirectLight::Mis,
                    "ratio" => DirectLight::Ratio,
                    _ => bail!("--set direct_light: unknown value `{value}`; valid: mis, ratio"),
                }
            }
            "resolution" => self.resolution = val()?.into_rust::<(u32, u32)>().with_context(|| format!("--set resolution: expected (W, H), got `{value}`"))?,
            "output.exposure" => {
                self.output.exposure = val()?.into_rust::<f32>().with_context(|| format!("--set output.exposure: expected a number, got `{value}`"))?
            }
            "output.trace" => {
                self.output.trace = val()?.into_rust::<bool>().with_context(|| format!("--set output.trace: expected true/false, got `{value}`"))?
            }
            "output.debug" => self.output.debug = value.split(',').map(|s| s.trim().to_string()).filter(|s| !s.is_empty()).collect(),
            _ => {
                let (slot, field) = match path.split_once('.') {
                    Some((s, f)) => (s, Some(f)),
                    None => (path, None),
                };
                if Stages::variants_of(slot).is_none() {
                    bail!(
                        "unknown --set path `{path}`; valid: name, scene, reference, seed, threads, resolution, memory_budget_mib, light_sampling, direct_light, output.exposure, output.trace, output.debug, or a stage ({}) / STAGE.PARAM",
                        Stages::SLOTS.join(", ")
                    );
                }
                self.stages.set(slot, field, value)?;
            }
        }
        self.validate().map_err(|(_, m)| anyhow::anyhow!("--set {path}: {m}"))?;
        Ok(())
    }

    /// The experiment as RON text (what the run directory keeps as `experiment.ron`).
    pub fn to_ron(&self) -> String {
        let cfg = ron::ser::PrettyConfig::new().extensions(ron::extensions::Extensions::IMPLICIT_SOME | ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES);
        ron::ser::to_string_pretty(self, cfg).unwrap_or_default()
    }
}

/// Every debug picture a run can write (`output.debug`): the pictures of `viz` and the
/// shadow-ray map the shading stage draws.
pub const DEBUG_PICTURES: [&str; 5] =
    [crate::viz::PICTURES[0], crate::viz::PICTURES[1], crate::viz::PICTURES[2], crate::viz::PICTURES[3], crate::render::shadow_rays_image::SHADOW_RAYS_IMAGE];

/// The value text of `name` in a parameter struct's compact RON (`(spp:4,kernel:box)`).
fn param_value<'a>(ron: &'a str, name: &str) -> Option<&'a str> {
    let inner = ron.trim().strip_prefix('(')?.strip_suffix(')')?;
    inner.split(',').filter_map(|kv| kv.split_once(':')).find(|(k, _)| k.trim() == name).map(|(_, v)| v.trim())
}

/// The largest `memory_budget_mib` (1 PiB): its byte count must fit in a u64.
pub const MAX_MEMORY_BUDGET_MIB: u64 = 1 << 30;

/// 1-based (line, column) of the first `name:` in `text` that starts an identifier (a
/// field of the experiment), for errors found after parsing.
pub(crate) fn field_position(text: &str, name: &str) -> Option<(usize, usize)> {
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    let at = text
        .match_indices(name)
        .map(|(i, _)| i)
        .find(|&i| !text[..i].chars().next_back().is_some_and(ident) && text[i + name.len()..].trim_start().starts_with(':'))?;
    Some(line_col(text, at))
}

/// 1-based (line, column in characters) of byte offset `at` in `text`.
pub(crate) fn line_col(text: &str, at: usize) -> (usize, usize) {
    let before = text.get(..at).unwrap_or(text);
    (before.matches('\n').count() + 1, before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1)
}

fn resolve(base: &Path, p: &Path) -> PathBuf {
    if p.is_absolute() { p.to_path_buf() } else { base.join(p) }
}

#[cfg(test)]
mod tests;
