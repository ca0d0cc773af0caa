//! The experiments: what a scenario of each [`Kind`] runs, the run loop over its variants
//! ([`run`], [`run_observed`] → [`RunResult`]), the per-cycle hook ([`CycleObserver`]), and
//! what a run measures (the [`trace`] rows of every cycle, the [`metrics`] of every variant).
//!
//! # One experiment per kind, chosen in one place
//! Each kind of scenario is one implementation of [`Experiment`]; [`of`] is the only `match`
//! over [`Kind`] outside the scenario parser. The run loop, the recorder (3-D channels), the 3-D
//! scene (table pose) and the run summary ask the experiment, never the kind.
//!
//! | kind | experiment | module |
//! |---|---|---|
//! | `chapter4` | [`chapter4_model::Chapter4Model`]: `mrac::AxisController` through the (4.1)–(4.4) chain, ideal joint or joint model (Figs. 4.4–4.10) | [`chapter4_model`] |
//! | `firmware_1dof` | [`firmware_1dof::Firmware1Dof`]: the real firmware in `ForceZ1Dof` against the twin (§5.1, Figs. 5.2–5.4) | [`firmware_1dof`] |
//! | `firmware_3axis` | [`firmware_3axis::Firmware3Axis`]: the real firmware in `Force3Axis`, or the `PidForce` baseline (`law = "pid"`), against the twin with a tilted, frictional table (§5.2, Figs. 5.5–5.10) | [`firmware_3axis`] |
//!
//! The firmware experiments share their set-up ([`rig::start`]: twin, table, firmware preset,
//! start-up, the set-up move), as do the fault campaign and the soak.
//!
//! A new experiment: a `Kind` variant (and its tables in the scenario parser), a module here
//! with a unit struct implementing [`Experiment`], one arm in [`of`] (`kinds.rs`).
//!
//! [`Kind`]: crate::scenario::Kind

mod budget;
pub mod buslog;
pub mod chapter4_model;
mod experiment;
pub mod external_law;
pub mod firmware_1dof;
pub mod firmware_3axis;
pub mod interrupt;
mod kinds;
pub mod metrics;
mod observe;
pub mod rig;
mod run;
pub mod stepping;
pub mod stepping3;
pub mod trace;

pub use budget::{MAX_RUN_BYTES, RunBudget};
pub use experiment::{Experiment, Traces};
pub use kinds::{of, table_pose};
pub use observe::{CycleObserver, Tee, between_cycles, wall_clock_ns};
pub use run::{RunResult, VariantResult, run, run_observed};
