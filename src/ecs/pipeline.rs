//! Runs the stages of a plan in their fixed order, timing each one and opening one
//! tracing span per stage.
use super::resources::StageErrors;
use super::stage::Stage;
use anyhow::{Result, bail};
use bevy_ecs::prelude::*;
use bevy_ecs::schedule::SingleThreadedExecutor;
use serde::Serialize;
use std::time::Instant;

#[derive(Clone, Debug, Serialize)]
pub struct StageTiming {
    pub stage: &'static str,
    /// The variant(s) that ran in it, e.g. `"final_gather"` or `"knn+median"`.
    pub system: String,
    pub seconds: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct Skipped {
    pub stage: String,
    pub system: String,
    pub reason: String,
}

/// A planned run: one schedule per stage, in [`Stage::ORDER`].
pub struct Pipeline {
    pub world: World,
    stages: Vec<(Stage, Schedule, Vec<String>)>,
    pub skipped: Vec<Skipped>,
}

pub struct PipelineOutput {
    pub timings: Vec<StageTiming>,
}

impl Pipeline {
    pub fn new(world: World) -> Pipeline {
        let stages = Stage::ORDER
            .iter()
            .map(|&s| {
                let mut sched = Schedule::new(StageLabel(s));
                // Systems of a stage run one after another on this thread; parallelism
                // lives inside them (rayon); docs/architecture.md says why.
                sched.set_executor(SingleThreadedExecutor::new());
                (s, sched, Vec::new())
            })
            .collect();
        Pipeline { world, stages, skipped: Vec::new() }
    }

    /// The schedule of `stage`, to add systems to; `system` names the variant for the
    /// report.
    pub fn schedule(&mut self, stage: Stage, system: &str) -> (&mut World, &mut Schedule) {
        let idx = Stage::ORDER.iter().position(|&s| s == stage).unwrap_or(0);
        let entry = &mut self.stages[idx];
        if !entry.2.iter().any(|n| n == system) {
            entry.2.push(system.to_string());
        }
        (&mut self.world, &mut entry.1)
    }

    pub fn skip(&mut self, stage: &str, system: &str, reason: String) {
        self.skipped.push(Skipped { stage: stage.to_string(), system: system.to_string(), reason });
    }

    /// Runs every stage that has systems, in order. Stops at the first stage that reports
    /// an error through [`StageErrors`].
    pub fn run(&mut self) -> Result<PipelineOutput> {
        self.world.init_resource::<StageErrors>();
        let mut timings = Vec::new();
        for (stage, schedule, names) in &mut self.stages {
            if names.is_empty() {
                continue;
            }
            // Shown as `photons: standard` (see trace/slices.rs).
            let span = tracing::info_span!("stage", name = %stage.name(), system = %names.join("+"));
            let _enter = span.enter();
            let t0 = Instant::now();
            schedule.run(&mut self.world);
            timings.push(StageTiming { stage: stage.name(), system: names.join("+"), seconds: t0.elapsed().as_secs_f64() });
            // The peak so far, after each stage: where in the run memory peaks.
            if let Some(m) = crate::metrics::process_memory::read() {
                self.world.resource_mut::<crate::ecs::MemoryUsage>().set(&format!("process_peak_rss_after_{}", stage.name()), m.peak_rss);
            }
            let errors = std::mem::take(&mut self.world.resource_mut::<StageErrors>().0);
            if !errors.is_empty() {
                bail!("stage {} failed: {}", stage.name(), errors.join("; "));
            }
            if super::cancel::requested() {
                return Err(super::Cancelled.into());
            }
        }
        Ok(PipelineOutput { timings })
    }
}

#[derive(bevy_ecs::schedule::ScheduleLabel, Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct StageLabel(Stage);
