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
//! with a unit struct implementing [`Experiment`], one arm in [`of`].

use twin::environment::Surface;
use twin::robot::RobotFile;

use crate::error::SimError;
use crate::scenario::{Kind, Scenario, Variant};

pub mod chapter4_model;
pub mod firmware_1dof;
pub mod firmware_3axis;
pub mod metrics;
mod observe;
pub mod rig;
mod run;
pub mod trace;

pub use observe::{CycleObserver, Tee, between_cycles};
pub use run::{RunResult, VariantResult, run, run_observed};

use metrics::Metrics;
use trace::{Row, Row3};

/// What one variant of an experiment produced: one row per controller cycle in the thesis's
/// 1-DOF form (for the common metrics and plots) and, for the three-axis experiment, the
/// per-axis rows (empty otherwise).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Traces {
    /// The 1-DOF trace.
    pub rows: Vec<Row>,
    /// The three-axis trace (`firmware_3axis`; empty otherwise).
    pub axes: Vec<Row3>,
}

/// One experiment family: how a variant runs, and what the outputs need to know about it.
/// Implemented once per [`Kind`]; [`of`] picks it.
pub trait Experiment: Sync {
    /// The scenario kind it runs.
    fn kind(&self) -> Kind;

    /// Runs one variant of `sc` with the noise seed `seed`; `progress(done_fraction)` every
    /// ~1 % of the run, `obs` sees every experiment cycle.
    ///
    /// # Errors
    /// Configuration errors, plant errors, or a firmware fault.
    fn run_variant(
        &self,
        sc: &Scenario,
        v: &Variant,
        robot: &RobotFile,
        seed: u64,
        progress: &mut dyn FnMut(f64),
        obs: &mut dyn CycleObserver,
    ) -> Result<Traces, SimError>;

    /// The metrics of a finished variant (default: the common metrics of the 1-DOF trace).
    fn metrics(&self, sc: &Scenario, traces: &Traces) -> Metrics {
        let _ = sc;
        metrics::compute(&traces.rows)
    }

    /// The arm's joint angles at the start of the experiment, rad; `None` when there is no
    /// arm (the chapter-4 model: no joints, so no 3-D channels in `run.mcap`).
    fn start_pose_rad(&self) -> Option<[f64; 5]>;

    /// The table as the experiment places it for the start pose's tool point
    /// `start_tool_mm` (base frame, mm); `None` without a table in base coordinates.
    fn table(&self, sc: &Scenario, start_tool_mm: [f64; 3]) -> Option<Surface>;

    /// What the run summary says after `xE + Fr/kE` (where `f` converges).
    fn expected_f_note(&self) -> &'static str;
}

/// The experiment of a scenario kind (the one dispatch over [`Kind`]).
#[must_use]
pub fn of(kind: Kind) -> &'static dyn Experiment {
    match kind {
        Kind::Chapter4 => &chapter4_model::Chapter4Model,
        Kind::Firmware1dof => &firmware_1dof::Firmware1Dof,
        Kind::Firmware3axis => &firmware_3axis::Firmware3Axis,
    }
}

/// The table of `sc` as (point, unit normal) in base coordinates, mm, for the start pose of
/// `robot` (the 3-D scene's table); `None` for an experiment without an arm.
#[must_use]
pub fn table_pose(sc: &Scenario, robot: &kinematics::Irb6) -> Option<([f64; 3], [f64; 3])> {
    let e = of(sc.kind);
    let h = robot.fk(&e.start_pose_rad()?).ok()?.position_mm;
    e.table(sc, h).map(|s| (s.point_mm, s.normal))
}
