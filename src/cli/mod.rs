//! The `photonlab` command line.
pub mod commands;
pub mod sweep_cmds;

use crate::sweep::records::Metric;
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(
    name = "photonlab",
    version,
    about = "Photon-mapping research framework: swappable ECS stages, RON experiments, per-stage traces, error against time.",
    long_about = "Photon-mapping research framework.\n\nWith no command, renders the embedded default experiment (Cornell box with a mirror sphere) into runs/.\nEvery run writes a new directory with image.exr, image.png, experiment.ron, report.json and trace.json (open it in https://ui.perfetto.dev or chrome://tracing)."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    #[command(flatten)]
    pub common: Common,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run an experiment file (RON).
    Run {
        /// The experiment file, e.g. experiments/cornell_mirror.ron.
        experiment: PathBuf,
        #[command(flatten)]
        common: Common,
        /// Sweeps: run only run I (0-based) into the shared directory OUT/NAME (default
        /// NAME: the experiment's name), skipping it if it is finished. For job arrays.
        #[arg(long, value_name = "I")]
        task: Option<usize>,
        /// Sweeps: continue the sweep in DIR, skipping runs whose report.json exists.
        #[arg(long, value_name = "DIR")]
        resume: Option<PathBuf>,
        /// Run the file's base experiment once, as if it had no `sweep` (so `--set` sets
        /// one cell of a sweep file instead of being overridden by every run's own `set`).
        #[arg(long, conflicts_with_all = ["task", "resume"])]
        no_sweep: bool,
        /// Sweeps: the error the error-against-time plot shows (ssim: as 1 - SSIM).
        #[arg(long, value_enum, default_value_t = Metric::Rmse)]
        metric: Metric,
    },
    /// Render one scene file (seed dialect .obj, RON scene, plain OBJ or Mitsuba 3 XML)
    /// with the default stages, overridden by flags.
    Render {
        /// The scene file: `.obj` (the seed dialect or Wavefront OBJ + MTL), `.ron` or
        /// `.xml` (Mitsuba 3; `$name` parameters from -D).
        scene: PathBuf,
        #[command(flatten)]
        common: Common,
    },
    /// List the stages and their variants (what --set and experiment files accept).
    Stages,
    /// Path-trace a reference image (two independent halves give its noise estimate),
    /// cached by a hash of the scene file and the settings (default in refs/cache/).
    Reference {
        /// The scene file.
        scene: PathBuf,
        /// Time budget in seconds instead of --spp (equal-time path tracing).
        #[arg(long, value_name = "S")]
        seconds: Option<f64>,
        /// Render a Mitsuba 3 XML scene with Mitsuba's own path tracer (Python package
        /// `mitsuba`; $PHOTONLAB_PYTHON names the interpreter) instead of photonlab's.
        #[arg(long)]
        mitsuba: bool,
        #[command(flatten)]
        common: Common,
    },
    /// Write a scene (any format photonlab reads) as a Mitsuba 3 XML scene with the same
    /// meaning, its meshes and images in a folder named after OUT beside it
    /// (docs/mitsuba_scenes.md, "Export").
    ExportMitsuba {
        scene: PathBuf,
        out: PathBuf,
        /// Film size (default: the scene's, else 256 x 256).
        #[arg(long, num_args = 2, value_names = ["W", "H"])]
        size: Option<Vec<u32>>,
        /// Sampler's samples per pixel (default: the scene's, else 64).
        #[arg(long, value_name = "N")]
        spp: Option<u32>,
    },
    /// Compare two renders (run directories or EXR files): side-by-side PNG, error map of
    /// A against B, and the metrics.
    Compare {
        a: PathBuf,
        b: PathBuf,
        /// Directory the comparison directory is created in (default runs/).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Name of the comparison directory (refused if it exists).
        #[arg(long)]
        name: Option<String>,
        /// PNG exposure in stops.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        exposure: f32,
    },
    /// (Re)build a sweep's results.csv, table.md, plots and report.html from the finished
    /// runs in DIR (merging runs that several tasks wrote there).
    Report {
        dir: PathBuf,
        /// The error the error-against-time plot shows (ssim: as 1 - SSIM).
        #[arg(long, value_enum, default_value_t = Metric::Rmse)]
        metric: Metric,
    },
    /// Write a Slurm job-array script that runs a sweep, one run per array task, and
    /// print the line that submits it with a job that merges the runs. Runs already
    /// finished in OUT/NAME are left out of the submit line (re-run this after a failure).
    Slurm {
        /// The sweep experiment file.
        experiment: PathBuf,
        /// Where to write the script (default OUT/NAME.sbatch).
        #[arg(long, value_name = "FILE")]
        script: Option<PathBuf>,
        /// CPUs every task asks for, in one array. Default: one array per thread count
        /// among the runs, each task asking for its run's `threads` (a 1-thread run does not
        /// hold a core it leaves idle, and a 2-thread run gets its two), and runs with
        /// `threads: 0` ("every core": the cores Slurm lets the task use) asking for the
        /// site's default.
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
        cpus_per_task: Option<u32>,
        #[command(flatten)]
        common: Common,
    },
}

/// Flags shared by `run` and `render`.
#[derive(Args, Debug, Clone, Default)]
pub struct Common {
    /// Directory the run directory is created in (default: runs/).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Name of the run directory (refused if it exists).
    #[arg(long)]
    pub name: Option<String>,
    /// Worker threads (0 = every core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Random seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Image size in pixels.
    #[arg(long, num_args = 2, value_names = ["W", "H"])]
    pub size: Option<Vec<u32>>,
    /// Override an experiment field: PATH=VALUE (e.g. shade=direct, shade.spp=256,
    /// resolution=(64,64)). Repeatable. See `photonlab stages` for the stage paths.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<String>,
    /// Reference image (EXR) to measure the error against.
    #[arg(long, value_name = "FILE.exr")]
    pub reference: Option<PathBuf>,
    /// Shorthand for --set shade=V.
    #[arg(long, value_name = "V")]
    pub shade: Option<String>,
    /// Shorthand for --set shade.spp=N.
    #[arg(long, value_name = "N")]
    pub spp: Option<u32>,
    /// Do not write trace.json.
    #[arg(long)]
    pub no_trace: bool,
    /// A Mitsuba XML scene's parameter: `$NAME` in the file takes VALUE. Repeatable.
    #[arg(short = 'D', value_name = "NAME=VALUE")]
    pub define: Vec<String>,
    /// No progress bars or summary table.
    #[arg(long, short)]
    pub quiet: bool,
    /// Every warning is an error (a file's skipped lines, a scene without a light source,
    /// a --set that a sweep replaces, ...), raised before any output directory is made.
    #[arg(long)]
    pub strict: bool,
}

impl Common {
    /// The flags given, by name (those a command that takes none would silently ignore).
    pub fn given(&self) -> Vec<&'static str> {
        let flags = [
            ("--out", self.out.is_some()),
            ("--name", self.name.is_some()),
            ("--threads", self.threads.is_some()),
            ("--seed", self.seed.is_some()),
            ("--size", self.size.is_some()),
            ("--set", !self.set.is_empty()),
            ("--reference", self.reference.is_some()),
            ("--shade", self.shade.is_some()),
            ("--spp", self.spp.is_some()),
            ("--no-trace", self.no_trace),
            ("--strict", self.strict),
            ("-D", !self.define.is_empty()),
        ];
        flags.into_iter().filter(|f| f.1).map(|f| f.0).collect()
    }
}
