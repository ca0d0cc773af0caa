//! The PID external force control baseline of Fig. 5.10 (after Dégoulange & Dauchez) along z:
//! approach along a ramp until `|F_z|` exceeds the contact threshold, then `XC = z_d + XP` with
//! the PID correction `XP` of `mrac::PidForceController`; x, y held. Velocity output (2.69).

use mrac::PidForceController;

use crate::command::PidForce as PidTask;
use crate::fault::FaultKind;
use crate::modes::{ModeInputs, ModeOutput, ModeTrace, Ramp, Setpoint};
use crate::record::flags;
use crate::supervisor::state::Fault;

/// A running PID force-control task.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PidForce {
    /// The controller.
    pid: PidForceController,
    /// The task (its reference changes online).
    pub(crate) task: PidTask,
    /// The approach along z.
    ramp: Ramp<1>,
    /// The held x, y, mm.
    hold_xy_mm: [f64; 2],
    /// When the ramp stopped (contact), s since the command started.
    ramp_stopped_at_s: Option<f64>,
}

impl PidForce {
    /// `task` from the tool point `x_mm`.
    pub(crate) fn new(task: PidTask, x_mm: [f64; 3]) -> Self {
        Self {
            pid: PidForceController::new(task.gains),
            task,
            ramp: Ramp {
                x0_mm: [x_mm[2]],
                v_mm_s: [task.approach_velocity_mm_s],
            },
            hold_xy_mm: [x_mm[0], x_mm[1]],
            ramp_stopped_at_s: None,
        }
    }

    /// One step: ramp until contact, then the PID correction.
    pub(crate) fn step(&mut self, inp: &ModeInputs<'_>) -> ModeOutput<'static> {
        let (t, dt) = (inp.t_s, inp.dt_s);
        let cmd = self.task;
        let fz = inp.force_n[2];
        if self.ramp_stopped_at_s.is_none() && fz.abs() > cmd.contact_threshold_n {
            self.ramp_stopped_at_s = Some(t);
        }
        let t_ramp = self.ramp_stopped_at_s.unwrap_or(t + dt);
        let [zd] = self.ramp.at(t_ramp);
        let xp = if self.ramp_stopped_at_s.is_some() {
            match self.pid.step(cmd.reference_z_n, fz, dt) {
                Ok(v) => v,
                Err(_) => {
                    return ModeOutput {
                        trace: ModeTrace::None,
                        flags: 0,
                        result: Err(Fault::new(FaultKind::Controller, 0.0)),
                    };
                }
            }
        } else {
            0.0
        };
        let h = self.hold_xy_mm;
        let xc = [h[0], h[1], zd + xp];
        ModeOutput {
            trace: ModeTrace::Pid {
                x_desired_mm: [h[0], h[1], zd],
                xc_mm: xc,
                force_ref_n: [0.0, 0.0, cmd.reference_z_n],
                e_n: [0.0, 0.0, cmd.reference_z_n - fz],
            },
            flags: if self.ramp_stopped_at_s.is_some() {
                flags::CONTACT_Z
            } else {
                0
            },
            result: Ok(Setpoint::Cartesian(xc)),
        }
    }
}
