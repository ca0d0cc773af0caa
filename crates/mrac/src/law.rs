//! The force-law interface: one step from the filtered force, the reference force, the desired
//! trajectory point and the time step to the control trajectory `XC`, with the contact events
//! ([`ForceLaw`]). The firmware's force modes step their law through it, so a new law is a new
//! `impl ForceLaw`, not a firmware change.
//!
//! | law | type | thesis |
//! |---|---|---|
//! | adaptive impedance (MRAC) | [`AxisController`] | Fig. 3.4: (3.1), (3.8), (3.10)–(3.11), (3.38) |
//! | PID external force control | [`PidLaw`] (over [`PidForceController`]) | Fig. 5.10 |
//! | plain impedance | [`ImpedanceLaw`] (an [`AxisController`] with [`AdaptationMode::Off`]) | (3.1), steady state (3.6) |
//!
//! ```
//! use mrac::{ForceLaw, LawInput, PidGains, PidLaw};
//! // a PID law pressing 10 N into a 50 N/mm spring at 30 mm, approached from 29 mm
//! let gains = PidGains::new(0.005, 0.5, 0.0, 5.0, 0.0).unwrap(); // loop gain kp·kE = 0.25
//! let mut law = PidLaw::new(gains, 1.0, 29.0);
//! let (dt, mut x, mut xd) = (0.005, 29.0, 29.0);
//! for _ in 0..4000 {
//!     xd += 2.0 * dt; // the approach
//!     let f = if x > 30.0 { 50.0 * (x - 30.0) } else { 0.0 };
//!     let step = law.step(&LawInput { force_n: f, reference_force_n: 10.0, x_desired_mm: xd, dt_s: dt });
//!     x = step.xc_mm;
//! }
//! assert!(law.in_contact());
//! assert!((50.0 * (x - 30.0) - 10.0).abs() < 0.01);
//! ```

use crate::axis::{AdaptationMode, AxisConfig, AxisController};
use crate::contact::{ContactConfig, ContactEvent};
use crate::error::{ConfigError, FaultFlags};
use crate::iir::Iir;
use crate::impedance::ImpedanceParams;
use crate::pid::{PidForceController, PidGains};

/// What a law sees in one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawInput {
    /// The (already filtered) force along the axis, N, positive pressing.
    pub force_n: f64,
    /// The reference force `fR`, N.
    pub reference_force_n: f64,
    /// The desired (free-motion) trajectory point at the end of this step, mm.
    pub x_desired_mm: f64,
    /// The time step, s.
    pub dt_s: f64,
}

/// What a law returns from one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawStep {
    /// Control trajectory `XC` for the position loop, mm. Always finite (on a rejected step
    /// the previous `XC`).
    pub xc_mm: f64,
    /// The desired trajectory point the law used (a law may hold it at contact), mm.
    pub x_desired_mm: f64,
    /// Force error `e = fR − F` of this step, N.
    pub e_n: f64,
    /// Whether the law is in contact after this step.
    pub in_contact: bool,
    /// Contact made or lost in this step.
    pub event: ContactEvent,
    /// Whether this step was rejected (non-finite input or state): `XC` held.
    pub rejected: bool,
    /// The law's latched faults.
    pub faults: FaultFlags,
}

/// A force-control law along one axis: (filtered force, reference, desired point, dt) → `XC`.
///
/// An implementation must not allocate or panic on any input, and must return a finite `XC`
/// (a non-finite input or state is a rejected step holding the previous `XC`).
pub trait ForceLaw {
    /// One step.
    fn step(&mut self, input: &LawInput) -> LawStep;
    /// Whether the law is in contact.
    fn in_contact(&self) -> bool;
}

/// The contact event between two contact states.
const fn event(before: bool, after: bool) -> ContactEvent {
    match (before, after) {
        (false, true) => ContactEvent::Made,
        (true, false) => ContactEvent::Lost,
        _ => ContactEvent::None,
    }
}

impl ForceLaw for AxisController {
    /// [`AxisController::step_tracking`]; a reference force different from the configured one
    /// is set first ([`AxisController::set_reference_force_n`]: in contact the reference model
    /// shifts per [`crate::ReferenceChange`]).
    fn step(&mut self, input: &LawInput) -> LawStep {
        let before = self.in_contact();
        let fr = input.reference_force_n;
        let s = if fr.to_bits() != self.config().reference_force_n.to_bits()
            && self.set_reference_force_n(fr).is_err()
        {
            self.reject();
            *self.last_state()
        } else {
            self.step_tracking(input.force_n, input.x_desired_mm, input.dt_s)
        };
        LawStep {
            xc_mm: s.xc_mm,
            x_desired_mm: s.x_desired_mm,
            e_n: s.e_n,
            in_contact: s.in_contact,
            event: event(before, s.in_contact),
            rejected: s.rejected,
            faults: s.faults,
        }
    }

    fn in_contact(&self) -> bool {
        AxisController::in_contact(self)
    }
}

/// The PID baseline of Fig. 5.10 as a [`ForceLaw`]: `XC = XD` until `|F|` exceeds the contact
/// threshold (strictly), then the desired point is held where it was in the step before and
/// `XC = XD + XP` with the correction `XP` of [`PidForceController`]. Contact is latched.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidLaw {
    pid: PidForceController,
    contact_threshold_n: f64,
    /// The desired point of the previous step (the start point before the first), mm.
    prev_desired_mm: f64,
    /// The desired point held since contact, mm.
    hold_mm: Option<f64>,
    /// The last `XC`, mm.
    xc_mm: f64,
}

impl PidLaw {
    /// A law at rest at `x0_mm` (the desired point before the first step), contact when
    /// `|F| > contact_threshold_n`.
    #[must_use]
    pub const fn new(gains: PidGains, contact_threshold_n: f64, x0_mm: f64) -> Self {
        Self {
            pid: PidForceController::new(gains),
            contact_threshold_n,
            prev_desired_mm: x0_mm,
            hold_mm: None,
            xc_mm: x0_mm,
        }
    }

    /// The PID controller (its last correction: [`PidForceController::output_mm`]).
    #[must_use]
    pub const fn controller(&self) -> &PidForceController {
        &self.pid
    }
}

impl ForceLaw for PidLaw {
    fn step(&mut self, input: &LawInput) -> LawStep {
        let before = self.hold_mm.is_some();
        let f = input.force_n;
        if self.hold_mm.is_none() && f.abs() > self.contact_threshold_n {
            self.hold_mm = Some(self.prev_desired_mm);
        }
        if input.x_desired_mm.is_finite() {
            self.prev_desired_mm = input.x_desired_mm;
        }
        let xd = self.hold_mm.unwrap_or(input.x_desired_mm);
        let e = input.reference_force_n - f;
        let mut step = LawStep {
            xc_mm: self.xc_mm,
            x_desired_mm: xd,
            e_n: e,
            in_contact: self.hold_mm.is_some(),
            event: event(before, self.hold_mm.is_some()),
            rejected: false,
            faults: FaultFlags::NONE,
        };
        let xp = if self.hold_mm.is_some() {
            match self.pid.step(input.reference_force_n, f, input.dt_s) {
                Ok(v) => v,
                Err(fault) => {
                    step.rejected = true;
                    step.faults.set(fault);
                    return step;
                }
            }
        } else {
            0.0
        };
        let xc = xd + xp;
        if !xc.is_finite() {
            step.rejected = true;
            step.faults.set(crate::Fault::NonFiniteSetpoint);
            return step;
        }
        self.xc_mm = xc;
        step.xc_mm = xc;
        step
    }

    fn in_contact(&self) -> bool {
        self.hold_mm.is_some()
    }
}

/// Plain impedance control (3.1) as a [`ForceLaw`]: in free motion `XC` tracks the desired
/// point; from contact on the impedance filter runs around it with `E = fR − F` (steady state
/// (3.6): `F = fR + k (xD − xE)`-shaped offset, no adaptation). It is the
/// [`AxisController`] with [`AdaptationMode::Off`] and no force filter — one implementation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpedanceLaw(AxisController);

impl ImpedanceLaw {
    /// A law at rest at `x0_mm` with impedance `params`, contact detector `contact` and
    /// reference force `reference_force_n`.
    ///
    /// # Errors
    /// [`ConfigError`] for a non-finite reference force.
    pub fn new(
        params: ImpedanceParams,
        contact: ContactConfig,
        reference_force_n: f64,
        x0_mm: f64,
    ) -> Result<Self, ConfigError> {
        let config = AxisConfig {
            impedance: params,
            contact,
            force_filter: Iir::identity(),
            adaptation: AdaptationMode::Off,
            reference_force_n,
            ..AxisConfig::thesis_sec4()
        };
        Ok(Self(AxisController::new(config, x0_mm)?))
    }

    /// Change M, B, K online (bumpless).
    pub fn set_impedance(&mut self, params: ImpedanceParams) {
        self.0.set_impedance(params);
    }

    /// The underlying axis (its snapshot: [`AxisController::last_state`]).
    #[must_use]
    pub const fn axis(&self) -> &AxisController {
        &self.0
    }
}

impl ForceLaw for ImpedanceLaw {
    fn step(&mut self, input: &LawInput) -> LawStep {
        ForceLaw::step(&mut self.0, input)
    }

    fn in_contact(&self) -> bool {
        self.0.in_contact()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Fault;

    fn input(force_n: f64, x_desired_mm: f64) -> LawInput {
        LawInput {
            force_n,
            reference_force_n: 10.0,
            x_desired_mm,
            dt_s: 0.01,
        }
    }

    #[test]
    fn the_adaptive_law_through_the_trait_is_step_tracking() {
        let mut a = AxisController::new(AxisConfig::thesis_sec4(), 25.0).unwrap();
        let mut b = a;
        let mut was = false;
        for n in 0..400 {
            let xd = 25.0 + 0.2 * f64::from(n);
            let f = if xd > 30.0 { 64.0 * (xd - 30.0) } else { 0.0 };
            let s = ForceLaw::step(&mut a, &input(f, xd));
            let r = b.step_tracking(f, xd, 0.01);
            assert_eq!(s.xc_mm.to_bits(), r.xc_mm.to_bits());
            assert_eq!(s.in_contact, r.in_contact);
            assert_eq!(s.event, event(was, r.in_contact));
            was = r.in_contact;
        }
        assert!(ForceLaw::in_contact(&a));
    }

    #[test]
    fn events_are_reported_once() {
        let mut a = AxisController::new(AxisConfig::thesis_sec4(), 25.0).unwrap();
        let made = (0..10)
            .map(|n| ForceLaw::step(&mut a, &input(if n >= 5 { 3.0 } else { 0.0 }, 25.0)).event)
            .filter(|e| *e == ContactEvent::Made)
            .count();
        assert_eq!(made, 1);
        let mut p = PidLaw::new(PidGains::new(0.01, 0.0, 0.0, 1.0, 0.0).unwrap(), 1.0, 0.0);
        let ev: [ContactEvent; 3] = core::array::from_fn(|n| {
            p.step(&input(if n >= 1 { 2.0 } else { 0.0 }, 1.0 + n as f64))
                .event
        });
        assert_eq!(
            ev,
            [ContactEvent::None, ContactEvent::Made, ContactEvent::None]
        );
    }

    #[test]
    fn pid_law_holds_the_previous_desired_point_at_contact() {
        let g = PidGains::new(0.1, 0.0, 0.0, 10.0, 0.0).unwrap();
        let mut p = PidLaw::new(g, 1.0, 5.0);
        assert_eq!(p.step(&input(0.0, 6.0)).xc_mm, 6.0); // free motion: XC = XD
        // contact in this step: XD held at 6, XC = 6 + 0.1 (10 − 2)
        let s = p.step(&input(2.0, 7.0));
        assert_eq!(s.x_desired_mm, 6.0);
        assert!((s.xc_mm - 6.8).abs() < 1e-12);
        assert_eq!(p.step(&input(1.0, 8.0)).x_desired_mm, 6.0);
        // a NaN force is a rejected step holding XC
        let r = p.step(&input(f64::NAN, 9.0));
        assert!(r.rejected && r.faults.contains(Fault::NonFiniteForce));
        assert!((r.xc_mm - 6.9).abs() < 1e-12);
    }

    #[test]
    fn impedance_law_settles_at_its_steady_state_without_adaptation() {
        // spring 64 N/mm at 30 mm, desired point held at 30.5 mm: (3.6) F·(1/k + 1/kE) = fR + k·0.5
        let mut law =
            ImpedanceLaw::new(ImpedanceParams::THESIS, ContactConfig::DEFAULT, 10.0, 29.0).unwrap();
        let mut x = 29.0;
        for n in 0..20_000 {
            let xd = (29.0 + 0.001 * f64::from(n)).min(30.5);
            let f = if x > 30.0 { 64.0 * (x - 30.0) } else { 0.0 };
            x = law
                .step(&LawInput {
                    dt_s: 0.001,
                    ..input(f, xd)
                })
                .xc_mm;
        }
        let (k, ke) = (10.0, 64.0);
        let f_expected = (10.0 + k * 0.5) / (1.0 + k / ke);
        assert!(law.in_contact());
        assert!((64.0 * (x - 30.0) - f_expected).abs() < 1e-3);
        // the adaptive law would have gone to fR = 10 N instead
        assert!((f_expected - 10.0).abs() > 1.0);
    }
}
