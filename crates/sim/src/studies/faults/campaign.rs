//! The `sim faults` campaign: every fault kind once on its own clone of one fig5_8 state (in
//! parallel), or the `[[faults]]` of a scenario in one run; the table into `faults.md` and
//! `faults.csv`.

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

use super::base::Base;
use super::outcome::FaultOutcome;
use super::runner::{RunOptions, run_faults};
use super::table::{report_csv, report_markdown};
use crate::error::SimError;
use crate::experiments::rig::fw_err;
use crate::scenario::Scenario;
use crate::scenario::faults::FaultSpec;

/// Experiment time of the campaign's injections: the circle of fig5_8 is running
/// (contact ≈ 0.3 s, path from ≈ 1.8 s), s.
pub const CAMPAIGN_FAULT_S: f64 = 2.5;
/// Simulated time after each injection, s.
pub const CAMPAIGN_POST_S: f64 = 1.0;

/// The campaign: every kind once with its default parameters (motor 1, the Fz channel).
#[must_use]
pub fn campaign() -> Vec<FaultSpec> {
    crate::scenario::faults::every_kind_at(CAMPAIGN_FAULT_S)
}

type Slot = std::sync::Mutex<Option<Result<Vec<FaultOutcome>, SimError>>>;

/// Runs every spec on its own clone of `base` (in parallel over the available cores), each
/// recorded into `dir/<kind>/run.mcap`.
///
/// # Errors
/// The first run error.
pub fn run_campaign(
    base: &Base,
    specs: &[FaultSpec],
    dir: &Path,
    opts: &RunOptions,
) -> Result<Vec<FaultOutcome>, SimError> {
    let threads = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    let mut results: Vec<Option<Result<Vec<FaultOutcome>, SimError>>> =
        (0..specs.len()).map(|_| None).collect();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let slots: Vec<Slot> = (0..specs.len())
        .map(|_| std::sync::Mutex::new(None))
        .collect();
    std::thread::scope(|s| {
        for _ in 0..threads.min(specs.len()) {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(spec) = specs.get(i) else { break };
                    let sub = dir.join(spec.injection.name());
                    let r = run_faults(base, &[*spec], &sub, opts);
                    if let Ok(mut g) = slots[i].lock() {
                        *g = Some(r);
                    }
                }
            });
        }
    });
    for (i, m) in slots.into_iter().enumerate() {
        results[i] = m.into_inner().ok().flatten();
    }
    let mut out = Vec::new();
    for r in results.into_iter().flatten() {
        out.extend(r?);
    }
    Ok(out)
}

/// `sim faults`: the campaign on `fig5_8` (or the `[[faults]]` of `scenario`), the table into
/// `dir/faults.md` and `dir/faults.csv`; returns the outcomes.
///
/// # Errors
/// Scenario, run or output errors.
pub fn run_cli(
    scenario: Option<&str>,
    seed: u64,
    dir: &Path,
    monitor_exe: Option<PathBuf>,
) -> Result<(Vec<FaultOutcome>, f64), SimError> {
    let (sc, specs) = match scenario {
        Some(s) => {
            let sc = Scenario::load(s)?;
            let specs = sc.faults.clone();
            if specs.is_empty() {
                return Err(fw_err(format!("scenario {s} has no [[faults]]")));
            }
            (sc, specs)
        }
        None => (Scenario::load("fig5_8")?, campaign()),
    };
    let first = specs.iter().map(|s| s.time_s).fold(f64::INFINITY, f64::min);
    let base = Base::new(&sc, seed, first)?;
    let opts = RunOptions {
        post_s: CAMPAIGN_POST_S,
        monitor_exe,
    };
    let out = if scenario.is_some() {
        run_faults(&base, &specs, dir, &opts)?
    } else {
        run_campaign(&base, &specs, dir, &opts)?
    };
    let werr = |p: &Path, e: std::io::Error| SimError::Output {
        path: p.to_path_buf(),
        message: e.to_string(),
    };
    let md = dir.join("faults.md");
    std::fs::write(&md, report_markdown(&out, sc.controller_dt_s)).map_err(|e| werr(&md, e))?;
    let csv = dir.join("faults.csv");
    std::fs::write(&csv, report_csv(&out, sc.controller_dt_s)).map_err(|e| werr(&csv, e))?;
    Ok((out, sc.controller_dt_s))
}
