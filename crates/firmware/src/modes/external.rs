//! External setpoints: the control point `XC` of each next cycle is given from outside the
//! firmware ([`crate::Firmware::set_external_setpoint`]) — a law in the simulator, in Python,
//! a learning agent. The firmware keeps everything else: sensing (JR3, tare, Butterworth), the
//! output stage (LU velocity resolution (2.69) or the §5.1 joint-3 position (4.1)–(4.2), LM628
//! programming, workspace, speed and joint limits) and the whole supervisor.
//!
//! The mode checks what only it can check, before the output stage sees the setpoint: a
//! non-finite coordinate is a [`FaultKind::Controller`] fault (value: the axis 0…2), a change
//! of more than `max_step_mm` from the last accepted `XC` on any axis a
//! [`FaultKind::SpeedLimit`] fault (value: that step over the period, mm/s). A cycle without a
//! new setpoint holds the last one. A setpoint outside the workspace box (Cartesian) or the
//! joint ranges (§5.1) is then the output stage's [`FaultKind::Workspace`] /
//! [`FaultKind::JointLimit`] fault, before anything is sent.

use crate::command::ExternalAxes;
use crate::fault::FaultKind;
use crate::modes::{ModeInputs, ModeOutput, ModeTrace, Setpoint};
use crate::supervisor::state::Fault;

/// What an external law sees in the cycle it is called in
/// ([`crate::Firmware::cycle_with_law`]): the same inputs a built-in force mode steps on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExternalInputs {
    /// Time since the command started, at the start of this cycle, s.
    pub t_s: f64,
    /// The cycle period, s.
    pub dt_s: f64,
    /// The Butterworth-filtered force `F` of this cycle, base axes, N.
    pub force_filtered_n: [f64; 3],
    /// The tared, unfiltered force of this cycle (before the Butterworth), base axes, N.
    pub force_n: [f64; 3],
    /// The tool point read back in the previous cycle, mm, base axes.
    pub x_mm: [f64; 3],
    /// The joint angles read back in the previous cycle, rad.
    pub q_rad: [f64; 5],
    /// The last accepted `XC`, mm (for [`ExternalAxes::OneDofZ`] index 2 is the axis `X`;
    /// before the first setpoint the start point).
    pub xc_mm: [f64; 3],
}

/// An external law called inside the cycle ([`crate::Firmware::cycle_with_law`]): this
/// cycle's inputs → this cycle's `XC`, mm.
pub type ExternalLaw<'a> = dyn FnMut(&ExternalInputs) -> [f64; 3] + 'a;

/// A running external-setpoint task.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ExternalRun {
    /// The output driven.
    axes: ExternalAxes,
    /// Largest accepted change per axis and cycle, mm.
    max_step_mm: f64,
    /// The last accepted `XC`, mm (for [`ExternalAxes::OneDofZ`] index 2 is the axis `X`).
    xc_mm: [f64; 3],
}

impl ExternalRun {
    /// A task holding `xc0_mm` until the first setpoint.
    pub(crate) const fn new(axes: ExternalAxes, max_step_mm: f64, xc0_mm: [f64; 3]) -> Self {
        Self {
            axes,
            max_step_mm,
            xc_mm: xc0_mm,
        }
    }

    /// The law's inputs of this cycle (`force_n`: the tared, unfiltered force).
    pub(crate) const fn inputs(&self, inp: &ModeInputs<'_>, force_n: [f64; 3]) -> ExternalInputs {
        ExternalInputs {
            t_s: inp.t_s,
            dt_s: inp.dt_s,
            force_filtered_n: inp.force_n,
            force_n,
            x_mm: inp.measured.x_mm,
            q_rad: inp.measured.q_rad,
            xc_mm: self.xc_mm,
        }
    }

    /// One step: the new setpoint (if one was given) checked against the last one.
    pub(crate) fn step(&mut self, inp: &ModeInputs<'_>) -> ModeOutput<'static> {
        let axes = match self.axes {
            ExternalAxes::OneDofZ => 2..3,
            ExternalAxes::Cartesian => 0..3,
        };
        let xc = inp.external_mm.unwrap_or(self.xc_mm);
        for k in axes.clone() {
            if !xc[k].is_finite() {
                return fault(FaultKind::Controller, k as f64);
            }
        }
        for k in axes {
            let step = (xc[k] - self.xc_mm[k]).abs();
            if step > self.max_step_mm {
                return fault(FaultKind::SpeedLimit, step / inp.dt_s);
            }
        }
        self.xc_mm = xc;
        let one_dof = self.axes == ExternalAxes::OneDofZ;
        ModeOutput {
            trace: ModeTrace::External { xc_mm: xc, one_dof },
            flags: 0,
            result: Ok(if one_dof {
                Setpoint::OneDof(xc[2])
            } else {
                Setpoint::Cartesian(xc)
            }),
        }
    }
}

/// The output of a rejected setpoint (nothing shown, nothing sent).
const fn fault(kind: FaultKind, value: f64) -> ModeOutput<'static> {
    ModeOutput {
        trace: ModeTrace::None,
        flags: 0,
        result: Err(Fault::new(kind, value)),
    }
}
