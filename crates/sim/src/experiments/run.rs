//! The run loop: every variant of a scenario through its [`super::Experiment`], the metrics of
//! each. What a run writes (metrics JSON, CSV traces, plots, `run.mcap`) is the outputs'
//! (`crate::outputs`: `RunResult::write`, `summary`, `metrics_json`, `run_to_dir`).

use firmware::StateDigest;
use twin::robot::RobotFile;

use super::metrics::Metrics;
use super::observe::{CycleObserver, Digesting};
use super::trace::{Row, Row3};
use crate::error::SimError;
use crate::scenario::{Scenario, Variant};

/// One finished variant.
#[derive(Debug, Clone, PartialEq)]
pub struct VariantResult {
    /// The variant.
    pub variant: Variant,
    /// Its trace (one row per controller cycle).
    pub rows: Vec<Row>,
    /// Its three-axis trace (`firmware_3axis` scenarios; empty otherwise).
    pub axes: Vec<Row3>,
    /// Its metrics.
    pub metrics: Metrics,
    /// The [`StateDigest`] of every cycle's state record, in order (the state-stream hash
    /// `REPRODUCTION.md` lists; `sim replay` recomputes it).
    pub state_digest: StateDigest,
}

/// A finished scenario run. Its outputs (`write`, `summary`, `metrics_json`) are implemented
/// with the outputs (`crate::outputs::run_dir`).
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// The scenario.
    pub scenario: Scenario,
    /// Seed used.
    pub seed: u64,
    /// Results per variant.
    pub variants: Vec<VariantResult>,
}

/// Runs every variant of `sc` with `seed`; `progress(done_fraction)` for a progress bar.
///
/// # Errors
/// Configuration or simulation errors of the variants.
pub fn run(sc: &Scenario, seed: u64, progress: &mut dyn FnMut(f64)) -> Result<RunResult, SimError> {
    run_observed(sc, seed, progress, &mut ())
}

/// [`run`] with an observer that sees every controller cycle (recording, live publishing,
/// pacing: [`CycleObserver`]). A run above its memory budget ([`super::RunBudget`]) is
/// refused before it starts.
///
/// # Errors
/// The budget's error, configuration or simulation errors of the variants.
pub fn run_observed(
    sc: &Scenario,
    seed: u64,
    progress: &mut dyn FnMut(f64),
    obs: &mut dyn CycleObserver,
) -> Result<RunResult, SimError> {
    super::budget::RunBudget::of(sc).check()?;
    let robot = RobotFile::irb6()?;
    let experiment = super::kinds::of(sc.kind);
    let n = sc.variants.len() as f64;
    let mut out = Vec::new();
    for (i, v) in sc.variants.iter().enumerate() {
        let mut p = |f: f64| progress((i as f64 + f) / n);
        let s = seed.wrapping_add(i as u64);
        let mut dobs = Digesting {
            inner: &mut *obs,
            digest: StateDigest::new(),
        };
        dobs.begin_variant(i, v);
        let res = experiment.run_variant(sc, v, &robot, s, &mut p, &mut dobs);
        dobs.end_variant(i, res.as_ref().map(|t| t.rows.len()));
        let state_digest = dobs.digest;
        let traces = res?;
        let metrics = experiment.metrics(sc, &traces);
        out.push(VariantResult {
            variant: v.clone(),
            rows: traces.rows,
            axes: traces.axes,
            metrics,
            state_digest,
        });
        if super::interrupt::requested() {
            break; // the later variants do not start (`super::interrupt`)
        }
    }
    progress(1.0);
    Ok(RunResult {
        scenario: sc.clone(),
        seed,
        variants: out,
    })
}
