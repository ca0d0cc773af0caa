//! Cycle stage 4, the modes: each a step from the cycle's inputs ([`ModeInputs`]: the time
//! since the command started, the filtered force `F`, the read-back pose) to a [`Setpoint`] for
//! the output stage ([`crate::output`]) or a fault, with what it shows in the record
//! ([`ModeTrace`]). A step does no I/O.
//!
//! | mode | file | thesis |
//! |---|---|---|
//! | joint and Cartesian point-to-point | [`ptp`] | LM628 trapezoids; IK (2.33)–(2.56), joint → motor (2.58)–(2.62) |
//! | Cartesian path (line, circle) | [`cartesian_path`] | velocity control (2.69) along a trapezoidal profile |
//! | §5.1 1-DOF force control along z | [`force_1dof`] | the axis of Fig. 3.4 ((3.1), (3.8), (3.10), (3.38)) on `X` of (4.1) |
//! | §5.2 3-axis force control | [`force_3axis`] | `mrac::CartesianForceController` ((3.1), (3.8), (3.38) per axis, lateral impedance along a path) |
//! | PID force control (Fig. 5.10) | [`pid_force`] | `mrac::PidForceController` |
//! | external setpoints (`XC` from outside) | [`external`] | — (the output stage's (2.69) or (4.1)–(4.2)) |

pub(crate) mod cartesian_path;
pub(crate) mod external;
pub(crate) mod force_1dof;
pub(crate) mod force_3axis;
pub(crate) mod pid_force;
pub(crate) mod ptp;

use mrac::AxisState;

use crate::config::FirmwareConfig;
use crate::readback::state::Measured;
use crate::supervisor::state::Fault;

/// A linear approach ramp `x0 + v t` (the desired position before contact of the force
/// modes; `N` axes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Ramp<const N: usize> {
    /// Start point, mm.
    pub(crate) x0_mm: [f64; N],
    /// Velocity, mm/s.
    pub(crate) v_mm_s: [f64; N],
}

impl<const N: usize> Ramp<N> {
    /// The ramp point at `t` (s since the start), mm.
    pub(crate) fn at(&self, t: f64) -> [f64; N] {
        core::array::from_fn(|k| self.x0_mm[k] + self.v_mm_s[k] * t)
    }
}

/// The state of the running motion (mode-specific).
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(clippy::large_enum_variant)] // stepped in place, never moved in the cycle
pub(crate) enum Motion {
    /// Idle, stopped or faulted: nothing runs.
    None,
    /// A point-to-point move runs in the chips.
    Ptp(ptp::Ptp),
    /// A Cartesian path by velocity control.
    Path(cartesian_path::CartesianPath),
    /// §5.1 force control.
    Force1(force_1dof::Force1Dof),
    /// §5.2 force control.
    Force3(force_3axis::Force3Axis),
    /// The PID baseline.
    Pid(pid_force::PidForce),
    /// External setpoints.
    External(external::ExternalRun),
}

/// What a mode step sees.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ModeInputs<'a> {
    /// Time since the command started, at the start of this cycle, s.
    pub(crate) t_s: f64,
    /// The cycle period, s.
    pub(crate) dt_s: f64,
    /// The Butterworth-filtered force `F`, base axes, N.
    pub(crate) force_n: [f64; 3],
    /// The pose read back in the previous cycle.
    pub(crate) measured: &'a Measured,
    /// The configuration.
    pub(crate) cfg: &'a FirmwareConfig,
    /// The external setpoint given for this cycle, if any, mm
    /// ([`crate::Firmware::set_external_setpoint`]).
    pub(crate) external_mm: Option<[f64; 3]>,
}

/// What a mode asks the output stage for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Setpoint {
    /// Nothing to send (a point-to-point profile runs in the chips).
    Hold,
    /// The point-to-point move arrived: idle (the acceleration may be loaded again).
    PtpArrived,
    /// The path is finished: zero velocity on every channel, then idle.
    PathFinished,
    /// Control trajectory `XC` for the velocity output, mm, base axes.
    Cartesian([f64; 3]),
    /// Control position `XC` of the §5.1 axis (thesis `X`, downwards), mm.
    OneDof(f64),
}

/// What a mode step shows in the record's controller fields (what it does not show stays as
/// shown before).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum ModeTrace<'a> {
    /// Nothing computed.
    None,
    /// A path point: desired = `XC`, mm.
    PathPoint([f64; 3]),
    /// One axis controller (index `k`) and its desired position, mm.
    Axis {
        /// Record index.
        k: usize,
        /// The snapshot.
        state: AxisState,
        /// Desired position, mm.
        x_desired_mm: f64,
    },
    /// Three axis controllers (their snapshots in the mode's state) and their desired
    /// positions, mm.
    Axes {
        /// The snapshots.
        states: [&'a AxisState; 3],
        /// Desired positions, mm.
        x_desired_mm: [f64; 3],
    },
    /// The PID baseline's desired position, `XC`, `fR` and `e`.
    Pid {
        /// Desired (= reference) position, mm.
        x_desired_mm: [f64; 3],
        /// `XC`, mm.
        xc_mm: [f64; 3],
        /// `fR`, N.
        force_ref_n: [f64; 3],
        /// `e = fR − F`, N.
        e_n: [f64; 3],
    },
    /// An accepted external setpoint: desired = `XC`, mm (only index 2 for the §5.1 axis).
    External {
        /// `XC`, mm.
        xc_mm: [f64; 3],
        /// Whether only the §5.1 axis (index 2) is driven.
        one_dof: bool,
    },
}

/// The result of a mode step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ModeOutput<'a> {
    /// What to show in the record (also when the step failed).
    pub(crate) trace: ModeTrace<'a>,
    /// Record flags of this step ([`crate::flags`]).
    pub(crate) flags: u32,
    /// The setpoint, or the fault that stops the motion.
    pub(crate) result: Result<Setpoint, Fault>,
}

impl ModeOutput<'_> {
    /// A setpoint without anything to show.
    pub(crate) const fn setpoint(sp: Setpoint) -> Self {
        Self {
            trace: ModeTrace::None,
            flags: 0,
            result: Ok(sp),
        }
    }
}

impl Motion {
    /// One step of the running motion.
    pub(crate) fn step(&mut self, inp: &ModeInputs<'_>) -> ModeOutput<'_> {
        match self {
            Self::None => ModeOutput::setpoint(Setpoint::Hold),
            Self::Ptp(m) => m.step(inp),
            Self::Path(m) => m.step(inp),
            Self::Force1(m) => m.step(inp),
            Self::Force3(m) => m.step(inp),
            Self::Pid(m) => m.step(inp),
            Self::External(m) => m.step(inp),
        }
    }
}
