//! One Cartesian axis of the adaptive impedance controller: force filter, contact detection,
//! reference model, adaptive laws and impedance filter (Fig. 3.4).

use crate::adaptive::{AdaptiveIntegrals, AdaptiveLaw, AdaptiveOutput, MracConfig};
use crate::contact::{ContactConfig, ContactDetector, ContactEvent};
use crate::error::{ConfigError, Fault, FaultFlags, Param, finite};
use crate::iir::{Iir, MAX_ORDER};
use crate::impact::{ImpactCompensation, ImpactCompensator};
use crate::impedance::{Discretisation, ImpedanceFilter, ImpedanceParams, check_dt};
use crate::reference::ReferenceModel;

/// Whether the adaptive laws run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AdaptationMode {
    /// MRAC (3.8)/(3.38): `xR = f + kp e + kd ė`, `f(0)` latched at the contact position.
    #[default]
    Adaptive,
    /// Plain impedance control (3.1): `xR` is the desired trajectory; steady state (3.6).
    Off,
}

/// What the impedance filter does before contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FreeMotion {
    /// `XC = XR` exactly (§3.1: "in free motion XC equals XR"); the filter starts at contact
    /// from the current `XC` with zero velocity.
    #[default]
    TrackReference,
    /// The filter (3.1) runs in free motion too (`E = fR` offsets `XC` by `fR/k`).
    Filter,
}

/// How the reference model reacts when `fR` is changed in contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ReferenceChange {
    /// Shift `em` by the change of `fR`, so `ε` stays continuous and the force moves to the
    /// new reference along the model's second-order course (project choice; the thesis is
    /// silent).
    #[default]
    Shift,
    /// Leave `em` alone: `ε` jumps by the change and the adaptation absorbs it.
    Step,
}

/// Everything one axis needs. All parts are validated types except `reference_force_n`,
/// checked by [`AxisController::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisConfig {
    /// Impedance M, B, K (3.1).
    pub impedance: ImpedanceParams,
    /// Discretisation of the impedance filter.
    pub impedance_method: Discretisation,
    /// Discretisation of the reference model.
    pub reference_method: Discretisation,
    /// MRAC gains, reference model, bounds.
    pub mrac: MracConfig,
    /// Contact detector.
    pub contact: ContactConfig,
    /// Force filter applied to the measured force ([`Iir::identity`] for none).
    pub force_filter: Iir,
    /// Adaptive or plain impedance control.
    pub adaptation: AdaptationMode,
    /// Free-motion behaviour of the impedance filter.
    pub free_motion: FreeMotion,
    /// Reaction of the reference model to an `fR` change in contact.
    pub reference_change: ReferenceChange,
    /// Reference force `fR`, N.
    pub reference_force_n: f64,
    /// Impact compensation ([`ImpactCompensation::Off`] in every thesis preset).
    pub impact: ImpactCompensation,
}

impl AxisConfig {
    /// §4 simulation: impedance (1, 6.32, 10), §4 gains, `ζ = 1`, `ω = 20 rad/s`, `fR = 10 N`,
    /// no force filter, Euler discretisation.
    #[must_use]
    pub fn thesis_sec4() -> Self {
        Self {
            impedance: ImpedanceParams::THESIS,
            impedance_method: Discretisation::Euler,
            reference_method: Discretisation::Euler,
            mrac: MracConfig::THESIS_SEC4,
            contact: ContactConfig::DEFAULT,
            force_filter: Iir::identity(),
            adaptation: AdaptationMode::Adaptive,
            free_motion: FreeMotion::TrackReference,
            reference_change: ReferenceChange::Shift,
            reference_force_n: 10.0,
            impact: ImpactCompensation::Off,
        }
    }

    /// §5.1 (z axis at 204 Hz): as [`Self::thesis_sec4`] with the printed filter (5.1).
    #[must_use]
    pub fn thesis_sec5_1() -> Self {
        Self {
            force_filter: Iir::thesis_5_1(),
            ..Self::thesis_sec4()
        }
    }

    /// §5.2 (one of x, y, z at 120 Hz): §5.2 gains, `ζ = 1`, `ω = 10 rad/s`, printed filter
    /// (5.2), `fR = 40 N`.
    #[must_use]
    pub fn thesis_sec5_2() -> Self {
        Self {
            mrac: MracConfig::THESIS_SEC5_2,
            force_filter: Iir::thesis_5_2(),
            reference_force_n: 40.0,
            ..Self::thesis_sec4()
        }
    }
}

/// Snapshot of one axis after a step (`#[repr(C)]`, plain data, for records and plots).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AxisState {
    /// Control trajectory `XC` for the position loop, mm. Always finite.
    pub xc_mm: f64,
    /// Its rate `ẊC` (the impedance filter's velocity state; 0 while tracking in free
    /// motion), mm/s.
    pub xc_velocity_mm_s: f64,
    /// Adaptive reference `xR` (3.8), mm.
    pub x_ref_mm: f64,
    /// Desired free-motion trajectory, mm.
    pub x_desired_mm: f64,
    /// `f(0)`: desired trajectory in free motion, contact position in contact, mm.
    pub f0_mm: f64,
    /// Measured force before the filter, N.
    pub force_raw_n: f64,
    /// Filtered force `F`, N (with impact compensation on: minus the predicted impact
    /// transient, i.e. the force the laws see).
    pub force_n: f64,
    /// Reference force `fR`, N.
    pub reference_force_n: f64,
    /// Force error `e = fR − F` (3.3), N.
    pub e_n: f64,
    /// `ė`, N/s (from the measured force: `−Ḟ`).
    pub e_dot_n_s: f64,
    /// Reference-model output `em`, N.
    pub em_n: f64,
    /// `ėm`, N/s.
    pub em_dot_n_s: f64,
    /// `q = wp (e − em) + wd (ė − ėm)`, N.
    pub q_n: f64,
    /// Adaptive `f(t)`, mm.
    pub f_mm: f64,
    /// Adaptive `kp(t)`, mm/N.
    pub kp_mm_per_n: f64,
    /// Adaptive `kd(t)`, mm·s/N.
    pub kd_mm_s_per_n: f64,
    /// Whether the axis is in contact.
    pub in_contact: bool,
    /// Whether this step was rejected (fault) and the previous output held.
    pub rejected: bool,
    /// Latched faults.
    pub faults: FaultFlags,
}

/// One axis of the adaptive impedance force controller.
///
/// Per step: filter the force, `e = fR − F`, `ė = −Ḟ` (backward difference of the filtered
/// force, so `fR` steps give no derivative kick), contact detection; at contact `f(0)` is
/// latched at the current `XC`, the impedance filter's velocity is reset and the reference
/// model starts from `em = fR, ėm = 0` (with `ė = 0` in that sample, the initial condition the
/// velocity reset establishes); then the reference model, the laws (3.38) with the derived sign
/// and the impedance filter (3.1) produce `XC`.
///
/// With [`ContactLatch::Rearm`](crate::ContactLatch::Rearm), losing contact returns the axis
/// to free motion: the integrals are cleared and `XC` follows the desired trajectory again from
/// the next sample (the caller should let that trajectory start at the last `XC`).
///
/// A non-finite force or `dt`, or `dt ≤ 0`, latches a fault flag, integrates nothing and
/// returns the previous snapshot (marked `rejected`). Faults stay latched until
/// [`Self::clear_faults`]; later valid samples are processed normally.
///
/// ```
/// use mrac::{AxisConfig, AxisController, Discretisation};
/// // ideal position loop against a spring surface at 30 mm with kE = 64 N/mm (§4)
/// let mut cfg = AxisConfig::thesis_sec4();
/// cfg.impedance_method = Discretisation::ExactZoh;
/// let mut axis = AxisController::new(cfg, 25.0).unwrap();
/// let (k_e, x_e, dt) = (64.0, 30.0, 1e-3);
/// let mut x = 25.0;
/// for n in 0..30_000 {
///     let force = if x > x_e { k_e * (x - x_e) } else { 0.0 };
///     let x_desired = 25.0 + 20.0 * dt * f64::from(n); // approach at 20 mm/s
///     let s = axis.step_tracking(force, x_desired, dt);
///     x = s.xc_mm;
/// }
/// let s = axis.state();
/// assert!((s.f_mm - (x_e + 10.0 / k_e)).abs() < 0.01); // (3.7)
/// assert!(s.e_n.abs() < 0.05);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisController {
    config: AxisConfig,
    impedance: ImpedanceFilter,
    reference: ReferenceModel,
    law: AdaptiveLaw,
    detector: ContactDetector,
    force_filter: Iir,
    x_desired_mm: f64,
    f0_mm: f64,
    prev_force_n: f64,
    primed: bool,
    inv_dt_cache: (f64, f64),
    faults: FaultFlags,
    last: AxisState,
    impact: Option<ImpactCompensator>,
    /// Rate of `XC` in the last free-motion sample (the approach speed at contact), mm/s.
    xc_rate_mm_s: f64,
}

impl AxisController {
    /// A controller at rest in free motion at `x0_mm` (also the initial desired position).
    ///
    /// # Errors
    /// [`ConfigError`] for a non-finite `reference_force_n` ([`Param::ReferenceForce`]) or
    /// invalid reference-model parameters.
    pub fn new(config: AxisConfig, x0_mm: f64) -> Result<Self, ConfigError> {
        finite(Param::ReferenceForce, config.reference_force_n)?;
        let x0 = if x0_mm.is_finite() { x0_mm } else { 0.0 };
        let reference = ReferenceModel::new(
            config.mrac.zeta(),
            config.mrac.omega_rad_s(),
            config.reference_method,
        )?;
        let last = AxisState {
            xc_mm: x0,
            x_ref_mm: x0,
            x_desired_mm: x0,
            f0_mm: x0,
            reference_force_n: config.reference_force_n,
            e_n: config.reference_force_n,
            em_n: config.reference_force_n,
            f_mm: x0,
            kp_mm_per_n: config.mrac.kp0_mm_per_n(),
            kd_mm_s_per_n: config.mrac.kd0_mm_s_per_n(),
            ..AxisState::default()
        };
        let mut force_filter = config.force_filter;
        force_filter.reset();
        Ok(Self {
            config,
            impedance: ImpedanceFilter::new(config.impedance, config.impedance_method, x0),
            reference,
            law: AdaptiveLaw::new(config.mrac),
            detector: ContactDetector::new(config.contact),
            force_filter,
            x_desired_mm: x0,
            f0_mm: x0,
            prev_force_n: 0.0,
            primed: false,
            inv_dt_cache: (1.0, 1.0),
            faults: FaultFlags::NONE,
            last,
            impact: match config.impact {
                ImpactCompensation::Off => None,
                ImpactCompensation::On(c) => Some(ImpactCompensator::new(c)),
            },
            xc_rate_mm_s: 0.0,
        })
    }

    /// The configuration (with the latest online changes).
    #[must_use]
    pub const fn config(&self) -> &AxisConfig {
        &self.config
    }

    /// The last snapshot.
    #[must_use]
    pub const fn state(&self) -> AxisState {
        self.last
    }

    /// The last snapshot, by reference (no copy).
    #[must_use]
    pub const fn last_state(&self) -> &AxisState {
        &self.last
    }

    /// Latched faults.
    #[must_use]
    pub const fn faults(&self) -> FaultFlags {
        self.faults
    }

    /// Clear the latched faults.
    pub fn clear_faults(&mut self) {
        self.faults = FaultFlags::NONE;
        self.last.faults = FaultFlags::NONE;
    }

    /// Whether in contact.
    #[must_use]
    pub const fn in_contact(&self) -> bool {
        self.detector.in_contact()
    }

    /// The impact transient subtracted in the last step, N (0 when off or idle).
    #[must_use]
    pub fn impact_prediction_n(&self) -> f64 {
        self.impact
            .as_ref()
            .filter(|c| c.is_active())
            .map_or(0.0, ImpactCompensator::last_prediction_n)
    }

    /// The adaptive integrals.
    #[must_use]
    pub const fn integrals(&self) -> AdaptiveIntegrals {
        self.law.integrals()
    }

    /// The desired free-motion trajectory point, mm (the last one set).
    #[must_use]
    pub const fn desired_position_mm(&self) -> f64 {
        self.x_desired_mm
    }

    /// Set the desired free-motion trajectory point, mm (used by [`Self::step`]).
    ///
    /// # Errors
    /// [`Fault::NonFiniteSetpoint`] (also latched) if not finite; the old value is kept.
    pub fn set_desired_position_mm(&mut self, x_desired_mm: f64) -> Result<(), Fault> {
        if x_desired_mm.is_finite() {
            self.x_desired_mm = x_desired_mm;
            Ok(())
        } else {
            self.fault(Fault::NonFiniteSetpoint);
            Err(Fault::NonFiniteSetpoint)
        }
    }

    /// Change the reference force online (e.g. 10 → 5 → 12 N, Fig. 5.4). In contact the
    /// reference model reacts per [`ReferenceChange`].
    ///
    /// # Errors
    /// [`Fault::NonFiniteSetpoint`] (also latched) if not finite; the old value is kept.
    pub fn set_reference_force_n(&mut self, reference_force_n: f64) -> Result<(), Fault> {
        if !reference_force_n.is_finite() {
            self.fault(Fault::NonFiniteSetpoint);
            return Err(Fault::NonFiniteSetpoint);
        }
        let delta = reference_force_n - self.config.reference_force_n;
        if self.reference.is_active() && self.config.reference_change == ReferenceChange::Shift {
            self.reference.shift(delta);
        }
        self.config.reference_force_n = reference_force_n;
        Ok(())
    }

    /// Change M, B, K online (bumpless: `XC`, `ẊC` continuous).
    pub fn set_impedance(&mut self, params: ImpedanceParams) {
        self.config.impedance = params;
        self.impedance.set_params(params);
    }

    /// Change the MRAC configuration online (integrals kept; the reference model's `ζ`, `ω`
    /// change, its state is kept).
    pub fn set_mrac(&mut self, mrac: MracConfig) {
        self.config.mrac = mrac;
        self.law.set_config(mrac);
        if let Ok(mut r) = ReferenceModel::new(
            mrac.zeta(),
            mrac.omega_rad_s(),
            self.config.reference_method,
        ) {
            if self.reference.is_active() {
                r.start_contact(self.reference.em_n());
                // keep ėm as well
                r.set_rate(self.reference.em_dot_n_s());
            } else {
                r.follow(self.reference.em_n(), self.reference.em_dot_n_s());
            }
            self.reference = r;
        }
    }

    /// Back to free motion at `x0_mm` with zero integrals, filters reset, faults kept.
    pub fn reset(&mut self, x0_mm: f64) {
        let faults = self.faults;
        if let Ok(mut c) = Self::new(self.config, x0_mm) {
            c.faults = faults;
            c.last.faults = faults;
            *self = c;
        }
    }

    /// One step with the stored desired position: measured force (N) and time step (s).
    pub fn step(&mut self, force_n: f64, dt_s: f64) -> AxisState {
        self.advance(force_n, dt_s, None);
        self.last
    }

    /// One step with a new desired free-motion position `x_desired_mm`.
    pub fn step_tracking(&mut self, force_n: f64, x_desired_mm: f64, dt_s: f64) -> AxisState {
        if self.set_desired_position_mm(x_desired_mm).is_err() {
            self.reject();
        } else {
            self.advance(force_n, dt_s, None);
        }
        self.last
    }

    /// One step with the contact state given from outside (e.g. a common contact decision of
    /// a Cartesian controller) instead of this axis's own detector.
    pub fn step_with_contact(&mut self, force_n: f64, dt_s: f64, in_contact: bool) -> AxisState {
        self.advance(force_n, dt_s, Some(in_contact));
        self.last
    }

    /// Latch `f` (also in the held snapshot).
    pub(crate) fn fault(&mut self, f: Fault) {
        self.faults.set(f);
        self.last.faults = self.faults;
    }

    /// Mark the held snapshot as rejected (output unchanged).
    pub(crate) fn reject(&mut self) {
        self.last.rejected = true;
        self.last.faults = self.faults;
    }

    /// One step; the result is in `self.last`. The order of the stages is Fig. 3.4's: force
    /// filter (and impact compensation) → `e`, `ė` (3.3) → contact → reference model
    /// (3.10)–(3.11) → adaptive laws (3.38) → impedance filter (3.1) → snapshot; a step that
    /// produces a non-finite value is rolled back.
    pub(crate) fn advance(&mut self, force_raw_n: f64, dt_s: f64, contact: Option<bool>) {
        if !force_raw_n.is_finite() {
            self.fault(Fault::NonFiniteForce);
            self.reject();
            return;
        }
        if let Err(f) = check_dt(dt_s) {
            self.fault(f);
            self.reject();
            return;
        }
        // save what the step mutates, to restore on a numerical blow-up
        let saved = self.save();
        let fr = self.config.reference_force_n;
        let (force_measured, force) = self.measure(force_raw_n, dt_s);
        let e = fr - force;
        if dt_s.to_bits() != self.inv_dt_cache.0.to_bits() {
            self.inv_dt_cache = (dt_s, 1.0 / dt_s);
        }
        let mut e_dot = if self.primed {
            -(force - self.prev_force_n) * self.inv_dt_cache.1
        } else {
            0.0
        };
        let event = match contact {
            None => self.detector.update(force_measured),
            Some(c) => self.detector.set_in_contact(c),
        };
        let prev_xc = self.last.xc_mm;
        if self.on_contact_event(event, prev_xc, fr) {
            e_dot = 0.0;
        }
        let in_contact = self.detector.in_contact();
        let mut step_ok = true;
        let (em, em_dot) = if in_contact {
            if event != ContactEvent::Made {
                step_ok &= self.reference.step(dt_s).is_ok();
            }
            (self.reference.em_n(), self.reference.em_dot_n_s())
        } else {
            self.reference.follow(e, e_dot);
            self.f0_mm = self.x_desired_mm;
            (e, e_dot)
        };
        let out = self.adapt(in_contact, e, e_dot, em, em_dot, dt_s);
        let xc = if in_contact || self.config.free_motion == FreeMotion::Filter {
            match self.impedance.step(e, out.x_ref_mm, dt_s) {
                Ok(x) => x,
                Err(_) => {
                    step_ok = false;
                    f64::NAN
                }
            }
        } else {
            self.impedance.set_state(out.x_ref_mm, 0.0);
            out.x_ref_mm
        };
        let all_finite = step_ok
            && xc.is_finite()
            && out.x_ref_mm.is_finite()
            && out.f_mm.is_finite()
            && out.kp_mm_per_n.is_finite()
            && out.kd_mm_s_per_n.is_finite()
            && out.q_n.is_finite()
            && e_dot.is_finite()
            && force.is_finite();
        if !all_finite {
            self.restore(saved);
            return;
        }
        self.prev_force_n = force;
        self.primed = true;
        if self.impact.is_some() && !in_contact {
            self.xc_rate_mm_s = (xc - prev_xc) * self.inv_dt_cache.1;
        }
        self.last = AxisState {
            xc_mm: xc,
            xc_velocity_mm_s: self.impedance.velocity_mm_s(),
            x_ref_mm: out.x_ref_mm,
            x_desired_mm: self.x_desired_mm,
            f0_mm: self.f0_mm,
            force_raw_n,
            force_n: force,
            reference_force_n: fr,
            e_n: e,
            e_dot_n_s: e_dot,
            em_n: em,
            em_dot_n_s: em_dot,
            q_n: out.q_n,
            f_mm: out.f_mm,
            kp_mm_per_n: out.kp_mm_per_n,
            kd_mm_s_per_n: out.kd_mm_s_per_n,
            in_contact,
            rejected: false,
            faults: self.faults,
        };
    }

    /// The state a step mutates (restored by [`Self::restore`] after a numerical blow-up).
    fn save(&self) -> Saved {
        Saved {
            filter: self.force_filter.state(),
            impedance: (self.impedance.position_mm(), self.impedance.velocity_mm_s()),
            reference: self.reference.raw_state(),
            integrals: self.law.integrals(),
            contact: self.detector.in_contact(),
            impact: self.impact,
        }
    }

    /// Rolls a step back to `saved`, latches [`Fault::NonFiniteState`] and holds the snapshot.
    fn restore(&mut self, saved: Saved) {
        self.force_filter.set_state(saved.filter);
        self.impedance
            .set_state(saved.impedance.0, saved.impedance.1);
        self.reference.set_raw_state(saved.reference);
        self.law.set_integrals(saved.integrals);
        self.detector.set_in_contact(saved.contact);
        self.f0_mm = self.last.f0_mm;
        self.impact = saved.impact;
        self.fault(Fault::NonFiniteState);
        self.reject();
    }

    /// The force filter, then (when on) impact compensation: `(measured, seen by the laws)`,
    /// N. Contact is decided on the measured force.
    fn measure(&mut self, force_raw_n: f64, dt_s: f64) -> (f64, f64) {
        let force_measured = self.force_filter.step(force_raw_n);
        // impact compensation: the laws see the measured force minus the predicted transient;
        // contact is still decided on the measured force
        let mut force = force_measured;
        if let Some(c) = self.impact.as_mut() {
            match c.next(dt_s) {
                Ok(p) => force = force_measured - p,
                Err(f) => {
                    self.faults.set(f);
                }
            }
        }
        (force_measured, force)
    }

    /// At contact: `f(0)` latched at the last `XC`, the impedance filter at rest there, the
    /// reference model from `em = fR, ėm = 0`, integrals cleared, the impact compensator
    /// triggered with the approach speed; at a loss of contact the integrals are cleared.
    /// Returns `true` at contact (`ė = 0` in that sample).
    fn on_contact_event(&mut self, event: ContactEvent, prev_xc: f64, fr: f64) -> bool {
        match event {
            ContactEvent::Made => {
                self.f0_mm = prev_xc;
                self.impedance.reset(prev_xc);
                self.reference.start_contact(fr);
                self.law.reset();
                if let Some(c) = self.impact.as_mut() {
                    if let Err(f) = c.trigger(self.xc_rate_mm_s) {
                        self.faults.set(f);
                    }
                }
                true
            }
            ContactEvent::Lost => {
                self.law.reset();
                if let Some(c) = self.impact.as_mut() {
                    c.reset();
                }
                false
            }
            ContactEvent::None => false,
        }
    }

    /// The adaptive reference (3.8) with the laws (3.38) in contact; in free motion the laws
    /// are only evaluated (nothing integrated). With [`AdaptationMode::Off`] the reference is
    /// the desired trajectory (plain impedance control).
    fn adapt(
        &mut self,
        in_contact: bool,
        e: f64,
        e_dot: f64,
        em: f64,
        em_dot: f64,
        dt_s: f64,
    ) -> AdaptiveOutput {
        match (in_contact, self.config.adaptation) {
            (true, AdaptationMode::Adaptive) => {
                self.law.step(self.f0_mm, e, e_dot, em, em_dot, dt_s)
            }
            (true, AdaptationMode::Off) => AdaptiveOutput {
                q_n: self.law.q_n(e, e_dot, em, em_dot),
                f_mm: self.x_desired_mm,
                kp_mm_per_n: self.config.mrac.kp0_mm_per_n(),
                kd_mm_s_per_n: self.config.mrac.kd0_mm_s_per_n(),
                x_ref_mm: self.x_desired_mm,
            },
            (false, _) => self.law.evaluate(self.f0_mm, e, e_dot, em, em_dot),
        }
    }
}

/// What one step mutates, saved for the rollback of a non-finite step.
#[derive(Debug, Clone, Copy)]
struct Saved {
    filter: [f64; MAX_ORDER],
    impedance: (f64, f64),
    reference: (f64, f64, bool),
    integrals: AdaptiveIntegrals,
    contact: bool,
    impact: Option<ImpactCompensator>,
}
