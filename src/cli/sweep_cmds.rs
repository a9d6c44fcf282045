//! The research commands: sweeps (`run` of a file with a `sweep`, `--task`, `--resume`),
//! `report`, `slurm`, `reference` and `compare`.
use super::Common;
use super::commands::{apply_common, command_line_overrides};
use crate::experiment::Experiment;
use crate::run::create_run_dir;
use crate::sweep::origin::scene_error;
use crate::sweep::overridden::replaced_overrides;
use crate::sweep::records::Metric;
use crate::sweep::reference::{Budget, make_reference};
use crate::sweep::report::build_report_by;
use crate::sweep::runner::{check_same_run, plan_runs};
use crate::sweep::{SweepOptions, prepare_sweep};
use crate::trace::Tracer;
use crate::warnings::Warnings;
use anyhow::{Context, Result, bail};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

fn root_of(common: &Common) -> PathBuf {
    common.out.clone().unwrap_or_else(|| PathBuf::from("runs"))
}

/// `photonlab run SWEEP.ron [--task I | --resume DIR]`.
pub fn run_sweep(exp: &Experiment, file: &Path, common: &Common, task: Option<usize>, resume: Option<&Path>, metric: Metric) -> Result<()> {
    if task.is_some() && resume.is_some() {
        bail!("--task and --resume do not go together (a task always skips a finished run)");
    }
    if let Some(d) = resume.filter(|d| !d.is_dir()) {
        bail!("--resume {}: no such sweep directory", d.display());
    }
    if let (Some(_), Some(n)) = (task, &common.name) {
        crate::run::check_run_name(n)?;
    }
    let opts = SweepOptions {
        task,
        resume: resume.is_some(),
        progress: !common.quiet && std::io::stderr().is_terminal(),
        verbose: !common.quiet,
        command_line: command_line_overrides(common),
        warnings: Warnings::new(common.strict, true),
    };
    // Every scene is loaded, and every warning found (under --strict: refused), before
    // the sweep's directory is made.
    let prepared = prepare_sweep(exp, file, &opts)?;
    let root_existed = root_of(common).exists();
    let dir = match (resume, task) {
        (Some(d), _) => d.to_path_buf(),
        (None, Some(_)) => {
            // Every task of a job array must agree on the directory: no time stamp.
            let d = root_of(common).join(common.name.as_deref().unwrap_or(exp.name()));
            std::fs::create_dir_all(&d).with_context(|| format!("creating the shared sweep directory {}", d.display()))?;
            d
        }
        (None, None) => create_run_dir(&root_of(common), common.name.as_deref(), exp.name())?,
    };
    let tracer = if exp.output.trace { Tracer::init() } else { None };
    let out = match prepared.run(&dir, tracer.as_ref()) {
        Ok(out) => out,
        Err(e) => {
            // A sweep refused before any run finished leaves no directory of its own behind.
            if resume.is_none() && task.is_none() && !holds_a_finished_run(&dir) {
                let _ = std::fs::remove_dir_all(&dir);
                if !root_existed {
                    let _ = std::fs::remove_dir(root_of(common)); // only if empty
                }
            }
            return Err(e);
        }
    };
    if task.is_some() {
        println!("task done in {}; when every task has finished: photonlab report {}", dir.display(), dir.display());
    } else {
        let s = build_report_by(&dir, metric)?;
        if !common.quiet {
            println!("{} runs finished, {} skipped (already done), {} failed", out.finished.len(), out.skipped.len(), out.failed.len());
        }
        if !s.missing.is_empty() {
            println!("not finished: {}", s.missing.join(", "));
        }
        println!("wrote {} (open {})", dir.display(), dir.join("report.html").display());
    }
    if !out.failed.is_empty() {
        bail!("{} run(s) failed: {}", out.failed.len(), out.failed.iter().map(|(n, e)| format!("{n}: {e}")).collect::<Vec<_>>().join("; "));
    }
    Ok(())
}

/// True when some run directory in `dir` has its `report.json`.
fn holds_a_finished_run(dir: &Path) -> bool {
    std::fs::read_dir(dir).map(|d| d.flatten().any(|e| e.path().join("report.json").is_file())).unwrap_or(true)
}

/// `photonlab report DIR`.
pub fn report(dir: &Path, metric: Metric) -> Result<()> {
    let s = build_report_by(dir, metric)?;
    println!("{} finished run(s) in {}", s.runs, dir.display());
    if !s.missing.is_empty() {
        println!("not finished ({}): {}", s.missing.len(), s.missing.join(", "));
        // Run names start with their index, which is the run's array index.
        let indices: Vec<usize> = s.missing.iter().filter_map(|n| n.split('-').next()?.parse().ok()).collect();
        println!("their array indices: {} (photonlab slurm with the same arguments submits only these)", crate::sweep::slurm::index_list(&indices));
    }
    for f in &s.files {
        println!("wrote {}", f.display());
    }
    Ok(())
}

/// The flags of `common` as command-line words (forwarded to every task).
fn forwarded_flags(c: &Common) -> Vec<String> {
    let mut a = Vec::new();
    if let Some(v) = &c.shade {
        a.extend(["--shade".into(), v.clone()]);
    }
    for s in &c.set {
        a.extend(["--set".into(), s.clone()]);
    }
    if let Some(n) = c.spp {
        a.extend(["--spp".into(), n.to_string()]);
    }
    if let Some(t) = c.threads {
        a.extend(["--threads".into(), t.to_string()]);
    }
    if let Some(s) = c.seed {
        a.extend(["--seed".into(), s.to_string()]);
    }
    if let Some(sz) = &c.size {
        a.push("--size".into());
        a.extend(sz.iter().map(|v| v.to_string()));
    }
    if let Some(r) = &c.reference {
        a.extend(["--reference".into(), absolute(r).display().to_string()]);
    }
    if c.no_trace {
        a.push("--no-trace".into());
    }
    if c.strict {
        a.push("--strict".into());
    }
    a
}

fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}

/// `photonlab slurm SWEEP.ron`.
pub fn slurm(file: &Path, script: Option<&Path>, cpus_per_task: Option<u32>, common: &Common) -> Result<()> {
    let mut exp = Experiment::load(file)?;
    apply_common(&mut exp, common)?;
    let runs = plan_runs(&exp, file)?;
    let command_line = command_line_overrides(common);
    let mut warnings = Warnings::new(common.strict, true);
    for r in replaced_overrides(&command_line, &runs) {
        warnings.push(r.summary(runs.len()));
    }
    // Every scene is read here, once: a path that is not a scene fails now, not in each
    // task after the queue.
    let mut seen = std::collections::HashSet::new();
    for (run, e) in runs.iter().filter(|(_, e)| seen.insert(e.scene.clone())) {
        let desc = crate::scene::load_scene(&e.scene).map_err(|err| scene_error(err, &e.scene, file, &run.set, &command_line))?;
        warnings.extend(desc.warnings);
    }
    warnings.checkpoint()?;
    let out = absolute(&root_of(common));
    let name = common.name.clone().unwrap_or_else(|| exp.name().to_string());
    crate::run::check_run_name(&name)?;
    let dir = out.join(&name);
    // A run finished in the sweep directory (an earlier submission) is left out, if it
    // ran these settings.
    let mut todo: Vec<(usize, usize)> = Vec::new();
    for (r, e) in &runs {
        let d = dir.join(&r.name);
        if d.join("report.json").is_file() {
            check_same_run(&d, r)?;
        } else {
            todo.push((r.index, e.threads));
        }
    }
    let groups = crate::sweep::slurm::array_groups(&todo, cpus_per_task.map(|c| c as usize));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let script_path = script.map_or_else(|| out.join(format!("{name}.sbatch")), absolute);
    let exe = std::env::current_exe().context("finding the photonlab binary")?;
    let cwd = std::env::current_dir().context("the working directory")?;
    let experiment = absolute(file);
    let extra = forwarded_flags(common);
    let job = crate::sweep::slurm::SlurmJob {
        exe: &exe,
        workdir: &cwd,
        experiment: &experiment,
        out: &out,
        name: &name,
        runs: runs.len(),
        groups: &groups,
        extra_args: &extra,
        script_path: &script_path,
    };
    crate::film::io::write_atomically(&script_path, |p| Ok(std::fs::write(p, crate::sweep::slurm::script(&job))?))?;
    println!("wrote {} ({} tasks into {})", script_path.display(), runs.len(), dir.display());
    if todo.len() < runs.len() {
        println!("{} of {} runs are finished in {}: the submit line covers the {} others", runs.len() - todo.len(), runs.len(), dir.display(), todo.len());
    }
    match crate::sweep::slurm::submit_line(&job) {
        Some(line) => println!("submit: {line}"),
        None => println!("every run is finished; merge them with: {} report {}", exe.display(), dir.display()),
    }
    Ok(())
}

/// `photonlab reference SCENE --spp N | --seconds S`.
pub fn reference(mut exp: Experiment, seconds: Option<f64>, mitsuba: bool, common: &Common) -> Result<()> {
    exp.set("shade=path")?;
    exp.output.trace = false;
    apply_common(&mut exp, common)?;
    super::commands::apply_scene_hints(&mut exp, common)?;
    if mitsuba {
        let spp = match (seconds, common.spp) {
            (None, Some(n)) => n,
            _ => bail!("photonlab reference --mitsuba needs --spp N (and no --seconds)"),
        };
        let out = common.out.clone().unwrap_or_else(|| PathBuf::from("refs/cache"));
        let r = crate::sweep::reference::mitsuba::make_mitsuba_reference(&exp, spp, &out, common.name.as_deref())?;
        let m = &r.meta;
        println!(
            "{} {} ({} spp, {}, est. RMSE {:.5}, relMSE {:.6})",
            if r.cached { "cached:" } else { "wrote" },
            r.path.display(),
            m.spp,
            m.integrator,
            m.est_ref_rmse,
            m.est_ref_relmse
        );
        return Ok(());
    }
    let budget = match (seconds, common.spp) {
        (Some(_), Some(_)) => bail!("give --spp N or --seconds S, not both"),
        (Some(s), None) => Budget::Seconds(s),
        (None, Some(n)) => Budget::Spp(n),
        (None, None) => bail!("photonlab reference needs a budget: --spp N (total samples per pixel) or --seconds S"),
    };
    // The scene's warnings (under --strict: refused) before hours of path tracing.
    let (scene, _) = crate::run::load_scene(&exp)?;
    let mut warnings = Warnings::new(common.strict, true);
    warnings.extend(scene.warnings.iter().cloned());
    warnings.checkpoint()?;
    drop(scene);
    let out = common.out.clone().unwrap_or_else(|| PathBuf::from("refs/cache"));
    let r = make_reference(&exp, budget, &out, common.name.as_deref())?;
    let m = &r.meta;
    if r.cached {
        println!("cached: {} ({} spp, est. RMSE {:.5})", r.path.display(), m.spp, m.est_ref_rmse);
    } else {
        println!("wrote {} ({} spp in {:.1} s, est. RMSE {:.5}, relMSE {:.6})", r.path.display(), m.spp, m.seconds, m.est_ref_rmse, m.est_ref_relmse);
    }
    Ok(())
}

/// `photonlab compare A B`.
pub fn compare(a: &Path, b: &Path, out: Option<&Path>, name: Option<&str>, exposure: f32) -> Result<()> {
    let stem = |p: &Path| crate::sweep::plan::sanitise(&p.file_stem().map_or("x".into(), |s| s.to_string_lossy().into_owned()));
    let label = format!("compare-{}-vs-{}", stem(a), stem(b));
    let dir = create_run_dir(out.unwrap_or(Path::new("runs")), name, &label)?;
    let c = match crate::sweep::compare::compare_images(a, b, &dir, exposure) {
        Ok(c) => c,
        Err(e) => {
            std::fs::remove_dir_all(&dir).ok();
            return Err(e);
        }
    };
    let m = c.metrics;
    println!("{} against {}:", c.a, c.b);
    println!(
        "  RMSE {:.6}  relMSE {:.6}  mean abs % (r, g, b) {:.3} {:.3} {:.3}  mean bias % {:+.3} {:+.3} {:+.3}",
        m.rmse, m.relmse, m.mean_abs_pct[0], m.mean_abs_pct[1], m.mean_abs_pct[2], m.mean_bias_pct[0], m.mean_bias_pct[1], m.mean_bias_pct[2]
    );
    println!("  FLIP {:.6}  SSIM {}", c.flip, c.ssim.map_or("- (image under 11x11)".to_string(), |s| format!("{s:.6}")));
    println!("wrote {} (side_by_side.png: A | B | error map | FLIP map)", dir.display());
    Ok(())
}
