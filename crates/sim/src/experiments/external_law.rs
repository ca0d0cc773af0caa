//! The external law of a `firmware_1dof` run ([`SimLaw`]: what it sees, [`LawObservation`]),
//! the firmware command that hands the §5.1 axis to it ([`external_command`]) and the
//! scenario's reference force over time ([`reference_force_at`]). Used by the runner
//! ([`super::firmware_1dof::run_variant_with`]) and the stepping API ([`super::stepping`]).

use firmware::{Command, External, ExternalAxes, ExternalInputs, FaultKind};

use crate::scenario::Scenario;

/// Largest change of `XC` per cycle the external mode accepts by default, mm (0.5 mm per
/// 4.9 ms ≈ 100 mm/s; the thesis approaches at 20–40 mm/s).
pub const DEFAULT_MAX_STEP_MM: f64 = 0.5;

/// The firmware command of a law run: external setpoints on the §5.1 axis.
#[must_use]
pub const fn external_command(max_step_mm: f64) -> Command {
    external_command_for(ExternalAxes::OneDofZ, max_step_mm)
}

/// The firmware command of external setpoints on `axes` (the §5.1 axis, or `XC` in base axes
/// by velocity control), accepting steps up to `max_step_mm` per cycle and axis.
#[must_use]
pub const fn external_command_for(axes: ExternalAxes, max_step_mm: f64) -> Command {
    Command::External(External { axes, max_step_mm })
}

/// What a law sees each cycle: the firmware's inputs of the cycle and the scenario's
/// reference force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawObservation {
    /// The firmware's inputs (`force_filtered_n[2]` is `F_z`: the pressing force is its
    /// negative; `xc_mm[2]` is the last `XC` on the axis `X`).
    pub inputs: ExternalInputs,
    /// The scenario's reference force at this time (its `Fr` steps applied), pressing, N.
    pub reference_force_n: f64,
    /// The tool point read back in the previous cycle on the axis `X` (downwards from the
    /// home height, as `XC`), mm.
    pub tool_mm: f64,
    /// Whether the filtered pressing force is at or above the variant's contact threshold
    /// (its `contact_on_n`; no hysteresis: the law's own detector is the law's business).
    pub in_contact: bool,
}

/// The fault that ended a law run's variant (the supervisor stopped the robot; the trace ends
/// with the fault's cycle).
#[derive(Debug, Clone, PartialEq)]
pub struct LawFault {
    /// Experiment time of the fault's cycle, s.
    pub t_s: f64,
    /// The supervisor's fault.
    pub kind: FaultKind,
    /// Its value (the unit is the fault's: mm/s for `SpeedLimit`, the axis for `Controller` …).
    pub value: f64,
    /// The fault as `sim run` reports it.
    pub message: String,
}

/// One variant run with an external law: the law, the firmware's step limit, and (after the
/// run) the fault that ended it early, if one did.
pub struct LawRun<'l, 'a> {
    /// The law.
    pub law: &'l mut SimLaw<'a>,
    /// The largest change of `XC` per cycle the firmware accepts, mm.
    pub max_step_mm: f64,
    /// Set by the runner if the supervisor faulted (the variant stops there, its rows kept).
    pub fault: Option<LawFault>,
}

/// A law run inside the firmware's cycle: the cycle's observation → `XC` (index 2: the axis
/// `X`, mm; x, y ignored).
pub type SimLaw<'a> = dyn FnMut(&LawObservation) -> [f64; 3] + 'a;

/// The reference force of `sc` at `t_s`, pressing, N: the scenario's `fR`, then its steps.
#[must_use]
pub fn reference_force_at(sc: &Scenario, t_s: f64) -> f64 {
    let mut fr = sc.reference_force_n;
    for &(t, f) in &sc.force_steps {
        if t_s >= t {
            fr = f;
        }
    }
    fr
}
