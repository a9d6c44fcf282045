//! Experiments that answer research questions: sweeps of an experiment over variants and
//! parameter ranges, run one after another in one process (or one run per batch task),
//! summarised as `results.csv`, `table.md`, error-against-time and stage-time plots and
//! a static `report.html`; path-traced references with their own noise estimate; and
//! side-by-side comparisons of two renders. See docs/experiments.md.
pub mod compare;
pub mod csv;
pub mod html;
pub mod origin;
pub mod overridden;
pub mod plan;
pub mod plots;
pub mod range;
pub mod records;
pub mod reference;
pub mod report;
pub mod runner;
pub mod slurm;
pub mod table;

pub use plan::{PlannedRun, expand};
pub use report::build_report;
pub use runner::{PreparedSweep, SweepOptions, SweepOutcome, prepare_sweep, run_sweep};
