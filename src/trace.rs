//! Chrome traces (`trace.json`, open in Perfetto or chrome://tracing): one span per stage,
//! per parallel chunk (row) and per bevy system, on the thread that ran it.
//!
//! One global tracing-chrome layer is installed per process; each run redirects it to its
//! own file with `FlushGuard::start_new`, so a sweep gets one trace per run.
use anyhow::{Context, Result};
use std::path::Path;
use tracing_subscriber::prelude::*;

/// Owns the trace writer. Keep it alive until the end of `main`: dropping it flushes.
pub struct Tracer {
    guard: tracing_chrome::FlushGuard,
}

impl Tracer {
    /// Installs the global subscriber. Returns `None` if one is already installed (e.g.
    /// in tests that run several pipelines).
    pub fn init() -> Option<Tracer> {
        let (layer, guard) =
            tracing_chrome::ChromeLayerBuilder::new().writer(std::io::sink()).include_args(true).trace_style(tracing_chrome::TraceStyle::Threaded).build();
        let subscriber = tracing_subscriber::registry().with(layer.with_filter(tracing_subscriber::filter::LevelFilter::INFO));
        tracing::subscriber::set_global_default(subscriber).ok()?;
        Some(Tracer { guard })
    }

    /// Sends everything traced from now on to `path`.
    pub fn start_run(&self, path: &Path) -> Result<()> {
        let file = std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
        self.guard.start_new(Some(Box::new(file)));
        Ok(())
    }

    /// Finishes the current run's trace file (later events go nowhere).
    pub fn finish_run(&self) {
        self.guard.start_new(Some(Box::new(std::io::sink())));
        self.guard.flush();
    }
}
