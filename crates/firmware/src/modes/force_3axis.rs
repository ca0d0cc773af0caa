//! §5.2: 3-axis force control. The law is `mrac::CartesianForceController` — z an adaptive
//! impedance axis (Fig. 3.4: (3.1), (3.8), (3.10)–(3.11), (3.38)) whose detector decides
//! contact for all three; without a path x, y are adaptive axes too (Fig. 5.6), along a path
//! they run the impedance (3.1) around the path point, held at the first contact
//! (`mrac::LateralLaw::PathImpedance`, Figs. 5.5, 5.7–5.9). This mode adds what belongs to the
//! program: the approach ramp, the path generation (when the slide starts, its profile), and
//! the contact-loss supervision. The output stage resolves `XC` by velocity control (2.69).

use mrac::{Axis, CartesianForceController};

use crate::config::SupervisorLimits;

use crate::fault::FaultKind;
use crate::modes::{ModeInputs, ModeOutput, ModeTrace, Ramp, Setpoint};
use crate::path::{Path, PathRun};
use crate::record::flags;
use crate::supervisor::state::Fault;

/// Time a 3-axis contact must have lasted before the contact-loss detection
/// ([`FaultKind::ContactLost`]) is armed, s: the impact transient may bounce.
pub const CONTACT_LOSS_ARM_S: f64 = 0.5;

/// A running §5.2 task.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Force3Axis {
    /// The §5.2 law.
    pub(crate) ctl: CartesianForceController,
    /// The approach.
    ramp: Ramp<3>,
    /// The path for x, y once in contact.
    path: Option<Path>,
    /// Time in contact before the path starts, s.
    path_delay_s: f64,
    /// Time of the first contact, s since the command started.
    contact_since_s: Option<f64>,
    /// The running path and its start time, s.
    run: Option<(PathRun, f64)>,
    /// Consecutive cycles of `|F_z| < contact_loss_n` with an established contact.
    contact_low_cycles: u32,
}

impl Force3Axis {
    /// A task with the law `ctl`, approaching along `ramp`, then following `path` (if any)
    /// `path_delay_s` after the first contact.
    pub(crate) const fn new(
        ctl: CartesianForceController,
        ramp: Ramp<3>,
        path: Option<Path>,
        path_delay_s: f64,
    ) -> Self {
        Self {
            ctl,
            ramp,
            path,
            path_delay_s,
            contact_since_s: None,
            run: None,
            contact_low_cycles: 0,
        }
    }

    /// One step: the law on the ramp point (and the path point), then the contact-loss check.
    pub(crate) fn step(&mut self, inp: &ModeInputs<'_>) -> ModeOutput<'_> {
        let (t, dt) = (inp.t_s, inp.dt_s);
        let ff = inp.force_n;
        let accel = inp.cfg.path.accel_mm_s2;
        let xd = self.ramp.at(t + dt);
        let (path, path_delay_s) = (self.path, self.path_delay_s);
        let (contact_since_s, run) = (&mut self.contact_since_s, &mut self.run);
        // the snapshot is read back below by reference (the three states are not copied)
        let _ = self.ctl.step_along_path(ff, xd, dt, |hold| {
            // asked from the cycle of the first contact on
            let t0 = *contact_since_s.get_or_insert(t);
            let p = path?;
            if run.is_none() && t - t0 >= path_delay_s {
                *run = Some((PathRun::new(p, [hold[0], hold[1], xd[2]], accel), t));
            }
            let (r, t_start) = (*run)?;
            let point = r.point_at(t - t_start + dt);
            Some([point[0], point[1]])
        });
        let z = self.ctl.axis_state(Axis::Z);
        let contact = z.in_contact;
        if contact && self.contact_since_s.is_none() {
            self.contact_since_s = Some(t);
        }
        let mut fl = if self.run.is_some() {
            flags::PATH_RUNNING
        } else {
            0
        };
        let states = [Axis::X, Axis::Y, Axis::Z].map(|a| self.ctl.axis_state(a));
        let rejected = states.iter().any(|s| s.rejected);
        let result = if rejected {
            let bits = states.iter().fold(0u8, |b, s| b | s.faults.0);
            Err(Fault::new(FaultKind::Controller, f64::from(bits)))
        } else {
            if contact {
                fl |= flags::CONTACT_X | flags::CONTACT_Y | flags::CONTACT_Z;
            }
            let xc = states.map(|s| s.xc_mm);
            self.contact_low_cycles = contact_low(
                self.contact_low_cycles,
                self.contact_since_s,
                t,
                ff[2],
                &inp.cfg.limits,
            );
            contact_lost(self.contact_low_cycles, ff[2], &inp.cfg.limits)
                .map(|()| Setpoint::Cartesian(xc))
        };
        // the record shows the lateral base point along a path, else the ramp
        let x_desired_mm = match self.path {
            Some(_) => [states[0].x_desired_mm, states[1].x_desired_mm, xd[2]],
            None => xd,
        };
        ModeOutput {
            trace: ModeTrace::Axes {
                states,
                x_desired_mm,
            },
            flags: fl,
            result,
        }
    }
}

/// The count of consecutive low-force cycles: armed [`CONTACT_LOSS_ARM_S`] after the first
/// contact (`contact_since_s`), `|F_z| < contact_loss_n`.
fn contact_low(
    cycles: u32,
    contact_since_s: Option<f64>,
    t: f64,
    fz: f64,
    l: &SupervisorLimits,
) -> u32 {
    let armed = contact_since_s.is_some_and(|t0| t - t0 >= CONTACT_LOSS_ARM_S);
    if armed && fz.abs() < l.contact_loss_n {
        cycles.saturating_add(1)
    } else {
        0
    }
}

/// [`FaultKind::ContactLost`] after `contact_loss_cycles` low-force cycles (0 = off).
fn contact_lost(cycles: u32, fz: f64, l: &SupervisorLimits) -> Result<(), Fault> {
    if l.contact_loss_cycles > 0 && cycles >= l.contact_loss_cycles {
        return Err(Fault::new(FaultKind::ContactLost, fz));
    }
    Ok(())
}
