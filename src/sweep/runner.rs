//! Running a sweep: every run one after another in this process, each into its own
//! sub-directory of the sweep directory with the normal run outputs and its own Chrome
//! trace. Each distinct scene is loaded (and its BVH built) once, all of them before the
//! first run starts ([`prepare_sweep`]), and shared.
//!
//! A run is finished when its `report.json` exists (it is written last, atomically), so
//! an interrupted sweep keeps its finished runs and `--resume` redoes only the rest; a
//! half-written run directory is removed and run again. `--task I` runs only run `I`
//! into a shared directory, which is how a batch system (Slurm job arrays) spreads a
//! sweep over nodes; `photonlab report DIR` then merges what the tasks wrote.
use super::origin::scene_error;
use super::overridden::{CommandLineOverride, replaced_overrides};
use super::plan::{PlannedRun, expand, run_experiment};
use crate::experiment::{DirectLight, Experiment, LightSampling};
use crate::run::{RunOptions, execute, load_scene, write_outputs};
use crate::scene::Scene;
use crate::trace::Tracer;
use crate::warnings::Warnings;
use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// What was asked of the sweep.
#[derive(Clone, Debug, Default)]
pub struct SweepOptions {
    /// Run only this run (0-based).
    pub task: Option<usize>,
    /// Skip runs whose `report.json` exists (`--resume`, and always with `--task`).
    pub resume: bool,
    /// Show the sweep's progress bar (runs done / total, ETA; stderr is a terminal).
    pub progress: bool,
    /// Print one line per run (plain text, with runs done / total and ETA).
    pub verbose: bool,
    /// The command line's overrides, already applied to the base experiment: a run whose
    /// own override replaces one gets a warning (see [`super::overridden`]).
    pub command_line: Vec<CommandLineOverride>,
    /// Where the sweep's warnings go (`--strict`, the terminal).
    pub warnings: Warnings,
}

/// `sweep.json` in the sweep directory: what the sweep is, so a report can say how
/// many runs are still missing.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Manifest {
    pub experiment: String,
    pub experiment_file: String,
    pub runs: Vec<PlannedRun>,
}

/// What happened to each run.
#[derive(Debug, Default)]
pub struct SweepOutcome {
    pub finished: Vec<String>,
    pub skipped: Vec<String>,
    pub failed: Vec<(String, String)>,
}

/// Loads each distinct scene once (keyed by its canonical path and the experiment's
/// light options).
#[derive(Default)]
pub struct SceneCache {
    /// The scene, the seconds its load took, and whether a run has used it yet.
    scenes: HashMap<(PathBuf, LightSampling, DirectLight), (Arc<Scene>, f64, bool)>,
}

impl SceneCache {
    fn key(exp: &Experiment) -> (PathBuf, LightSampling, DirectLight) {
        (exp.scene.canonicalize().unwrap_or_else(|_| exp.scene.clone()), exp.light_sampling, exp.direct_light)
    }

    /// Loads the scene of `exp` unless it is loaded; returns it.
    pub fn preload(&mut self, exp: &Experiment) -> Result<Arc<Scene>> {
        let key = Self::key(exp);
        if let Some((s, _, _)) = self.scenes.get(&key) {
            return Ok(s.clone());
        }
        let (scene, secs) = load_scene(exp)?;
        self.scenes.insert(key, (scene.clone(), secs, false));
        Ok(scene)
    }

    /// The scene of `exp`, the seconds its load took (0 after the first run that used
    /// it), and whether an earlier run used it.
    pub fn get(&mut self, exp: &Experiment) -> Result<(Arc<Scene>, f64, bool)> {
        self.preload(exp)?;
        let entry = self.scenes.get_mut(&Self::key(exp)).context("the scene just loaded is missing from the cache")?;
        let used = std::mem::replace(&mut entry.2, true);
        Ok((entry.0.clone(), if used { 0.0 } else { entry.1 }, used))
    }
    pub fn len(&self) -> usize {
        self.scenes.len()
    }
    pub fn is_empty(&self) -> bool {
        self.scenes.is_empty()
    }
}

/// The planned runs of `base` (which must have a sweep), each checked by building its
/// experiment, so a bad override fails before anything runs.
pub fn plan_runs(base: &Experiment, experiment_file: &Path) -> Result<Vec<(PlannedRun, Experiment)>> {
    let Some(sweep) = &base.sweep else { bail!("{} has no sweep", experiment_file.display()) };
    expand(sweep)
        .into_iter()
        .map(|mut r| {
            let e = run_experiment(base, experiment_file, &r)?;
            r.fingerprint = Some(super::plan::fingerprint(&e));
            if let Some(rf) = &e.reference {
                if !rf.exists() {
                    bail!("sweep run {} ({}): reference image {} not found", r.index, r.name, rf.display());
                }
            }
            Ok((r, e))
        })
        .collect()
}

/// Writes `path` through a temporary name unique to this process (several tasks of a
/// job array may write the same file at once).
pub fn write_shared(path: &Path, text: &str) -> Result<()> {
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))
}

/// A sweep ready to run: its runs planned and checked, the scenes of the runs it will run
/// loaded, its warnings found (and under `--strict` refused), all before any directory of
/// the sweep is written.
pub struct PreparedSweep<'a> {
    base: &'a Experiment,
    experiment_file: &'a Path,
    opts: &'a SweepOptions,
    runs: Vec<(PlannedRun, Experiment)>,
    /// Per run (by index): the warnings its report records besides the scene's.
    run_warnings: Vec<Vec<String>>,
    cache: SceneCache,
}

/// Plans the sweep of `base`, warns about command-line overrides its runs replace, and
/// loads the scene of every run it will run (only run `task` with `--task`): a scene that
/// does not load fails here, at the place its path was written
/// ([`super::origin::scene_error`]), before any run starts.
pub fn prepare_sweep<'a>(base: &'a Experiment, experiment_file: &'a Path, opts: &'a SweepOptions) -> Result<PreparedSweep<'a>> {
    let runs = plan_runs(base, experiment_file)?;
    if let Some(t) = opts.task {
        if t >= runs.len() {
            bail!("--task {t}: the sweep has {} runs (tasks 0..={})", runs.len(), runs.len().saturating_sub(1));
        }
    }
    let mut warnings = opts.warnings.clone();
    let mut run_warnings = vec![Vec::new(); runs.len()];
    for r in replaced_overrides(&opts.command_line, &runs) {
        // A task names only its own run.
        if opts.task.is_none_or(|t| r.runs.iter().any(|x| x.0 == t)) {
            warnings.push(r.summary(runs.len()));
        }
        for (i, w) in run_warnings.iter_mut().enumerate() {
            w.extend(r.run_warning(i));
        }
    }
    let mut cache = SceneCache::default();
    for (run, exp) in runs.iter().filter(|(r, _)| opts.task.is_none_or(|t| t == r.index)) {
        let scene = cache.preload(exp).map_err(|e| scene_error(e, &exp.scene, experiment_file, &run.set, &opts.command_line))?;
        warnings.extend(scene.warnings.iter().cloned());
    }
    warnings.checkpoint()?;
    Ok(PreparedSweep { base, experiment_file, opts, runs, run_warnings, cache })
}

/// Runs the sweep of `base` into `sweep_dir` (which exists): [`prepare_sweep`], then
/// [`PreparedSweep::run`].
pub fn run_sweep(base: &Experiment, experiment_file: &Path, sweep_dir: &Path, opts: &SweepOptions, tracer: Option<&Tracer>) -> Result<SweepOutcome> {
    prepare_sweep(base, experiment_file, opts)?.run(sweep_dir, tracer)
}

impl PreparedSweep<'_> {
    /// Runs the sweep into `sweep_dir` (which exists).
    pub fn run(mut self, sweep_dir: &Path, tracer: Option<&Tracer>) -> Result<SweepOutcome> {
        let (base, opts, runs) = (self.base, self.opts, std::mem::take(&mut self.runs));
        let manifest = Manifest {
            experiment: base.name().to_string(),
            experiment_file: self.experiment_file.display().to_string(),
            runs: runs.iter().map(|(r, _)| r.clone()).collect(),
        };
        write_shared(&sweep_dir.join("sweep.json"), &serde_json::to_string_pretty(&manifest)?)?;
        write_shared(&sweep_dir.join("sweep.ron"), &base.to_ron())?;
        let mut out = SweepOutcome::default();
        let todo = runs.iter().filter(|(r, _)| opts.task.is_none_or(|t| t == r.index)).count();
        let mut progress = Progress::new(todo, opts);
        for (run, exp) in &runs {
            if opts.task.is_some_and(|t| t != run.index) {
                continue;
            }
            let dir = sweep_dir.join(&run.name);
            if dir.join("report.json").exists() {
                if opts.resume || opts.task.is_some() {
                    check_same_run(&dir, run)?;
                    progress.skipped(&format!("{}: already finished, skipped", run.name));
                    out.skipped.push(run.name.clone());
                    continue;
                }
                bail!("{} already holds a finished run (use --resume {} to continue a sweep)", dir.display(), sweep_dir.display());
            }
            if dir.exists() {
                remove_partial_run(&dir)?;
            }
            let mut warnings = opts.warnings.fresh();
            warnings.extend(self.run_warnings[run.index].iter().cloned());
            // The sweep's bar is the one progress display: no stage bars under it.
            let run_opts = RunOptions { progress: false, warnings, ..Default::default() };
            progress.starting(&run.name);
            match run_one(run, exp, &dir, &mut self.cache, &run_opts, tracer) {
                Ok(line) => {
                    progress.finished(&format!("{}: {line}", run.name));
                    out.finished.push(run.name.clone());
                }
                Err(e) => {
                    let msg = format!("{e:#}");
                    progress.failed(&format!("{}: failed: {msg}", run.name));
                    crate::film::io::write_atomically(&dir.join("error.txt"), |p| Ok(std::fs::write(p, &msg)?)).ok();
                    out.failed.push((run.name.clone(), msg));
                }
            }
        }
        Ok(out)
    }
}

/// The sweep's overall progress: runs done of those this call runs, and the time left at
/// the mean time per run so far. On a terminal (`progress`) an indicatif bar on stderr
/// with the lines printed above it; otherwise (`--quiet`, or stderr not a terminal, as in
/// CI logs) plain lines on stdout, no escape codes.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    verbose: bool,
    total: usize,
    done: usize,
    /// Runs really run (not skipped) and their seconds: what the ETA is made of.
    ran: usize,
    ran_seconds: f64,
    started: Option<std::time::Instant>,
}

impl Progress {
    fn new(total: usize, opts: &SweepOptions) -> Progress {
        let bar = opts.progress.then(|| {
            let b = indicatif::ProgressBar::new(total as u64);
            if let Ok(style) = indicatif::ProgressStyle::with_template("{prefix:>12} [{bar:40}] {pos}/{len} runs {elapsed_precise} eta {eta} {msg}") {
                b.set_style(style.progress_chars("=> "));
            }
            b.set_prefix("sweep");
            b.enable_steady_tick(std::time::Duration::from_millis(500));
            b
        });
        Progress { bar, verbose: opts.verbose, total, done: 0, ran: 0, ran_seconds: 0.0, started: None }
    }

    fn starting(&mut self, name: &str) {
        self.started = Some(std::time::Instant::now());
        if let Some(b) = &self.bar {
            b.set_message(name.to_string());
        }
    }

    /// `[3/12] ... (eta 40 s)`: the ETA from the runs run so far.
    fn line(&self, text: &str) -> String {
        let left = self.total - self.done;
        let eta = if self.ran > 0 && left > 0 { format!(" (eta {})", seconds(self.ran_seconds / self.ran as f64 * left as f64)) } else { String::new() };
        format!("[{}/{}] {text}{eta}", self.done, self.total)
    }

    fn print(&self, line: String, error: bool) {
        let emit = || if error { eprintln!("{line}") } else { println!("{line}") };
        match &self.bar {
            Some(b) if self.verbose || error => b.suspend(emit),
            Some(_) => {}
            None if self.verbose || error => emit(),
            None => {}
        }
    }

    fn step(&mut self, text: &str, ran: bool, error: bool) {
        self.done += 1;
        if ran && let Some(t) = self.started.take() {
            self.ran += 1;
            self.ran_seconds += t.elapsed().as_secs_f64();
        }
        if let Some(b) = &self.bar {
            b.inc(1);
        }
        self.print(self.line(text), error);
    }

    fn skipped(&mut self, text: &str) {
        self.step(text, false, false);
    }
    fn finished(&mut self, text: &str) {
        self.step(text, true, false);
    }
    fn failed(&mut self, text: &str) {
        self.step(text, true, true);
    }
}

/// A duration for a progress line: `4.2 s`, `95 s`, `12 min 05 s`, `3 h 20 min`.
fn seconds(s: f64) -> String {
    let t = s.max(0.0).round() as u64;
    match s {
        s if s < 10.0 => format!("{s:.1} s"),
        s if s < 120.0 => format!("{t} s"),
        s if s < 7200.0 => format!("{} min {:02} s", t / 60, t % 60),
        _ => format!("{} h {:02} min", t / 3600, t / 60 % 60),
    }
}

impl Drop for Progress {
    /// The bar leaves the terminal when the sweep ends, however it ends.
    fn drop(&mut self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// A finished run is kept by `--resume` / `--task` only if it ran this plan's experiment:
/// after the base experiment or the command-line flags change, an old result under the
/// same name would mix silently into `results.csv`.
pub fn check_same_run(dir: &Path, run: &PlannedRun) -> Result<()> {
    let text = std::fs::read_to_string(dir.join("sweep_run.json")).with_context(|| format!("reading {}/sweep_run.json", dir.display()))?;
    let done: PlannedRun = serde_json::from_str(&text).with_context(|| format!("parsing {}/sweep_run.json", dir.display()))?;
    match (&done.fingerprint, &run.fingerprint) {
        (Some(a), Some(b)) if a != b => bail!(
            "{} finished with other settings than this sweep's run {} (the experiment, its overrides or the command-line flags changed since); \
             use a new sweep directory, or remove that run to redo it",
            dir.display(),
            run.name
        ),
        _ => Ok(()),
    }
}

/// A run directory without `report.json` is what an interrupted run leaves: it is
/// removed, but only if it is one of ours (it holds `sweep_run.json`) or empty.
fn remove_partial_run(dir: &Path) -> Result<()> {
    let empty = std::fs::read_dir(dir).map(|mut d| d.next().is_none()).unwrap_or(false);
    if !empty && !dir.join("sweep_run.json").exists() {
        bail!("{} exists and is not a run of this sweep; move it away first", dir.display());
    }
    std::fs::remove_dir_all(dir).with_context(|| format!("removing the unfinished run {}", dir.display()))
}

fn run_one(run: &PlannedRun, exp: &Experiment, dir: &Path, cache: &mut SceneCache, opts: &RunOptions, tracer: Option<&Tracer>) -> Result<String> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let planned = serde_json::to_string_pretty(run)?;
    crate::film::io::write_atomically(&dir.join("sweep_run.json"), |p| Ok(std::fs::write(p, planned)?))?;
    let tracing_on = exp.output.trace && tracer.is_some();
    let info = crate::trace::RunInfo::of(exp);
    if let (true, Some(t)) = (tracing_on, tracer) {
        t.start_run(&dir.join("trace.json"), &info)?;
    }
    let result = (|| {
        let _run = info.span().entered();
        let (scene, load_seconds, cached) = {
            let _s = tracing::info_span!("stage", name = "load").entered();
            cache.get(exp)?
        };
        let mut o = execute(exp, scene, load_seconds, opts)?;
        if cached {
            o.report.notes.push("scene and BVH shared with an earlier run of the sweep (loaded once; load_seconds 0)".into());
        }
        Ok::<_, anyhow::Error>(o)
    })();
    let trace_done = match (tracing_on, tracer) {
        (true, Some(t)) => t.finish_run(),
        _ => Ok(()),
    };
    let mut outcome = result?;
    trace_done?;
    write_outputs(dir, exp, &mut outcome)?;
    let r = &outcome.report;
    let err = r.error.as_ref().map_or(String::new(), |e| format!(", RMSE {:.5}{}", e.rmse, e.flip.map_or(String::new(), |f| format!(", FLIP {f:.4}"))));
    Ok(format!("{:.3} s{err}", r.total_seconds))
}
