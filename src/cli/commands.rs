//! What each command does.
use super::{Cli, Command, Common};
use crate::experiment::{Experiment, Stages};
use crate::run::{RunOptions, check_reference_size, default_experiment, load_scene, run_loaded_to_dir};
use crate::sweep::overridden::CommandLineOverride;
use crate::trace::Tracer;
use crate::warnings::Warnings;
use anyhow::{Result, bail};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// Applies the shared flags to an experiment, in the order: --shade, --set, --spp, and
/// the direct flags (so `--shade direct --spp 8` works whichever way round).
pub fn apply_common(exp: &mut Experiment, c: &Common) -> Result<()> {
    if let Some(v) = &c.shade {
        exp.set(&format!("shade={v}"))?;
    }
    for s in &c.set {
        exp.set(s)?;
    }
    if let Some(n) = c.spp {
        exp.set(&format!("shade.spp={n}"))?;
    }
    if let Some(t) = c.threads {
        exp.threads = t;
    }
    if let Some(s) = c.seed {
        exp.seed = s;
    }
    if let Some(sz) = &c.size {
        if let [w, h] = sz[..] {
            // Name the flag the user typed, not the `--set` it stands for.
            exp.set(&format!("resolution=({w},{h})"))
                .map_err(|e| anyhow::anyhow!("--size {w} {h}: {}", e.to_string().trim_start_matches("--set resolution: ")))?;
        }
    }
    if let Some(r) = &c.reference {
        exp.reference = Some(r.clone());
    }
    if c.no_trace {
        exp.output.trace = false;
    }
    for d in &c.define {
        let (k, v) = d.split_once('=').ok_or_else(|| anyhow::anyhow!("-D {d}: expected NAME=VALUE"))?;
        exp.scene_defines.insert(k.to_string(), v.to_string());
    }
    Ok(())
}

/// A Mitsuba scene's film size and sampler count stand in for `--size` and `--spp` (the
/// latter where the shade stage has `spp`) when the command line gives neither.
pub fn apply_scene_hints(exp: &mut Experiment, c: &Common) -> Result<()> {
    if !crate::scene::mitsuba::is_mitsuba_file(&exp.scene) {
        return Ok(());
    }
    let defines: Vec<(String, String)> = exp.scene_defines.iter().map(|(k, v)| (k.clone(), v.clone())).collect();
    let hints = crate::scene::mitsuba::read_hints(&exp.scene, &defines)?;
    if let (None, Some((w, h))) = (&c.size, hints.resolution) {
        exp.set(&format!("resolution=({w},{h})"))?;
    }
    let spp_set = c.spp.is_some() || c.set.iter().any(|s| s.starts_with("shade.spp=") || s.starts_with("shade="));
    if let (false, Some(n), true) = (spp_set, hints.spp, exp.stages.shade.params_ron().contains("spp:")) {
        exp.set(&format!("shade.spp={n}"))?;
    }
    Ok(())
}

/// The overrides the flags make, as typed and as `--set` assignments, in the order
/// [`apply_common`] applies them (to tell which ones a sweep's runs replace).
pub fn command_line_overrides(c: &Common) -> Vec<CommandLineOverride> {
    let o = |flag: String, assignment: String| CommandLineOverride { flag, assignment };
    let mut out = Vec::new();
    if let Some(v) = &c.shade {
        out.push(o(format!("--shade {v}"), format!("shade={v}")));
    }
    out.extend(c.set.iter().map(|s| o(format!("--set {s}"), s.clone())));
    if let Some(n) = c.spp {
        out.push(o(format!("--spp {n}"), format!("shade.spp={n}")));
    }
    if let Some(t) = c.threads {
        out.push(o(format!("--threads {t}"), format!("threads={t}")));
    }
    if let Some(s) = c.seed {
        out.push(o(format!("--seed {s}"), format!("seed={s}")));
    }
    if let Some([w, h]) = c.size.as_deref().and_then(|s| <[u32; 2]>::try_from(s).ok()) {
        out.push(o(format!("--size {w} {h}"), format!("resolution=({w},{h})")));
    }
    if let Some(r) = &c.reference {
        out.push(o(format!("--reference {}", r.display()), format!("reference={}", r.display())));
    }
    if c.no_trace {
        out.push(o("--no-trace".into(), "output.trace=false".into()));
    }
    out
}

fn merged(a: &Common, b: &Common) -> Common {
    // clap's global flags land on the subcommand's copy; keep whichever was given.
    let mut m = b.clone();
    m.out = b.out.clone().or(a.out.clone());
    m.name = b.name.clone().or(a.name.clone());
    m.threads = b.threads.or(a.threads);
    m.seed = b.seed.or(a.seed);
    m.size = b.size.clone().or(a.size.clone());
    m.set = a.set.iter().chain(&b.set).cloned().collect();
    m.reference = b.reference.clone().or(a.reference.clone());
    m.shade = b.shade.clone().or(a.shade.clone());
    m.spp = b.spp.or(a.spp);
    m.no_trace = a.no_trace || b.no_trace;
    m.define = a.define.iter().chain(&b.define).cloned().collect();
    m.quiet = a.quiet || b.quiet;
    m.strict = a.strict || b.strict;
    m
}

pub fn main_with(cli: Cli) -> Result<()> {
    // `stages`, `compare` and `report` take none of the run flags: given before them, they
    // are an error rather than ignored (`photonlab --out X compare a b` would write to runs/).
    if matches!(&cli.command, Some(Command::Stages | Command::Compare { .. } | Command::Report { .. } | Command::ExportMitsuba { .. })) {
        let given = cli.common.given();
        if !given.is_empty() {
            bail!("{} do(es) not apply to this command; `photonlab <command> --help` lists its options", given.join(", "));
        }
    }
    let (mut exp, common) = match &cli.command {
        None => {
            let mut e = default_experiment()?;
            if e.reference.as_ref().is_some_and(|r| !r.exists()) {
                eprintln!("note: reference image not found here; the error will not be measured");
                e.reference = None;
            }
            (e, cli.common.clone())
        }
        Some(Command::Run { experiment, common, .. }) => (Experiment::load(experiment)?, merged(&cli.common, common)),
        Some(Command::Render { scene, common }) => (render_experiment(scene)?, merged(&cli.common, common)),
        Some(Command::Stages) => {
            print_stages();
            return Ok(());
        }
        Some(Command::Reference { scene, seconds, mitsuba, common }) => {
            return super::sweep_cmds::reference(render_experiment(scene)?, *seconds, *mitsuba, &merged(&cli.common, common));
        }
        Some(Command::Compare { a, b, out, name, exposure }) => return super::sweep_cmds::compare(a, b, out.as_deref(), name.as_deref(), *exposure),
        Some(Command::Report { dir, metric }) => return super::sweep_cmds::report(dir, *metric),
        Some(Command::ExportMitsuba { scene, out, size, spp }) => return crate::scene::mitsuba_export::command(scene, out, size.as_deref(), *spp),
        Some(Command::Slurm { experiment, script, cpus_per_task, common }) => {
            return super::sweep_cmds::slurm(experiment, script.as_deref(), *cpus_per_task, &merged(&cli.common, common));
        }
    };
    apply_common(&mut exp, &common)?;
    if matches!(cli.command, Some(Command::Render { .. })) {
        apply_scene_hints(&mut exp, &common)?;
    }
    if let Some(r) = &exp.reference {
        if !r.exists() {
            bail!("reference image {} not found", r.display());
        }
    }
    if let Some(Command::Run { experiment, task, resume, no_sweep, metric, .. }) = &cli.command {
        if *no_sweep {
            exp.sweep = None;
        }
        if exp.sweep.is_some() {
            return super::sweep_cmds::run_sweep(&exp, experiment, &common, *task, resume.as_deref(), *metric);
        }
        if task.is_some() || resume.is_some() {
            bail!("--task and --resume are for sweeps, and {} has no `sweep`", experiment.display());
        }
    }
    // The scene is loaded before the run directory exists: one that is not a scene, and
    // under --strict any warning, writes nothing. A load error also names the place the
    // experiment file gave the scene.
    check_reference_size(&exp)?;
    let (scene, load_seconds) = match &cli.command {
        Some(Command::Run { experiment, .. }) => {
            load_scene(&exp).map_err(|e| crate::sweep::origin::scene_error(e, &exp.scene, experiment, &[], &command_line_overrides(&common)))?
        }
        _ => load_scene(&exp)?,
    };
    let tracer = if exp.output.trace { Tracer::init() } else { None };
    let progress = !common.quiet && std::io::stderr().is_terminal();
    let root = common.out.clone().unwrap_or_else(|| PathBuf::from("runs"));
    let opts = RunOptions { progress, warnings: Warnings::new(common.strict, true), ..Default::default() };
    let (dir, outcome) = run_loaded_to_dir(&exp, scene, load_seconds, &root, common.name.as_deref(), tracer.as_ref(), &opts)?;
    if !common.quiet {
        print!("{}", outcome.report.summary());
    }
    println!("wrote {}", dir.display());
    Ok(())
}

/// `render SCENE`: the default stages on a scene file.
pub fn render_experiment(scene: &Path) -> Result<Experiment> {
    let name = scene.file_stem().map_or("render".into(), |s| s.to_string_lossy().into_owned());
    // The framework's defaults plus precomputed radiance photons (Christensen 1999), which
    // make final gathering fast enough for a clean 500x500 image in seconds.
    let mut stages = Stages::default();
    stages.set("cache", None, "radiance_photons")?;
    Ok(Experiment {
        name: Some(name),
        scene: scene.to_path_buf(),
        resolution: (500, 500),
        seed: 1,
        threads: 0,
        reference: None,
        memory_budget_mib: None,
        stages,
        light_sampling: Default::default(),
        direct_light: Default::default(),
        output: Default::default(),
        sweep: None,
        scene_defines: Default::default(),
    })
}

fn print_stages() {
    print!("{}", crate::experiment::catalogue::print(&crate::experiment::catalogue::catalogue()));
}
