//! What the record shows of the controllers ([`Shown`]) and how the stages' values fill it.
use mrac::AxisState;

use crate::config::MOTORS;
use crate::cycle::values::CycleValues;
use crate::modes::ModeTrace;
use crate::output::state::OutputReport;
use crate::record::flags;

/// The record's controller fields as last shown (axis arrays x, y, z; see [`StateRecord`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Shown {
    /// Desired trajectory, mm.
    pub(crate) x_desired_mm: [f64; 3],
    /// Control trajectory `XC`, mm.
    pub(crate) xc_mm: [f64; 3],
    /// Adaptive reference `xR` (3.8), mm.
    pub(crate) x_ref_mm: [f64; 3],
    /// Reference force `fR`, N.
    pub(crate) force_ref_n: [f64; 3],
    /// Force error `e` (3.3), N.
    pub(crate) e_n: [f64; 3],
    /// Reference-model output `em` (3.10), N.
    pub(crate) em_n: [f64; 3],
    /// Adaptive `f(t)` (3.38), mm.
    pub(crate) f_mm: [f64; 3],
    /// Adaptive `kp(t)`, mm/N.
    pub(crate) kp_mm_per_n: [f64; 3],
    /// Adaptive `kd(t)`, mm·s/N.
    pub(crate) kd_mm_s_per_n: [f64; 3],
    /// Commanded motor positions, motor degrees.
    pub(crate) motor_target_deg: [f64; MOTORS],
    /// μ of the last velocity resolution.
    pub(crate) manipulability: f64,
}

impl Shown {
    /// One axis controller's snapshot at record index `k` with its desired position.
    fn axis(&mut self, k: usize, s: &AxisState, xd: f64) {
        self.x_desired_mm[k] = xd;
        self.xc_mm[k] = s.xc_mm;
        self.x_ref_mm[k] = s.x_ref_mm;
        self.force_ref_n[k] = s.reference_force_n;
        self.e_n[k] = s.e_n;
        self.em_n[k] = s.em_n;
        self.f_mm[k] = s.f_mm;
        self.kp_mm_per_n[k] = s.kp_mm_per_n;
        self.kd_mm_s_per_n[k] = s.kd_mm_s_per_n;
    }

    /// What a mode step computed.
    pub(crate) fn mode(&mut self, t: &ModeTrace<'_>) {
        match t {
            ModeTrace::None => {}
            ModeTrace::PathPoint(x) => {
                self.x_desired_mm = *x;
                self.xc_mm = *x;
            }
            ModeTrace::Axis {
                k,
                state,
                x_desired_mm,
            } => {
                if *k < 3 {
                    self.axis(*k, state, *x_desired_mm);
                }
            }
            ModeTrace::Axes {
                states,
                x_desired_mm,
            } => {
                for k in 0..3 {
                    self.axis(k, states[k], x_desired_mm[k]);
                }
            }
            ModeTrace::Pid {
                x_desired_mm,
                xc_mm,
                force_ref_n,
                e_n,
            } => {
                self.x_desired_mm = *x_desired_mm;
                self.xc_mm = *xc_mm;
                self.x_ref_mm = *x_desired_mm;
                self.force_ref_n = *force_ref_n;
                self.e_n = *e_n;
            }
            ModeTrace::External { xc_mm, one_dof } => {
                let from = if *one_dof { 2 } else { 0 };
                self.x_desired_mm[from..].copy_from_slice(&xc_mm[from..]);
                self.xc_mm[from..].copy_from_slice(&xc_mm[from..]);
            }
        }
    }

    /// What the output stage reported.
    pub(crate) fn output(&mut self, r: &OutputReport) {
        if let Some(mu) = r.manipulability {
            self.manipulability = mu;
        }
        if let Some(t) = r.motor_target_deg {
            self.motor_target_deg = t;
        }
    }
}

impl CycleValues {
    /// What the output stage sent.
    pub(crate) fn output(&mut self, r: &OutputReport) {
        if r.damped {
            self.flags |= flags::DAMPED;
        }
        self.velocity_word = r.velocity_word;
        self.motor_rate_cmd_deg_s = r.motor_rate_cmd_deg_s;
    }
}
