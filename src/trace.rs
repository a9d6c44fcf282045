//! Chrome traces (`trace.json`, open in Perfetto or chrome://tracing): one span per run,
//! per stage, per parallel chunk (row, photon chunk) and per bevy system, on the thread
//! that ran it.
//!
//! One global tracing-chrome layer is installed per process; each run redirects it to its
//! own file with `FlushGuard::start_new`, so a sweep gets one trace per run. The file is
//! written through [`slices::TraceFile`], which names each slice by what it is
//! (`photons: standard`, `row 37`), writes the fields as plain arguments and opens the
//! file with the run's metadata (see `trace/slices.rs` for why there and not in the
//! layer).
mod slices;

use crate::experiment::Experiment;
use anyhow::{Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::mpsc::{Receiver, Sender};
use std::time::Duration;
use tracing_subscriber::prelude::*;

/// What a run's trace says about the run: its experiment, scene and plan (every slot's
/// variant and parameters). Perfetto shows the `process_name` metadata event as the
/// title of the process's tracks, and the `run` slice's arguments (click it) hold the
/// rest; the `process_name` event carries them too, for scripts.
#[derive(Clone, Debug, Default)]
pub struct RunInfo {
    pub experiment: String,
    pub scene: String,
    /// `slot: variant(params)`, one per slot, joined with `; `.
    pub plan: String,
    pub seed: u64,
    pub threads: usize,
    pub resolution: (u32, u32),
}

impl RunInfo {
    pub fn of(exp: &Experiment) -> RunInfo {
        let plan: Vec<String> = exp.stages.slots().iter().map(|s| format!("{}: {}{}", s.slot, s.variant, s.params)).collect();
        RunInfo {
            experiment: exp.name().to_string(),
            scene: exp.scene.display().to_string(),
            plan: plan.join("; "),
            seed: exp.seed,
            threads: crate::run::resolve_threads(exp.threads),
            resolution: exp.resolution,
        }
    }

    /// The span every traced event of the run nests in (on the thread that runs it);
    /// its slice is named `run: <experiment>`.
    pub fn span(&self) -> tracing::Span {
        let (w, h) = self.resolution;
        tracing::info_span!(
            "run",
            experiment = %self.experiment,
            scene = %self.scene,
            plan = %self.plan,
            seed = self.seed,
            threads = self.threads,
            resolution = %format_args!("{w}x{h}")
        )
    }

    fn metadata_events(&self) -> Vec<serde_json::Value> {
        let scene = Path::new(&self.scene).file_name().map_or_else(|| self.scene.clone(), |n| n.to_string_lossy().into_owned());
        let (w, h) = self.resolution;
        vec![serde_json::json!({
            "ph": "M", "pid": 1, "name": "process_name",
            "args": {
                "name": format!("photonlab: {} ({scene}, {w}x{h}, {} threads)", self.experiment, self.threads),
                "experiment": self.experiment, "scene": self.scene, "plan": self.plan,
                "seed": self.seed, "threads": self.threads, "resolution": [w, h],
            },
        })]
    }
}

/// Owns the trace writer. Keep it alive until the end of `main`: dropping it flushes.
pub struct Tracer {
    guard: tracing_chrome::FlushGuard,
    /// Told when the current run's trace file is complete and renamed into place.
    pending: Mutex<Option<Receiver<std::io::Result<()>>>>,
}

impl Tracer {
    /// Installs the global subscriber. Returns `None` if one is already installed (e.g.
    /// in tests that run several pipelines).
    pub fn init() -> Option<Tracer> {
        // tracing-chrome's writer thread is woken by every span event. On a machine whose
        // cores all run workers, each wake-up preempted a worker: ~3,200 context switches
        // and ~12 % more stage time for a 500x500 ring render with tracing on, against ~50
        // switches with it off. The writer is therefore made a SCHED_IDLE thread (it
        // inherits the policy of the thread that builds the layer, here a short-lived one,
        // so no thread of ours changes policy): it runs when a core is free, the channel
        // holds the events meanwhile, and `finish_run` waits for it as before.
        let build =
            || tracing_chrome::ChromeLayerBuilder::new().writer(std::io::sink()).include_args(true).trace_style(tracing_chrome::TraceStyle::Threaded).build();
        let (layer, guard) = std::thread::scope(|s| {
            s.spawn(|| {
                idle_scheduling();
                build()
            })
            .join()
        })
        .ok()?;
        let subscriber = tracing_subscriber::registry().with(layer.with_filter(tracing_subscriber::filter::LevelFilter::INFO));
        tracing::subscriber::set_global_default(subscriber).ok()?;
        Some(Tracer { guard, pending: Mutex::new(None) })
    }

    /// Sends everything traced from now on to `path`, which opens with `info` as its
    /// metadata. The trace is written to `path.partial` and renamed to `path` by
    /// [`Tracer::finish_run`], so an interrupted run never leaves a truncated `trace.json`.
    pub fn start_run(&self, path: &Path, info: &RunInfo) -> Result<()> {
        let tmp = partial_path(path);
        let file = std::fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        let (done, rx) = std::sync::mpsc::channel();
        let file = slices::TraceFile::new(std::io::BufWriter::new(file), info.metadata_events());
        self.guard.start_new(Some(Box::new(RenameOnDrop { file, tmp, path: path.to_path_buf(), done })));
        *self.pending.lock().unwrap_or_else(|e| e.into_inner()) = Some(rx);
        Ok(())
    }

    /// Finishes the current run's trace file (later events go nowhere) and waits until
    /// the writer thread has closed it and renamed it into place.
    pub fn finish_run(&self) -> Result<()> {
        self.guard.start_new(Some(Box::new(std::io::sink())));
        self.guard.flush();
        let rx = self.pending.lock().unwrap_or_else(|e| e.into_inner()).take();
        match rx.map(|rx| rx.recv_timeout(Duration::from_secs(60))) {
            None => Ok(()),
            Some(Ok(r)) => r.context("finishing trace.json"),
            Some(Err(_)) => anyhow::bail!("the trace writer did not finish trace.json within 60 s"),
        }
    }
}

/// Puts the calling thread (and the threads it spawns) under SCHED_IDLE: it only runs on
/// a core nothing else wants. Advice: on failure, or off Linux, nothing changes.
fn idle_scheduling() {
    #[cfg(target_os = "linux")]
    {
        let param = libc::sched_param { sched_priority: 0 };
        // SAFETY: sets the calling thread's own policy (pid 0); `param` is a valid struct.
        unsafe {
            libc::sched_setscheduler(0, libc::SCHED_IDLE, &param);
        }
    }
}

fn partial_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(".partial");
    path.with_file_name(name)
}

/// The trace file while it is written: tracing-chrome's writer thread drops it when the
/// trace is complete (after writing the closing `]`), and only then is it renamed.
struct RenameOnDrop {
    file: slices::TraceFile<std::io::BufWriter<std::fs::File>>,
    tmp: PathBuf,
    path: PathBuf,
    done: Sender<std::io::Result<()>>,
}

impl Write for RenameOnDrop {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.file.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

impl Drop for RenameOnDrop {
    fn drop(&mut self) {
        let r = self.file.finish().and_then(|_| std::fs::rename(&self.tmp, &self.path));
        let _ = self.done.send(r);
    }
}
