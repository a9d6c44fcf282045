//! Running an experiment: load the scene, plan the stages, run them on a rayon pool of the
//! requested size, measure the image against the reference, write the run directory.
use crate::ecs::builtin::{assemble_film, spawn_pixels};
use crate::ecs::{
    ChosenSlot, Counters, DebugImages, DebugRequests, FilmRes, MemoryUsage, Notes, Pipeline, PlanContext, RunSettings, SceneRes, ShaderReads, Stage,
};
use crate::experiment::{DirectLight, Experiment, LightSampling};
use crate::film::{self, Film};
use crate::metrics::report::{ErrorReport, ImageStats, PlannedSlot, Report};
use crate::metrics::{compare, perceptual};
use crate::scene::Scene;
use crate::trace::Tracer;
use crate::warnings::Warnings;
use anyhow::{Context, Result, bail};
use bevy_ecs::prelude::World;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

mod notes;
use notes::framework_skips;
pub use notes::{NO_LIGHTS_NOTE, caustic_note, direct_light_note};

/// The default experiment `cargo run --release` renders, embedded so it runs anywhere.
pub const DEFAULT_EXPERIMENT: &str = include_str!("../experiments/default.ron");
/// Scenes built into the binary, by the path the embedded default experiment gives them
/// (its scene resolved against `experiments/`), so `photonlab` runs its default anywhere.
const EMBEDDED_SCENES: &[(&str, &str)] =
    &[("experiments/../scenes/cornell_box_reflective_sphere.obj", include_str!("../scenes/cornell_box_reflective_sphere.obj"))];

/// The embedded default experiment, its paths relative to the working directory.
pub fn default_experiment() -> Result<Experiment> {
    Experiment::from_str(DEFAULT_EXPERIMENT, Path::new("experiments/default.ron"))
}

/// Loads and builds the experiment's scene (falling back to the embedded copy of the
/// default experiment's scene when its file is not on disk, with a warning in the report;
/// any other missing path is an error, even one with the same file name). Returns the
/// scene and the seconds taken.
pub fn load_scene(exp: &Experiment) -> Result<(Arc<Scene>, f64)> {
    let t0 = Instant::now();
    let path = &exp.scene;
    let desc = if path.exists() {
        crate::scene::load::load_scene_with_defines(path, &exp.scene_defines)?
    } else if let Some((_, text)) = EMBEDDED_SCENES.iter().find(|(n, _)| path == Path::new(n)) {
        let mut d = crate::scene::load::load_scene_bytes(text.as_bytes(), path)?;
        d.warnings.push(format!("scene file {} not found: rendered the copy built into the binary", path.display()));
        d
    } else {
        bail!("scene file {} not found", path.display());
    };
    let mut scene = Scene::build(desc);
    if let Some(w) = crate::scene::load::camera_sees_nothing(&scene, exp.resolution.0, exp.resolution.1, path) {
        scene.warnings.push(w);
    }
    light_options(exp).apply(&mut scene.lights);
    Ok((Arc::new(scene), t0.elapsed().as_secs_f64()))
}

/// How to run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Show progress bars.
    pub progress: bool,
    /// Warnings found before the run (a command-line override a sweep replaced, ...);
    /// the scene's own are added, and all go to `report.json` `warnings`. Under
    /// `--strict` any of them stops the run before it starts.
    pub warnings: Warnings,
    /// Set from another thread to stop the run at its next row or photon batch
    /// ([`crate::ecs::cancel`]); the run then returns [`crate::ecs::Cancelled`].
    pub cancel: crate::ecs::Cancel,
}

/// What a run produced.
pub struct RunOutcome {
    pub film: Film,
    pub report: Report,
    pub debug_images: Vec<(String, Film)>,
    /// The experiment's reference image, read once for the error and kept for the
    /// error map (`None` without a reference).
    pub reference: Option<Film>,
    /// The FLIP error map behind `report.error.flip`: measured by [`write_outputs`] (with
    /// SSIM, on the output threads) or by [`perceptual::add`] for a run kept in memory.
    pub flip: Option<crate::metrics::flip::FlipError>,
}

pub fn resolve_threads(requested: usize) -> usize {
    if requested > 0 { requested } else { std::thread::available_parallelism().map_or(1, |n| n.get()) }
}

/// Builds the plan: the framework's setup/output systems plus every slot's chosen
/// variant, minus those the scene or experiment does not need (listed with reasons).
pub fn plan(exp: &Experiment, scene: Arc<Scene>, settings: RunSettings) -> Pipeline {
    let mut world = World::new();
    world.insert_resource(SceneRes(scene.clone()));
    world.insert_resource(settings);
    world.init_resource::<Counters>();
    world.init_resource::<MemoryUsage>();
    world.init_resource::<DebugImages>();
    world.init_resource::<Notes>();
    world.insert_resource(DebugRequests(exp.output.debug.clone()));
    world.resource_mut::<MemoryUsage>().set("bvh", scene.bvh.memory_bytes() as u64);
    let mut p = Pipeline::new(world);
    p.schedule(Stage::Setup, "pixels").1.add_systems(spawn_pixels);
    let slots = exp.stages.slots();
    // Each variant's answers about itself: the planner decides from these, not from names.
    let chosen: Vec<ChosenSlot> = slots.iter().map(|s| ChosenSlot { slot: s.slot, variant: s.variant, capabilities: s.system.capabilities(&scene) }).collect();
    let shade = chosen.iter().find(|s| s.slot == "shade").map(|s| s.capabilities).unwrap_or_default();
    p.world.insert_resource(ShaderReads(shade.reads_maps));
    let mut skipped: Vec<&'static str> = Vec::new();
    for s in &slots {
        let ctx = PlanContext { scene: &scene, chosen: &chosen, skipped: &skipped };
        if let Some(reason) = s.system.skip_reason(&ctx) {
            p.skip(s.slot, s.variant, reason);
            skipped.push(s.slot);
            continue;
        }
        for (what, reason) in s.system.partial_skips(&ctx) {
            p.skip(s.slot, &what, reason);
        }
        if let Some(missed) = s.system.unsampled_transport(&scene) {
            p.world.resource_mut::<Notes>().0.push(format!("{} `{}` cannot sample {missed}", s.slot, s.variant));
        }
        let (world, schedule) = p.schedule(s.stage, s.variant);
        s.system.install(world, schedule);
    }
    for (system, reason) in framework_skips(&scene) {
        p.skip("setup", system, reason);
    }
    if scene.lights.is_empty() && scene.sources.area_only() {
        p.world.resource_mut::<Notes>().0.push(NO_LIGHTS_NOTE.into());
    }
    if let Some(note) = direct_light_note(exp, &scene) {
        p.world.resource_mut::<Notes>().0.push(note);
    }
    if let Some(note) = caustic_note(&scene) {
        p.world.resource_mut::<Notes>().0.push(note);
    }
    p.schedule(Stage::Output, "film").1.add_systems(assemble_film);
    crate::viz::install(&mut p, &exp.output.debug);
    p
}

/// A reference smaller than the image cannot be compared (it is box-filtered down, never
/// up): refused from the file's header, before any stage runs or any file is written.
pub fn check_reference_size(exp: &Experiment) -> Result<()> {
    let Some(r) = &exp.reference else { return Ok(()) };
    crate::film::io::ensure_exr(r)?;
    let (rw, rh) = image::image_dimensions(r).with_context(|| format!("reading the reference image {}", r.display()))?;
    let (w, h) = exp.resolution;
    if rw < w || rh < h {
        anyhow::bail!(
            "reference {} is {rw}x{rh}, the image {w}x{h}: the reference must be at least as large (it is box-filtered down); render smaller or name another reference",
            r.display()
        );
    }
    Ok(())
}

/// The experiment's choices that live in the scene's [`Lights`](crate::material::Lights)
/// (`light_sampling`, `direct_light`): set where a scene is loaded for an experiment,
/// and checked where a shared scene is reused, from this one place.
#[derive(Clone, Copy)]
struct LightOptions {
    area_only: bool,
    ratio: bool,
}

fn light_options(exp: &Experiment) -> LightOptions {
    LightOptions { area_only: exp.light_sampling == LightSampling::Area, ratio: exp.direct_light == DirectLight::Ratio }
}

impl LightOptions {
    fn apply(self, lights: &mut crate::material::Lights) {
        lights.area_only = self.area_only;
        lights.ratio = self.ratio;
    }
    fn matches(self, lights: &crate::material::Lights) -> bool {
        lights.area_only == self.area_only && lights.ratio == self.ratio
    }
}

/// Runs an experiment in memory (no files): what tests and sweeps call.
pub fn execute(exp: &Experiment, scene: Arc<Scene>, load_seconds: f64, opts: &RunOptions) -> Result<RunOutcome> {
    // A scene built elsewhere (tests, embedders) gets the experiment's light sampling
    // and direct-light estimator.
    let options = light_options(exp);
    let scene = match Arc::try_unwrap(scene) {
        Ok(mut s) => {
            options.apply(&mut s.lights);
            Arc::new(s)
        }
        Err(shared) if options.matches(&shared.lights) => shared,
        Err(_) => bail!("the shared scene was built for another light_sampling or direct_light; load it with this experiment (run::load_scene)"),
    };
    let mut warnings = opts.warnings.fresh();
    warnings.extend(scene.warnings.iter().chain(opts.warnings.items()).cloned());
    warnings.check()?;
    let threads = resolve_threads(exp.threads);
    let settings = RunSettings {
        width: exp.resolution.0,
        height: exp.resolution.1,
        seed: exp.seed,
        threads,
        memory_budget_bytes: exp.memory_budget_mib.map_or(16 << 30, |m| m << 20),
        progress: opts.progress,
    };
    let slots = exp.stages.slots();
    let plan_rows: Vec<PlannedSlot> =
        slots.iter().map(|s| PlannedSlot { slot: s.slot.into(), stage: s.stage.name().into(), variant: s.variant.into(), params: s.params.clone() }).collect();
    check_reference_size(exp)?;
    let mut pipeline = plan(exp, scene.clone(), settings);
    // The reference is decoded (EXR, ~8 ms for the shipped 500x500 RLE files) on its own
    // thread while the stages run, so its decoding overlaps their serial parts instead of
    // adding to the run's wall time.
    let reference_loader = exp.reference.clone().map(|r| {
        std::thread::spawn(move || {
            let _s = tracing::info_span!("read_reference").entered();
            let film = film::read_exr(&r).with_context(|| format!("reading the reference image {}", r.display()));
            (r, film)
        })
    });
    let memory_at_start = crate::metrics::process_memory::reset_peak();
    let cancel = opts.cancel.clone();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("photonlab-worker-{i}"))
        .start_handler(move |_| crate::ecs::cancel::attach_to_thread(cancel.clone()))
        .build()
        .context("starting the worker threads")?;
    let out = pool.install(|| pipeline.run())?;
    let world = &mut pipeline.world;
    let film = world.remove_resource::<FilmRes>().map(|f| f.0).context("the output stage produced no image")?;
    let mut error_curve = Vec::new();
    let (error, reference) = match reference_loader {
        Some(loader) => {
            let (r, reference) = loader.join().map_err(|_| anyhow::anyhow!("the thread reading the reference image panicked"))?;
            let reference = reference?;
            // On the run's own threads (the comparison sums in parallel).
            let m = pool.install(|| compare(&film, &reference)).with_context(|| format!("comparing with {}", r.display()))?;
            error_curve =
                pool.install(|| measure_snapshots(world, &reference)).with_context(|| format!("comparing intermediate images with {}", r.display()))?;
            (
                Some(ErrorReport {
                    reference: r.display().to_string(),
                    rmse: m.rmse,
                    relmse: m.relmse,
                    mean_abs_pct: m.mean_abs_pct,
                    mean_bias_pct: m.mean_bias_pct,
                    // Measured with the outputs (`write_outputs`), or `perceptual::add`.
                    flip: None,
                    ssim: None,
                }),
                Some(reference),
            )
        }
        None => (None, None),
    };
    let mean = film.mean();
    let (nan, inf) = film.count_nan_inf();
    let stage_seconds: f64 = out.timings.iter().map(|t| t.seconds).sum();
    let (memory_bytes, peak_bytes_per_photon) = process_memory_figures(world, memory_at_start);
    let report = Report {
        experiment: exp.name().to_string(),
        scene: exp.scene.display().to_string(),
        seed: exp.seed,
        threads,
        resolution: [exp.resolution.0, exp.resolution.1],
        load_seconds,
        stages: Report::stage_rows(&out.timings),
        skipped: Report::skip_rows(&pipeline.skipped),
        plan: plan_rows,
        counters: world.resource::<Counters>().0.clone(),
        memory_bytes,
        peak_bytes_per_photon,
        total_seconds: load_seconds + stage_seconds,
        image: ImageStats { mean_rgb: [mean.x as f64, mean.y as f64, mean.z as f64], nan_pixels: nan, inf_pixels: inf },
        error,
        warnings: warnings.items().to_vec(),
        notes: std::mem::take(&mut world.resource_mut::<Notes>().0),
        error_curve,
    };
    let debug_images = std::mem::take(&mut world.resource_mut::<DebugImages>().0);
    Ok(RunOutcome { film, report, debug_images, reference, flip: None })
}

/// Runs an experiment without writing anything (no run directory, no trace): loads its
/// scene and executes it. What an embedder calls, e.g. the Python package's
/// `photonlab.run(..., out=None)`; [`run_to_dir`] is the same run plus its files.
pub fn run_in_memory(exp: &Experiment, opts: &RunOptions) -> Result<RunOutcome> {
    let (scene, load_seconds) = load_scene(exp)?;
    execute(exp, scene, load_seconds, opts)
}

/// The stages' own memory figures plus the process's: resident set when the stages
/// started (scene and BVH already loaded) and its peak during them. The peak's growth over
/// the start, per photon stored (all maps), is what a photon costs at the worst moment
/// (while photons are entities and the trees are being built).
fn process_memory_figures(
    world: &World,
    start: Option<crate::metrics::process_memory::ProcessMemory>,
) -> (std::collections::BTreeMap<String, u64>, Option<f64>) {
    let mut bytes = world.resource::<MemoryUsage>().0.clone();
    let (Some(start), Some(end)) = (start, crate::metrics::process_memory::read()) else { return (bytes, None) };
    bytes.insert("process_rss_at_start".into(), start.rss);
    bytes.insert("process_peak_rss".into(), end.peak_rss);
    let counters = &world.resource::<Counters>().0;
    let stored: u64 = counters.iter().filter(|(k, _)| k.starts_with("photons_stored_")).map(|(_, v)| *v).sum();
    // Only when the peak was really reset at the start (else it may predate this run).
    let per_photon = (stored > 0 && start.peak_rss <= start.rss + (1 << 20)).then(|| end.peak_rss.saturating_sub(start.rss) as f64 / stored as f64);
    (bytes, per_photon)
}

/// The error of each intermediate image a progressive variant recorded (see
/// [`Snapshots`](crate::metrics::report::Snapshots)) against the reference.
fn measure_snapshots(world: &World, reference: &Film) -> Result<Vec<crate::metrics::report::ErrorCurvePoint>> {
    let Some(snaps) = world.get_resource::<crate::metrics::report::Snapshots>() else { return Ok(Vec::new()) };
    let images = &world.resource::<DebugImages>().0;
    let mut out = Vec::new();
    for s in &snaps.0 {
        let Some((_, img)) = images.iter().find(|(n, _)| *n == s.image) else { continue };
        let m = compare(img, reference)?;
        out.push(crate::metrics::report::ErrorCurvePoint { pass: s.pass, photons: s.photons, seconds: s.seconds, rmse: m.rmse, relmse: m.relmse });
    }
    Ok(out)
}

/// Creates a new run directory under `root`: `name` if given (refused if it exists), or
/// `<experiment>-<UTC time>` made unique with a suffix. Never reuses a directory.
pub fn create_run_dir(root: &Path, name: Option<&str>, experiment: &str) -> Result<PathBuf> {
    if let Some(n) = name {
        check_run_name(n)?;
    }
    std::fs::create_dir_all(root).with_context(|| format!("creating {}", root.display()))?;
    if let Some(n) = name {
        let dir = root.join(n);
        std::fs::create_dir(&dir).with_context(|| format!("run directory {} already exists or cannot be made (--name never overwrites)", dir.display()))?;
        return Ok(dir);
    }
    let stamp = utc_stamp();
    for i in 0..10_000 {
        let dir = if i == 0 { root.join(format!("{experiment}-{stamp}")) } else { root.join(format!("{experiment}-{stamp}-{i}")) };
        if std::fs::create_dir(&dir).is_ok() {
            return Ok(dir);
        }
    }
    bail!("could not create a new run directory under {}", root.display())
}

/// `--name` is one plain directory name: `../x` or `/abs` would put the run outside `--out`.
pub fn check_run_name(n: &str) -> Result<()> {
    let mut parts = Path::new(n).components();
    if !matches!((parts.next(), parts.next()), (Some(std::path::Component::Normal(_)), None)) {
        bail!("--name {n}: a run's name is one directory name (no `/`, `..` or absolute path); put the directory in --out");
    }
    Ok(())
}

/// `YYYYMMDD-HHMMSS` in UTC (civil-from-days, Hinnant's algorithm).
fn utc_stamp() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}{m:02}{d:02}-{:02}{:02}{:02}", rem / 3600, rem / 60 % 60, rem % 60)
}

/// Runs an experiment into a new directory under `root` and writes image.exr, image.png,
/// experiment.ron, report.json, trace.json and any debug pictures.
pub fn run_to_dir(exp: &Experiment, root: &Path, name: Option<&str>, tracer: Option<&Tracer>, opts: &RunOptions) -> Result<(PathBuf, RunOutcome)> {
    check_reference_size(exp)?;
    let (scene, load_seconds) = load_scene(exp)?;
    run_loaded_to_dir(exp, scene, load_seconds, root, name, tracer, opts)
}

/// [`run_to_dir`] with the scene already loaded. The scene is loaded before the run
/// directory exists, so a file that is not a scene, and under `--strict` any warning
/// (printed here otherwise), writes nothing; `trace.json` starts with the stages.
pub fn run_loaded_to_dir(
    exp: &Experiment,
    scene: Arc<Scene>,
    load_seconds: f64,
    root: &Path,
    name: Option<&str>,
    tracer: Option<&Tracer>,
    opts: &RunOptions,
) -> Result<(PathBuf, RunOutcome)> {
    check_reference_size(exp)?;
    let mut warnings = opts.warnings.clone();
    warnings.extend(scene.warnings.iter().cloned());
    warnings.checkpoint()?;
    let root_existed = root.exists();
    let dir = create_run_dir(root, name, exp.name())?;
    let tracing_on = exp.output.trace && tracer.is_some();
    let info = crate::trace::RunInfo::of(exp);
    if let (true, Some(t)) = (tracing_on, tracer) {
        t.start_run(&dir.join("trace.json"), &info)?;
    }
    let result = {
        let _run = info.span().entered();
        execute(exp, scene, load_seconds, opts)
    };
    let trace_done = match (tracing_on, tracer) {
        (true, Some(t)) => t.finish_run(),
        _ => Ok(()),
    };
    let written = result.and_then(|mut outcome| {
        trace_done?;
        write_outputs(&dir, exp, &mut outcome)?;
        Ok(outcome)
    });
    match written {
        Ok(outcome) => Ok((dir, outcome)),
        Err(e) => {
            // A run that fails (scene that does not load, refused memory budget, a write
            // error) leaves nothing behind: the directory was made by this call, so
            // nothing in it is anyone else's (`tests/cli.rs`).
            let _ = std::fs::remove_dir_all(&dir);
            if !root_existed {
                let _ = std::fs::remove_dir(root); // only if empty
            }
            Err(e)
        }
    }
}

/// Writes the run directory's files and measures FLIP and SSIM into the report. The
/// encoders (EXR, the PNGs, the error maps) and FLIP are independent and each
/// single-threaded, so they run side by side, on the run's thread count; `report.json` is
/// written last (a run is finished when it exists).
pub fn write_outputs(dir: &Path, exp: &Experiment, outcome: &mut RunOutcome) -> Result<()> {
    use rayon::prelude::*;
    type Job<'a> = Box<dyn Fn() -> Result<()> + Send + Sync + 'a>;
    let seen = std::sync::OnceLock::new();
    {
        let outcome = &*outcome;
        // Longest first (FLIP); each job is its own task (`with_max_len(1)`), so an idle
        // thread takes the next job instead of waiting on a half of the list.
        let mut jobs: Vec<Job> = Vec::new();
        if let Some(reference) = &outcome.reference {
            jobs.push(Box::new(|| {
                let p = perceptual::measure(&outcome.film, reference, exp.output.exposure)?;
                p.flip.write_picture(&dir.join("flip_map.png"))?;
                let _ = seen.set(p);
                Ok(())
            }));
        }
        jobs.push(Box::new(|| film::write_png(&outcome.film, &dir.join("image.png"), exp.output.exposure)));
        if let Some(reference) = &outcome.reference {
            jobs.push(Box::new(move || crate::metrics::error_map::write_error_map(&outcome.film, reference, &dir.join("error_map.png"))));
        }
        jobs.push(Box::new(|| film::write_exr(&outcome.film, &dir.join("image.exr"))));
        jobs.push(Box::new(|| film::io::write_atomically(&dir.join("experiment.ron"), |p| Ok(std::fs::write(p, exp.to_ron())?))));
        for (name, img) in &outcome.debug_images {
            jobs.push(Box::new(move || film::write_png(img, &dir.join(format!("{name}.png")), 0.0)));
        }
        let _s = tracing::info_span!("write_outputs").entered();
        // On as many threads as the run was given (not rayon's global pool, which has one per core).
        let pool = rayon::ThreadPoolBuilder::new().num_threads(outcome.report.threads.max(1)).build().context("starting the output threads")?;
        pool.install(|| jobs.par_iter().with_max_len(1).map(|job| job()).collect::<Result<Vec<()>>>())?;
    }
    if let Some(p) = seen.into_inner() {
        perceptual::apply(outcome, p);
    }
    let json = serde_json::to_string_pretty(&outcome.report)?;
    film::io::write_atomically(&dir.join("report.json"), |p| Ok(std::fs::write(p, json)?))
}
