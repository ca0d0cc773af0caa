//! §5.1: 1-DOF force control along z through joint 3. One adaptive impedance axis
//! (`mrac::AxisController`: Fig. 3.4, impedance (3.1), adaptive reference (3.8), reference model
//! (3.10)–(3.11), laws (3.38)) on the thesis's axis `X` (downwards from the `q3 = 0` height,
//! force positive pressing), approaching at a constant speed; the output stage maps `XC`
//! through (4.1)–(4.2) to joint 3's motor (LM628 position mode).

use mrac::{AxisController, ForceLaw, LawInput};

use crate::fault::FaultKind;
use crate::modes::{ModeInputs, ModeOutput, ModeTrace, Ramp, Setpoint};
use crate::record::flags;
use crate::supervisor::state::Fault;

/// Motor index of joint 3's motor (the 1-DOF axis of §5.1).
pub(crate) const MOTOR3: usize = 2;

/// A running §5.1 task.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Force1Dof {
    /// The axis controller (its force filter is the identity: the force is filtered already).
    pub(crate) axis: AxisController,
    /// The approach along `X`.
    ramp: Ramp<1>,
}

impl Force1Dof {
    /// A task starting at `x0_mm` (thesis `X`) approaching at `speed_mm_s`.
    pub(crate) const fn new(axis: AxisController, x0_mm: f64, speed_mm_s: f64) -> Self {
        Self {
            axis,
            ramp: Ramp {
                x0_mm: [x0_mm],
                v_mm_s: [speed_mm_s],
            },
        }
    }

    /// One step of the axis law ([`mrac::ForceLaw`]): the pressing force is `−F_z`.
    pub(crate) fn step(&mut self, inp: &ModeInputs<'_>) -> ModeOutput<'static> {
        let (t, dt) = (inp.t_s, inp.dt_s);
        let force = -inp.force_n[2];
        let [xd] = self.ramp.at(t + dt);
        let input = LawInput {
            force_n: force,
            reference_force_n: self.axis.config().reference_force_n,
            x_desired_mm: xd,
            dt_s: dt,
        };
        // the law through the `mrac::ForceLaw` interface; the record shows its snapshot
        let _ = ForceLaw::step(&mut self.axis, &input);
        let s = self.axis.state();
        let trace = ModeTrace::Axis {
            k: 2,
            state: s,
            x_desired_mm: xd,
        };
        if s.rejected {
            let f = Fault::new(FaultKind::Controller, f64::from(s.faults.0));
            return ModeOutput {
                trace,
                flags: 0,
                result: Err(f),
            };
        }
        ModeOutput {
            trace,
            flags: if s.in_contact { flags::CONTACT_Z } else { 0 },
            result: Ok(Setpoint::OneDof(s.xc_mm)),
        }
    }
}
