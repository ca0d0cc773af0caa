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
//!
//! The stepping engine ([`Stepping`]) is generic over the axes ([`StepAxes`]): [`OneDof`] here,
//! the three Cartesian axes of the `firmware_3axis` scenarios in [`super::stepping3`].

use firmware::{ExternalAxes, FaultKind, Mode, StateRecord};
use twin::PlantState;
use twin::robot::RobotFile;

use super::chapter4_model::axis_config;
use super::external_law::{
    LawFault, LawObservation, LawRun, external_command_for, reference_force_at,
};
use super::firmware_1dof::{RIG, row, run_variant_with};
use super::metrics::Metrics;
use super::observe::CycleObserver;
use super::rig::{self, Rig, RigSpec, fw_err};
use super::run::{RunResult, VariantResult};
use super::trace::Row;
use crate::error::SimError;
use crate::scenario::{Kind, Scenario, Variant};

/// A configuration error unless `sc` is of kind `kind` (`what` runs on that kind only).
fn check_kind(sc: &Scenario, kind: Kind, what: &str) -> Result<(), SimError> {
    if sc.kind == kind {
        Ok(())
    } else {
        let name = match kind {
            Kind::Firmware3axis => "firmware_3axis",
            _ => "firmware_1dof",
        };
        Err(SimError::Config {
            component: "controller",
            message: format!(
                "scenario `{}` is of kind {:?}: {what} runs on `{name}` scenarios",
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
    check_kind(sc, Kind::Firmware1dof, "an external law")?;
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

/// A result of [`Stepping::step`] (`O`: the observation of the stepper's axes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome<O = Observation> {
    /// The cycle's observation.
    pub observation: O,
    /// The supervisor faulted (its fault is in the observation).
    pub terminated: bool,
    /// The scenario's duration is reached.
    pub truncated: bool,
}

/// One experiment cycle as the axes of a stepper see it ([`StepAxes::observe`],
/// [`StepAxes::row`]).
#[derive(Debug, Clone, Copy)]
pub struct CycleView<'a, O> {
    /// Experiment time at the start of the cycle, s.
    pub t_s: f64,
    /// The firmware's record of the cycle.
    pub rec: &'a StateRecord,
    /// The plant after the cycle.
    pub st: &'a PlantState,
    /// The supervisor's fault of this cycle (kind, value), if it faulted.
    pub fault: Option<(FaultKind, f64)>,
    /// The previous cycle's observation (`None` in the episode's first cycle).
    pub prev: Option<&'a O>,
    /// The scenario.
    pub sc: &'a Scenario,
}

/// The rate of `x` since `prev` over one cycle of `dt_s` (0 without a previous value), per s.
#[must_use]
pub fn rate(x: f64, prev: Option<f64>, dt_s: f64) -> f64 {
    prev.map_or(0.0, |p| (x - p) / dt_s)
}

/// What differs between the steppers of the 1-DOF (§5.1, [`OneDof`]) and the 3-axis (§5.2,
/// `super::stepping3::ThreeAxis`) scenarios: the kind, the set-up, the output the setpoints
/// drive, the setpoint's form and the observation. Everything else (start, the external mode,
/// the cycle, the fault, termination, truncation) is [`Stepping`]'s.
pub trait StepAxes: Sized + Clone + core::fmt::Debug {
    /// The setpoint of one step.
    type Setpoint: Copy;
    /// One cycle's observation.
    type Obs: Copy + PartialEq + core::fmt::Debug;
    /// The trace row of one cycle.
    type Row: Clone + core::fmt::Debug;
    /// The scenario kind stepped.
    const KIND: Kind;
    /// The set-up (the 3-axis one includes the set-up move to the start pose).
    const RIG: RigSpec;
    /// The output the external setpoints drive.
    const AXES: ExternalAxes;

    /// The per-episode constants of variant `v` (the rig started, before the first cycle).
    ///
    /// # Errors
    /// Configuration errors of the variant.
    fn new(sc: &Scenario, v: &Variant, rig: &Rig) -> Result<Self, SimError>;
    /// The setpoint as the firmware takes it ([`firmware::Firmware::set_external_setpoint`]).
    fn xc_mm(sp: Self::Setpoint) -> [f64; 3];
    /// The observation of a cycle.
    fn observe(&self, c: &CycleView<'_, Self::Obs>) -> Self::Obs;
    /// The trace row of a cycle.
    fn row(&mut self, c: &CycleView<'_, Self::Obs>) -> Self::Row;
    /// A placeholder observation (before the first cycle).
    fn empty() -> Self::Obs;
}

/// A firmware scenario stepped one cycle at a time with external setpoints: the firmware in its
/// external-setpoint mode on the output of `A` ([`StepAxes::AXES`]), the caller giving the
/// setpoint of each next cycle ([`Stepper`]: 1-DOF, `super::stepping3::Stepper3`: 3 axes).
#[derive(Debug, Clone)]
pub struct Stepping<A: StepAxes> {
    sc: Scenario,
    rig: Rig,
    axes: A,
    /// The next experiment cycle.
    n: usize,
    n_cycles: usize,
    last: A::Obs,
    done: bool,
    rows: Vec<A::Row>,
}

/// A `firmware_1dof` scenario stepped one cycle at a time with external setpoints (`XC` on the
/// axis `X`, mm).
pub type Stepper = Stepping<OneDof>;

/// Variant `variant` of `sc`, or a configuration error naming it.
///
/// # Errors
/// A missing variant.
pub fn variant_of(sc: &Scenario, variant: usize) -> Result<&Variant, SimError> {
    sc.variants.get(variant).ok_or_else(|| SimError::Config {
        component: "controller",
        message: format!(
            "variant {variant} does not exist (scenario `{}` has {})",
            sc.name,
            sc.variants.len()
        ),
    })
}

impl<A: StepAxes> Stepping<A> {
    /// A fresh episode of variant `variant` of `sc` with noise seed `seed`: the twin and the
    /// firmware started (and moved to the start pose where the kind has a set-up move), the
    /// external mode commanded (`max_step_mm` per cycle and axis), and the observation of the
    /// first cycle (run with no setpoint: `XC` held at the start point).
    ///
    /// # Errors
    /// A scenario of another kind, a missing variant, configuration or start-up errors, a
    /// set-up move that faulted or did not finish.
    pub fn reset(
        sc: &Scenario,
        variant: usize,
        seed: u64,
        max_step_mm: f64,
    ) -> Result<(Self, A::Obs), SimError> {
        check_kind(sc, A::KIND, "this stepper")?;
        let v = variant_of(sc, variant)?;
        let robot = RobotFile::irb6()?;
        let (mut rig, setup) = rig::start(sc, &robot, seed, &A::RIG, |_| {})?;
        setup.ensure_done(&rig)?;
        rig.fw
            .command(external_command_for(A::AXES, max_step_mm))
            .map_err(fw_err)?;
        let axes = A::new(sc, v, &rig)?;
        let n_cycles = (sc.duration_s / sc.controller_dt_s).round() as usize;
        let mut s = Self {
            sc: sc.clone(),
            rig,
            axes,
            n: 0,
            n_cycles,
            last: A::empty(),
            done: false,
            rows: Vec::with_capacity(n_cycles),
        };
        let first = s.advance(None)?;
        Ok((s, first.observation))
    }

    /// One cycle with the setpoint `sp` for it.
    ///
    /// # Errors
    /// A step after the episode ended (terminated or truncated: reset first), plant errors.
    pub fn step(&mut self, sp: A::Setpoint) -> Result<StepOutcome<A::Obs>, SimError> {
        self.advance(Some(sp))
    }

    /// The last observation.
    #[must_use]
    pub const fn observation(&self) -> &A::Obs {
        &self.last
    }

    /// The trace rows of the cycles so far (the `sim run` trace of the kind).
    #[must_use]
    pub fn rows(&self) -> &[A::Row] {
        &self.rows
    }

    /// The number of cycles of an episode (the scenario's duration).
    #[must_use]
    pub const fn episode_cycles(&self) -> usize {
        self.n_cycles
    }

    /// The scenario stepped.
    #[must_use]
    pub const fn scenario(&self) -> &Scenario {
        &self.sc
    }

    fn advance(&mut self, sp: Option<A::Setpoint>) -> Result<StepOutcome<A::Obs>, SimError> {
        if self.done {
            return Err(SimError::Config {
                component: "controller",
                message: "the episode is over (terminated or truncated): reset first".into(),
            });
        }
        if let Some(x) = sp {
            self.rig
                .fw
                .set_external_setpoint(A::xc_mm(x))
                .map_err(fw_err)?;
        }
        let t = self.n as f64 * self.sc.controller_dt_s;
        let rec = self.rig.cycle(self.n)?;
        self.n += 1;
        let st = self.rig.twin.state();
        let fault = if rec.mode == Mode::Fault.code() {
            self.rig.fw.fault_log().last().map(|e| (e.kind, e.value))
        } else {
            None
        };
        let view = CycleView {
            t_s: t,
            rec: &rec,
            st: &st,
            fault,
            prev: (self.n > 1).then_some(&self.last),
            sc: &self.sc,
        };
        let obs = self.axes.observe(&view);
        self.rows.push(self.axes.row(&view));
        let terminated = fault.is_some();
        let truncated = !terminated && self.n >= self.n_cycles;
        self.done = terminated || truncated;
        self.last = obs;
        Ok(StepOutcome {
            observation: obs,
            terminated,
            truncated,
        })
    }
}

/// The §5.1 axis of a `firmware_1dof` scenario ([`Stepper`]): `XC` on `X` (downwards from the
/// home height), the pressing force `−F_z`, the trace row of `sim run`.
#[derive(Debug, Clone)]
pub struct OneDof {
    z_home_mm: f64,
    contact_on_n: f64,
    prev_row: Option<(f64, f64, f64)>,
}

impl StepAxes for OneDof {
    type Setpoint = f64;
    type Obs = Observation;
    type Row = Row;
    const KIND: Kind = Kind::Firmware1dof;
    const RIG: RigSpec = RIG;
    const AXES: ExternalAxes = ExternalAxes::OneDofZ;

    fn new(sc: &Scenario, v: &Variant, rig: &Rig) -> Result<Self, SimError> {
        Ok(Self {
            z_home_mm: rig.start_tool_mm[2],
            contact_on_n: axis_config(sc, v)?.contact.on_threshold_n(),
            prev_row: None,
        })
    }

    fn xc_mm(sp: f64) -> [f64; 3] {
        [0.0, 0.0, sp]
    }

    fn observe(&self, c: &CycleView<'_, Observation>) -> Observation {
        let rec = c.rec;
        let tool_mm = self.z_home_mm - rec.x_mm[2];
        let f = -rec.force_filtered_n[2];
        Observation {
            t_s: c.t_s,
            force_filtered_n: f,
            force_raw_n: -rec.force_n[2],
            reference_force_n: reference_force_at(c.sc, c.t_s),
            xc_mm: rec.xc_mm[2],
            tool_mm,
            tool_velocity_mm_s: rate(tool_mm, c.prev.map(|p| p.tool_mm), c.sc.controller_dt_s),
            in_contact: f >= self.contact_on_n,
            dac_v: c.st.dac_v,
            fault: c.fault,
        }
    }

    fn row(&mut self, c: &CycleView<'_, Observation>) -> Row {
        row(
            c.t_s,
            c.rec,
            c.st,
            self.z_home_mm,
            c.sc.controller_dt_s,
            &mut self.prev_row,
        )
    }

    fn empty() -> Observation {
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
}
