//! Your controller in the loop: a `firmware_1dof` (§5.1) scenario with the force law outside
//! the firmware. The firmware runs `Command::External` on the 1-DOF axis (sensing, the joint-3
//! output (4.1)–(4.2), limits and the whole supervisor as in `ForceZ1Dof`); the law gives `XC`.
//!
//! Two ways in:
//! - **a law called inside each cycle** ([`super::external_law::SimLaw`], through
//!   [`super::firmware_1dof::run_variant_with`] and [`run_with_law`]): the loop is exactly the
//!   built-in mode's loop with another law, and the run gives the same [`RunResult`] (traces,
//!   metrics) as `sim run`;
//! - **a stepping API** ([`Stepper::reset`] / [`Stepper::step`]): the caller gives `XC` for
//!   the next cycle and gets the cycle's [`Observation`] back (a learning agent's view: the
//!   setpoint acts one cycle after the observation it was computed from).
//!
//! The axis is the thesis's `X` (downwards from the home height), the force the pressing force
//! (`−F_z`, positive pressing), as in `ForceZ1Dof`.

use firmware::{FaultKind, Mode, StateRecord};
use twin::robot::RobotFile;

use super::chapter4_model::axis_config;
use super::external_law::{LawFault, LawObservation, LawRun, external_command, reference_force_at};
use super::firmware_1dof::{RIG, row, run_variant_with};
use super::metrics::Metrics;
use super::observe::CycleObserver;
use super::rig::{self, Rig, fw_err};
use super::run::{RunResult, VariantResult};
use super::trace::Row;
use crate::error::SimError;
use crate::scenario::{Kind, Scenario};

fn check_kind(sc: &Scenario) -> Result<(), SimError> {
    if sc.kind == Kind::Firmware1dof {
        Ok(())
    } else {
        Err(SimError::Config {
            component: "controller",
            message: format!(
                "scenario `{}` is of kind {:?}: an external law runs on `firmware_1dof` scenarios",
                sc.name, sc.kind
            ),
        })
    }
}

/// What [`run_with_law`] gives: the run as `sim run` gives it (rows, metrics), and per variant
/// the fault that ended it early (its rows end with the fault's cycle), if one did.
#[derive(Debug, Clone)]
pub struct LawRunResult {
    /// The run (traces, metrics: ready for the same outputs as `sim run`).
    pub result: RunResult,
    /// Per variant, the supervisor's fault that ended it, or `None` if it ran to the end.
    pub faults: Vec<Option<LawFault>>,
}

/// Runs every variant of a `firmware_1dof` scenario with `law` in place of the firmware's own
/// law (the external mode accepting steps up to `max_step_mm` per cycle); the result is what
/// `sim run` gives (rows, metrics), ready for the same outputs. `law` gets the variant's index
/// first. A setpoint the firmware rejects (non-finite, a step above `max_step_mm`, out of the
/// workspace or joint range) ends that variant with the supervisor's fault, recorded in
/// [`LawRunResult::faults`]; the other variants still run.
///
/// # Errors
/// A scenario of another kind, configuration errors, plant errors.
pub fn run_with_law(
    sc: &Scenario,
    seed: u64,
    max_step_mm: f64,
    obs: &mut dyn CycleObserver,
    law: &mut dyn FnMut(usize, &LawObservation) -> [f64; 3],
) -> Result<LawRunResult, SimError> {
    check_kind(sc)?;
    super::budget::RunBudget::of(sc).check()?;
    let robot = RobotFile::irb6()?;
    let experiment = super::kinds::of(sc.kind);
    let mut out = Vec::new();
    let mut faults = Vec::new();
    for (i, v) in sc.variants.iter().enumerate() {
        let s = seed.wrapping_add(i as u64);
        let mut dobs = super::observe::Digesting {
            inner: &mut *obs,
            digest: firmware::StateDigest::new(),
        };
        dobs.begin_variant(i, v);
        let mut per_variant = |o: &LawObservation| law(i, o);
        let mut lr = LawRun {
            law: &mut per_variant,
            max_step_mm,
            fault: None,
        };
        let res = run_variant_with(sc, v, &robot, s, &mut |_| {}, &mut dobs, Some(&mut lr));
        dobs.end_variant(i, res.as_ref().map(Vec::len));
        let state_digest = dobs.digest;
        let rows = res?;
        faults.push(lr.fault);
        let traces = super::Traces {
            rows,
            axes: Vec::new(),
        };
        let metrics: Metrics = experiment.metrics(sc, &traces);
        out.push(VariantResult {
            variant: v.clone(),
            rows: traces.rows,
            axes: traces.axes,
            metrics,
            state_digest,
        });
    }
    Ok(LawRunResult {
        result: RunResult {
            scenario: sc.clone(),
            seed,
            variants: out,
        },
        faults,
    })
}

/// One cycle as the stepping API reports it (axis `X` downwards, force pressing positive).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Experiment time at the start of the cycle, s.
    pub t_s: f64,
    /// The firmware's Butterworth-filtered pressing force `−F_z`, N.
    pub force_filtered_n: f64,
    /// The tared, unfiltered pressing force `−F_z` (JR3 through the A/D), N.
    pub force_raw_n: f64,
    /// The scenario's reference force at this time, N.
    pub reference_force_n: f64,
    /// The last accepted `XC` on the axis, mm.
    pub xc_mm: f64,
    /// The tool point read back by the firmware on the axis (`X`), mm.
    pub tool_mm: f64,
    /// Its rate over the last cycle, mm/s.
    pub tool_velocity_mm_s: f64,
    /// Whether the filtered force is above the variant's contact threshold.
    pub in_contact: bool,
    /// The DAC outputs of the five ISREG-2 channels after the cycle, V.
    pub dac_v: [f64; 5],
    /// The fault that stopped the robot in this cycle (the episode is over), with its value.
    pub fault: Option<(FaultKind, f64)>,
}

/// A result of [`Stepper::step`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    /// The cycle's observation.
    pub observation: Observation,
    /// The supervisor faulted (its fault is in the observation).
    pub terminated: bool,
    /// The scenario's duration is reached.
    pub truncated: bool,
}

/// A `firmware_1dof` scenario stepped one cycle at a time with external setpoints.
#[derive(Debug, Clone)]
pub struct Stepper {
    sc: Scenario,
    rig: Rig,
    /// The next experiment cycle.
    n: usize,
    n_cycles: usize,
    z_home_mm: f64,
    contact_on_n: f64,
    prev_tool_mm: f64,
    last: Observation,
    done: bool,
    rows: Vec<Row>,
    prev_row: Option<(f64, f64, f64)>,
}

impl Stepper {
    /// A fresh episode of variant `variant` of `sc` with noise seed `seed`: the twin and the
    /// firmware started, the external mode commanded (`max_step_mm` per cycle), and the
    /// observation of the first cycle (run with no setpoint: `XC` held at the start point).
    ///
    /// # Errors
    /// A scenario of another kind, a missing variant, configuration or start-up errors.
    pub fn reset(
        sc: &Scenario,
        variant: usize,
        seed: u64,
        max_step_mm: f64,
    ) -> Result<(Self, Observation), SimError> {
        check_kind(sc)?;
        let v = sc.variants.get(variant).ok_or_else(|| SimError::Config {
            component: "controller",
            message: format!(
                "variant {variant} does not exist (scenario `{}` has {})",
                sc.name,
                sc.variants.len()
            ),
        })?;
        let contact_on_n = axis_config(sc, v)?.contact.on_threshold_n();
        let robot = RobotFile::irb6()?;
        let (mut rig, _) = rig::start(sc, &robot, seed, &RIG, |_| {})?;
        rig.fw
            .command(external_command(max_step_mm))
            .map_err(fw_err)?;
        let z_home_mm = rig.start_tool_mm[2];
        let n_cycles = (sc.duration_s / sc.controller_dt_s).round() as usize;
        let mut s = Self {
            sc: sc.clone(),
            rig,
            n: 0,
            n_cycles,
            z_home_mm,
            contact_on_n,
            prev_tool_mm: 0.0,
            last: empty(),
            done: false,
            rows: Vec::with_capacity(n_cycles),
            prev_row: None,
        };
        let first = s.advance(None)?;
        s.prev_tool_mm = first.observation.tool_mm;
        Ok((s, first.observation))
    }

    /// One cycle with the setpoint `xc_mm` (the axis `X`) for it.
    ///
    /// # Errors
    /// A step after the episode ended (terminated or truncated: reset first), plant errors.
    pub fn step(&mut self, xc_mm: f64) -> Result<StepOutcome, SimError> {
        self.advance(Some(xc_mm))
    }

    /// The last observation.
    #[must_use]
    pub const fn observation(&self) -> &Observation {
        &self.last
    }

    /// The trace rows of the cycles so far (the `sim run` trace of a `firmware_1dof` run).
    #[must_use]
    pub fn rows(&self) -> &[Row] {
        &self.rows
    }

    /// The number of cycles of an episode (the scenario's duration).
    #[must_use]
    pub const fn episode_cycles(&self) -> usize {
        self.n_cycles
    }

    fn advance(&mut self, xc_mm: Option<f64>) -> Result<StepOutcome, SimError> {
        if self.done {
            return Err(SimError::Config {
                component: "controller",
                message: "the episode is over (terminated or truncated): reset first".into(),
            });
        }
        if let Some(x) = xc_mm {
            self.rig
                .fw
                .set_external_setpoint([0.0, 0.0, x])
                .map_err(fw_err)?;
        }
        let t = self.n as f64 * self.sc.controller_dt_s;
        let rec = self.rig.cycle(self.n)?;
        self.n += 1;
        let obs = self.observe(t, &rec);
        let st = self.rig.twin.state();
        self.rows.push(row(
            t,
            &rec,
            &st,
            self.z_home_mm,
            self.sc.controller_dt_s,
            &mut self.prev_row,
        ));
        let terminated = obs.fault.is_some();
        let truncated = !terminated && self.n >= self.n_cycles;
        self.done = terminated || truncated;
        self.prev_tool_mm = obs.tool_mm;
        self.last = obs;
        Ok(StepOutcome {
            observation: obs,
            terminated,
            truncated,
        })
    }

    fn observe(&self, t: f64, rec: &StateRecord) -> Observation {
        let st = self.rig.twin.state();
        let fault = if rec.mode == Mode::Fault.code() {
            self.rig.fw.fault_log().last().map(|e| (e.kind, e.value))
        } else {
            None
        };
        let tool_mm = self.z_home_mm - rec.x_mm[2];
        let f = -rec.force_filtered_n[2];
        Observation {
            t_s: t,
            force_filtered_n: f,
            force_raw_n: -rec.force_n[2],
            reference_force_n: reference_force_at(&self.sc, t),
            xc_mm: rec.xc_mm[2],
            tool_mm,
            tool_velocity_mm_s: if self.n > 1 {
                (tool_mm - self.prev_tool_mm) / self.sc.controller_dt_s
            } else {
                0.0
            },
            in_contact: f >= self.contact_on_n,
            dac_v: st.dac_v,
            fault,
        }
    }
}

const fn empty() -> Observation {
    Observation {
        t_s: 0.0,
        force_filtered_n: 0.0,
        force_raw_n: 0.0,
        reference_force_n: 0.0,
        xc_mm: 0.0,
        tool_mm: 0.0,
        tool_velocity_mm_s: 0.0,
        in_contact: false,
        dac_v: [0.0; 5],
        fault: None,
    }
}
