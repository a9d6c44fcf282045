//! The ECS side of a run: components, resources, the stages and the pipeline that runs
//! them in order.
//!
//! One run = one `World`. Stages run one after another, each its own `Schedule` on the
//! single-threaded executor; heavy stages parallelise inside themselves with rayon over
//! the component columns. Why stages are schedules: docs/architecture.md.
pub mod builtin;
pub mod cancel;
pub mod components;
pub mod pipeline;
pub mod resources;
pub mod rows;
pub mod stage;

pub use cancel::{Cancel, Cancelled};
pub use components::*;
pub use pipeline::{Pipeline, PipelineOutput};
pub use resources::*;
pub use rows::{RayCounters, is_row_major, par_row_iter, par_rows, progress_bar};
pub use stage::{Capabilities, ChosenSlot, MapReads, Off, PlanContext, Stage, StageSystem, Suite, SuiteBudget};
