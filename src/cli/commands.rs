//! What each command does.
use super::{Cli, Command, Common};
use crate::experiment::{Experiment, Stages};
use crate::run::{RunOptions, default_experiment, run_to_dir};
use crate::trace::Tracer;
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
    Ok(())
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
    m.quiet = a.quiet || b.quiet;
    m
}

pub fn main_with(cli: Cli) -> Result<()> {
    // `stages`, `compare` and `report` take none of the run flags: given before them, they
    // used to be ignored silently (`photonlab --out X compare a b` still wrote to runs/).
    if matches!(&cli.command, Some(Command::Stages | Command::Compare { .. } | Command::Report { .. })) {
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
        Some(Command::Reference { scene, seconds, common }) => {
            return super::sweep_cmds::reference(render_experiment(scene)?, *seconds, &merged(&cli.common, common));
        }
        Some(Command::Compare { a, b, out, name, exposure }) => return super::sweep_cmds::compare(a, b, out.as_deref(), name.as_deref(), *exposure),
        Some(Command::Report { dir, metric }) => return super::sweep_cmds::report(dir, *metric),
        Some(Command::Slurm { experiment, script, common }) => {
            return super::sweep_cmds::slurm(experiment, script.as_deref(), &merged(&cli.common, common));
        }
    };
    apply_common(&mut exp, &common)?;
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
    let tracer = if exp.output.trace { Tracer::init() } else { None };
    let progress = !common.quiet && std::io::stderr().is_terminal();
    let root = common.out.clone().unwrap_or_else(|| PathBuf::from("runs"));
    let (dir, outcome) = run_to_dir(&exp, &root, common.name.as_deref(), tracer.as_ref(), &RunOptions { progress })?;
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
    })
}

fn print_stages() {
    let d = Stages::default();
    println!("stage slots (set with --set SLOT=VARIANT or --set SLOT.PARAM=VALUE):");
    for s in d.slots() {
        let variants = Stages::variants_of(s.slot).unwrap_or(&[]);
        println!("  {:<14} [{}] default {}{}", s.slot, variants.join(" | "), s.variant, s.params);
    }
    println!("experiment-wide choices (set with --set NAME=VALUE or `NAME: value` in the file):");
    println!("  {:<14} [solid_angle | area] default solid_angle (how shading points sample light triangles)", "light_sampling");
    println!("  {:<14} [mis | ratio] default mis (ratio: Lambert's closed form x the shadow rays' visible fraction)", "direct_light");
}
