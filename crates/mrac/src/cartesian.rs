//! The §5.2 three-axis force controller: one adaptive impedance axis (Fig. 3.4: (3.1), (3.8),
//! (3.10)–(3.11), (3.38)) per Cartesian axis, and the lateral law of the x, y axes.
//!
//! Two lateral laws ([`LateralLaw`]), both the thesis's §5.2 experiments:
//! - [`LateralLaw::Adaptive`] — holding a force vector (Fig. 5.6): x and y are adaptive axes like
//!   z, their contact decided per [`CartesianContact`] (z's detector for all three by default);
//! - [`LateralLaw::PathImpedance`] — pressing while moving along a path (Figs. 5.5, 5.7–5.9): z
//!   stays adaptive, x and y run the impedance (3.1) around the path point, `XC = x_path + XP`
//!   (§3: `XC = XR + XP`), in z's contact only; at the first contact the x, y desired position
//!   is held until the caller supplies path points ([`CartesianForceController::step_along_path`]).
//!
//! The firmware's 3-axis mode (`firmware::Force3Axis`) and the Python class
//! `irb6.CartesianForceController` both run this code; the path *generation* (when the slide
//! starts, the profile along the line or circle) belongs to the caller.

use crate::axis::{AxisConfig, AxisController, AxisState};
use crate::error::{ConfigError, Fault, FaultFlags};
use crate::impedance::{Discretisation, ImpedanceFilter, ImpedanceParams};

/// A Cartesian axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// x.
    X = 0,
    /// y.
    Y = 1,
    /// z.
    Z = 2,
}

/// How the three axes decide contact (with [`LateralLaw::Adaptive`]; the path-impedance law
/// always uses z's decision).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CartesianContact {
    /// Each axis uses its own detector on its own force.
    PerAxis,
    /// The named axis's detector decides for all three (e.g. z when pressing on a table: x
    /// and y then regulate friction forces from the same instant).
    #[default]
    CommonZ,
}

/// What the lateral axes x and y do (§5.2).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum LateralLaw {
    /// x and y are adaptive impedance axes like z (each an [`AxisController`] with its own
    /// configuration: MRAC (3.8)/(3.38) or plain impedance), contact per
    /// [`CartesianContact`]. Fig. 5.6: hold `fR = (10, 10, −40) N`.
    #[default]
    Adaptive,
    /// Along a path (Figs. 5.5, 5.7–5.9): x and y run the impedance (3.1) around the path
    /// point, `XC = x_path + XP` with `M ẌP + B ẊP + K XP = E`, `E = fR − F` (`fR` from the
    /// axis's `reference_force_n`), stepped only while z is in contact (`XP = 0` before). The
    /// base point is the desired position before contact, the desired position of the first
    /// contact sample after it (the hold), and the caller's path point once it supplies one.
    /// The x, y [`AxisController`]s only carry the configuration (`fR`, online changes).
    PathImpedance {
        /// Lateral impedance M, B, K (both axes; change online with
        /// [`CartesianForceController::set_impedance`]).
        impedance: ImpedanceParams,
        /// Discretisation of the lateral filters (the thesis: Euler).
        method: Discretisation,
    },
}

/// Snapshot of the three axes after a step (`#[repr(C)]`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CartesianState {
    /// x, y, z.
    pub axes: [AxisState; 3],
}

impl CartesianState {
    /// Control trajectory `XC = (x, y, z)`, mm.
    #[must_use]
    pub fn xc_mm(&self) -> [f64; 3] {
        [self.axes[0].xc_mm, self.axes[1].xc_mm, self.axes[2].xc_mm]
    }

    /// Union of the latched faults of the three axes.
    #[must_use]
    pub fn faults(&self) -> FaultFlags {
        FaultFlags(self.axes[0].faults.0 | self.axes[1].faults.0 | self.axes[2].faults.0)
    }

    /// Whether any axis rejected this step (fault; its previous output held).
    #[must_use]
    pub fn rejected(&self) -> bool {
        self.axes.iter().any(|a| a.rejected)
    }
}

/// The lateral impedance filters of [`LateralLaw::PathImpedance`] and their state.
#[derive(Debug, Clone, Copy, PartialEq)]
struct PathImpedance {
    filters: [ImpedanceFilter; 2],
    /// The x, y desired position of the first contact sample, mm.
    hold_xy_mm: Option<[f64; 2]>,
    /// The last x, y snapshots.
    last: [AxisState; 2],
}

/// Three axis controllers with per-axis parameters and a [`LateralLaw`] (§5.2).
///
/// A non-finite force component, desired position or a bad `dt` rejects the whole vector: all
/// three axes hold their previous output and latch the fault, so the commanded `XC` stays
/// consistent.
///
/// ```
/// use mrac::{AxisConfig, CartesianContact, CartesianForceController};
/// let cfg = AxisConfig::thesis_sec5_2();
/// let mut c = CartesianForceController::new([cfg; 3], [0.0, 0.0, 0.0], CartesianContact::PerAxis).unwrap();
/// c.set_reference_forces_n([10.0, 10.0, -40.0]).unwrap(); // Fig. 5.6
/// let s = c.step([0.0, 0.0, 0.0], 1.0 / 120.0);
/// assert!(!s.axes[2].in_contact);
/// ```
///
/// Along a path (the lateral impedance around the path point, z adaptive):
///
/// ```
/// use mrac::{AxisConfig, CartesianContact, CartesianForceController, Discretisation};
/// use mrac::{ImpedanceParams, LateralLaw};
/// let law = LateralLaw::PathImpedance {
///     impedance: ImpedanceParams::THESIS,
///     method: Discretisation::Euler,
/// };
/// let mut cfg = [AxisConfig::thesis_sec5_2(); 3];
/// cfg[2].reference_force_n = -40.0;
/// let mut c = CartesianForceController::with_lateral_law(
///     cfg, [0.0, 0.0, 10.0], CartesianContact::CommonZ, law).unwrap();
/// // free motion: XC follows the desired position, the path-point callback is not asked
/// let s = c.step_along_path([0.0; 3], [1.0, 2.0, 9.0], 1.0 / 120.0, |_| unreachable!());
/// assert_eq!(s.xc_mm()[..2], [1.0, 2.0]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CartesianForceController {
    axes: [AxisController; 3],
    contact: CartesianContact,
    law: LateralLaw,
    /// `Some` with [`LateralLaw::PathImpedance`].
    path: Option<PathImpedance>,
}

impl CartesianForceController {
    /// Three axes with their own configurations, at rest at `x0_mm`, x and y adaptive
    /// ([`LateralLaw::Adaptive`]).
    ///
    /// # Errors
    /// The first axis's [`ConfigError`].
    pub fn new(
        configs: [AxisConfig; 3],
        x0_mm: [f64; 3],
        contact: CartesianContact,
    ) -> Result<Self, ConfigError> {
        Self::with_lateral_law(configs, x0_mm, contact, LateralLaw::Adaptive)
    }

    /// Three axes with their own configurations, at rest at `x0_mm`, with the lateral law
    /// `law` (the lateral impedance filters start at rest at 0: `XP = 0`).
    ///
    /// # Errors
    /// The first axis's [`ConfigError`].
    pub fn with_lateral_law(
        configs: [AxisConfig; 3],
        x0_mm: [f64; 3],
        contact: CartesianContact,
        law: LateralLaw,
    ) -> Result<Self, ConfigError> {
        let axes = [
            AxisController::new(configs[0], x0_mm[0])?,
            AxisController::new(configs[1], x0_mm[1])?,
            AxisController::new(configs[2], x0_mm[2])?,
        ];
        let path = match law {
            LateralLaw::Adaptive => None,
            LateralLaw::PathImpedance { impedance, method } => {
                let filter = ImpedanceFilter::new(impedance, method, 0.0);
                Some(PathImpedance {
                    filters: [filter; 2],
                    hold_xy_mm: None,
                    last: [axes[0].state(), axes[1].state()],
                })
            }
        };
        Ok(Self {
            axes,
            contact,
            law,
            path,
        })
    }

    /// One axis (with [`LateralLaw::PathImpedance`], x and y carry only the configuration).
    #[must_use]
    pub const fn axis(&self, axis: Axis) -> &AxisController {
        &self.axes[axis as usize]
    }

    /// One axis, mutable (online parameter changes; for the impedance use
    /// [`Self::set_impedance`], which also reaches the lateral filters).
    pub fn axis_mut(&mut self, axis: Axis) -> &mut AxisController {
        &mut self.axes[axis as usize]
    }

    /// The lateral law given at construction.
    #[must_use]
    pub const fn lateral_law(&self) -> LateralLaw {
        self.law
    }

    /// With [`LateralLaw::PathImpedance`]: the x, y point held since the first contact, mm
    /// (`None` before contact and with [`LateralLaw::Adaptive`]).
    #[must_use]
    pub fn hold_xy_mm(&self) -> Option<[f64; 2]> {
        self.path.as_ref().and_then(|p| p.hold_xy_mm)
    }

    /// The last snapshot of one axis, by reference (no copy).
    #[must_use]
    pub fn axis_state(&self, axis: Axis) -> &AxisState {
        let k = axis as usize;
        match self.path.as_ref().and_then(|p| p.last.get(k)) {
            Some(s) => s,
            None => self.axes[k].last_state(),
        }
    }

    /// The last snapshot.
    #[must_use]
    #[inline]
    pub fn state(&self) -> CartesianState {
        match &self.path {
            None => CartesianState {
                axes: [
                    self.axes[0].state(),
                    self.axes[1].state(),
                    self.axes[2].state(),
                ],
            },
            Some(p) => CartesianState {
                axes: [p.last[0], p.last[1], self.axes[2].state()],
            },
        }
    }

    /// Change the reference force vector online, N.
    ///
    /// # Errors
    /// [`Fault::NonFiniteSetpoint`] if any component is not finite (nothing changed).
    pub fn set_reference_forces_n(&mut self, forces_n: [f64; 3]) -> Result<(), Fault> {
        if forces_n.iter().any(|f| !f.is_finite()) {
            return Err(Fault::NonFiniteSetpoint);
        }
        for (a, f) in self.axes.iter_mut().zip(forces_n) {
            a.set_reference_force_n(f)?;
        }
        Ok(())
    }

    /// Change one axis's impedance M, B, K online (bumpless); with
    /// [`LateralLaw::PathImpedance`] also the lateral filter of x or y.
    pub fn set_impedance(&mut self, axis: Axis, params: ImpedanceParams) {
        let k = axis as usize;
        self.axes[k].set_impedance(params);
        if let Some(f) = self.path.as_mut().and_then(|p| p.filters.get_mut(k)) {
            f.set_params(params);
        }
    }

    /// Set the desired free-motion position, mm.
    ///
    /// # Errors
    /// [`Fault::NonFiniteSetpoint`] if any component is not finite (nothing changed).
    pub fn set_desired_position_mm(&mut self, x_mm: [f64; 3]) -> Result<(), Fault> {
        if x_mm.iter().any(|x| !x.is_finite()) {
            return Err(Fault::NonFiniteSetpoint);
        }
        for (a, x) in self.axes.iter_mut().zip(x_mm) {
            a.set_desired_position_mm(x)?;
        }
        Ok(())
    }

    /// Clear latched faults of all axes.
    pub fn clear_faults(&mut self) {
        for a in &mut self.axes {
            a.clear_faults();
        }
        if let Some(p) = self.path.as_mut() {
            for s in &mut p.last {
                s.faults = FaultFlags::NONE;
            }
        }
    }

    /// One step with the stored desired position: forces (N) and time step (s). With
    /// [`LateralLaw::PathImpedance`] x and y stay at the hold point once in contact.
    pub fn step(&mut self, forces_n: [f64; 3], dt_s: f64) -> CartesianState {
        self.advance(forces_n, dt_s, |_| None);
        self.state()
    }

    /// One step with a new desired position `x_desired_mm`. With
    /// [`LateralLaw::PathImpedance`] x and y stay at the hold point once in contact (as
    /// [`Self::step_along_path`] without a path point).
    pub fn step_tracking(
        &mut self,
        forces_n: [f64; 3],
        x_desired_mm: [f64; 3],
        dt_s: f64,
    ) -> CartesianState {
        self.step_along_path(forces_n, x_desired_mm, dt_s, |_| None)
    }

    /// One step with a new desired position `x_desired_mm` (z: the approach; x, y: the base
    /// point before contact) and, with [`LateralLaw::PathImpedance`], the path point: once in
    /// contact `path_point` is called with the hold point (x, y of the first contact sample)
    /// after z's step and returns the x, y path point to follow this step (`None`: stay at
    /// the hold point). The caller decides there when its path starts (e.g. a delay after the
    /// contact) and where (the hold point). With [`LateralLaw::Adaptive`] `path_point` is
    /// never called and this is [`Self::step_tracking`].
    #[inline]
    pub fn step_along_path<F>(
        &mut self,
        forces_n: [f64; 3],
        x_desired_mm: [f64; 3],
        dt_s: f64,
        path_point: F,
    ) -> CartesianState
    where
        F: FnOnce([f64; 2]) -> Option<[f64; 2]>,
    {
        if self.set_desired_position_mm(x_desired_mm).is_err() {
            for a in &mut self.axes {
                let _ = a.set_desired_position_mm(f64::NAN); // latch the fault on every axis
                a.reject();
            }
            self.reject_lateral();
            return self.state();
        }
        self.advance(forces_n, dt_s, path_point);
        self.state()
    }

    #[inline]
    fn advance<F>(&mut self, forces_n: [f64; 3], dt_s: f64, path_point: F)
    where
        F: FnOnce([f64; 2]) -> Option<[f64; 2]>,
    {
        let all_finite = forces_n.iter().all(|f| f.is_finite());
        if !(all_finite && dt_s.is_finite() && dt_s > 0.0) {
            // let every axis see (and latch) the fault without integrating anything
            for (a, f) in self.axes.iter_mut().zip(forces_n) {
                a.advance(if all_finite { f } else { f64::NAN }, dt_s, None);
            }
            self.reject_lateral();
            return;
        }
        if self.path.is_some() {
            self.advance_path_impedance(forces_n, dt_s, path_point);
            return;
        }
        match self.contact {
            CartesianContact::PerAxis => {
                for (a, f) in self.axes.iter_mut().zip(forces_n) {
                    a.advance(f, dt_s, None);
                }
            }
            CartesianContact::CommonZ => {
                self.axes[2].advance(forces_n[2], dt_s, None);
                let c = self.axes[2].in_contact();
                self.axes[0].advance(forces_n[0], dt_s, Some(c));
                self.axes[1].advance(forces_n[1], dt_s, Some(c));
            }
        }
    }

    /// [`LateralLaw::PathImpedance`] with valid inputs: z adaptive, its contact decides;
    /// x, y `XC = base + XP` with the impedance (3.1) `XP` stepped in contact only.
    fn advance_path_impedance<F>(&mut self, forces_n: [f64; 3], dt_s: f64, path_point: F)
    where
        F: FnOnce([f64; 2]) -> Option<[f64; 2]>,
    {
        self.axes[2].advance(forces_n[2], dt_s, None);
        let contact = self.axes[2].state().in_contact;
        let desired = [
            self.axes[0].desired_position_mm(),
            self.axes[1].desired_position_mm(),
        ];
        let fr = [
            self.axes[0].config().reference_force_n,
            self.axes[1].config().reference_force_n,
        ];
        let Some(p) = self.path.as_mut() else {
            return;
        };
        if contact && p.hold_xy_mm.is_none() {
            p.hold_xy_mm = Some(desired);
        }
        let base = match p.hold_xy_mm {
            Some(h) => path_point(h).unwrap_or(h),
            None => desired,
        };
        let mut failed = [false; 2];
        for k in 0..2 {
            let e = fr[k] - forces_n[k];
            let xp = if contact {
                match p.filters[k].step(e, 0.0, dt_s) {
                    Ok(v) => v,
                    Err(_) => {
                        failed[k] = true;
                        continue;
                    }
                }
            } else {
                0.0
            };
            p.last[k] = AxisState {
                xc_mm: base[k] + xp,
                xc_velocity_mm_s: p.filters[k].velocity_mm_s(),
                x_ref_mm: base[k],
                x_desired_mm: base[k],
                f0_mm: base[k],
                force_raw_n: forces_n[k],
                force_n: forces_n[k],
                reference_force_n: fr[k],
                e_n: e,
                f_mm: base[k],
                in_contact: contact,
                faults: self.axes[k].faults(),
                ..AxisState::default()
            };
        }
        for (k, &f) in failed.iter().enumerate() {
            if f {
                // a non-finite lateral state: hold the previous output, as an axis does
                self.axes[k].fault(Fault::NonFiniteState);
                self.mark_lateral_rejected(k);
            }
        }
    }

    /// With [`LateralLaw::PathImpedance`]: mark both lateral snapshots rejected (the faults
    /// are latched on the x, y axes).
    fn reject_lateral(&mut self) {
        for k in 0..2 {
            self.mark_lateral_rejected(k);
        }
    }

    fn mark_lateral_rejected(&mut self, k: usize) {
        let faults = self
            .axes
            .get(k)
            .map_or(FaultFlags::NONE, AxisController::faults);
        if let Some(s) = self.path.as_mut().and_then(|p| p.last.get_mut(k)) {
            s.rejected = true;
            s.faults = faults;
        }
    }
}
