//! The PID external force control baseline of Fig. 5.10 (after Dégoulange & Dauchez) along z:
//! approach along a ramp until `|F_z|` exceeds the contact threshold, then `XC = z_d + XP` with
//! the PID correction `XP` of `mrac::PidForceController` (the law `mrac::PidLaw` through the
//! `mrac::ForceLaw` interface); x, y held. Velocity output (2.69).

use mrac::{ForceLaw, LawInput, PidLaw};

use crate::command::PidForce as PidTask;
use crate::fault::FaultKind;
use crate::modes::{ModeInputs, ModeOutput, ModeTrace, Ramp, Setpoint};
use crate::record::flags;
use crate::supervisor::state::Fault;

/// A running PID force-control task.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PidForce {
    /// The law ([`mrac::ForceLaw`]: the ramp point held at contact, `XC = z_d + XP`).
    law: PidLaw,
    /// The task (its reference changes online).
    pub(crate) task: PidTask,
    /// The approach along z.
    ramp: Ramp<1>,
    /// The held x, y, mm.
    hold_xy_mm: [f64; 2],
}

impl PidForce {
    /// `task` from the tool point `x_mm`.
    pub(crate) fn new(task: PidTask, x_mm: [f64; 3]) -> Self {
        let ramp = Ramp {
            x0_mm: [x_mm[2]],
            v_mm_s: [task.approach_velocity_mm_s],
        };
        Self {
            // the desired point before the first step: the ramp at t = 0
            law: PidLaw::new(task.gains, task.contact_threshold_n, ramp.at(0.0)[0]),
            task,
            ramp,
            hold_xy_mm: [x_mm[0], x_mm[1]],
        }
    }

    /// One step: ramp until contact, then the PID correction (the law's step).
    pub(crate) fn step(&mut self, inp: &ModeInputs<'_>) -> ModeOutput<'static> {
        let (t, dt) = (inp.t_s, inp.dt_s);
        let cmd = self.task;
        let fz = inp.force_n[2];
        let [zd] = self.ramp.at(t + dt);
        let s = self.law.step(&LawInput {
            force_n: fz,
            reference_force_n: cmd.reference_z_n,
            x_desired_mm: zd,
            dt_s: dt,
        });
        if s.rejected {
            return ModeOutput {
                trace: ModeTrace::None,
                flags: 0,
                result: Err(Fault::new(FaultKind::Controller, 0.0)),
            };
        }
        let h = self.hold_xy_mm;
        let xc = [h[0], h[1], s.xc_mm];
        ModeOutput {
            trace: ModeTrace::Pid {
                x_desired_mm: [h[0], h[1], s.x_desired_mm],
                xc_mm: xc,
                force_ref_n: [0.0, 0.0, cmd.reference_z_n],
                e_n: [0.0, 0.0, s.e_n],
            },
            flags: if s.in_contact { flags::CONTACT_Z } else { 0 },
            result: Ok(Setpoint::Cartesian(xc)),
        }
    }
}
