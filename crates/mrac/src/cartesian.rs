//! Three independent adaptive impedance controllers, one per Cartesian axis (§5.2).

use crate::axis::{AxisConfig, AxisController, AxisState};
use crate::error::{ConfigError, Fault, FaultFlags};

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

/// How the three axes decide contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CartesianContact {
    /// Each axis uses its own detector on its own force.
    PerAxis,
    /// The named axis's detector decides for all three (e.g. z when pressing on a table: x
    /// and y then regulate friction forces from the same instant).
    #[default]
    CommonZ,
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
}

/// Three independent [`AxisController`]s with per-axis parameters (§5.2).
///
/// A non-finite force component or a bad `dt` rejects the whole vector: all three axes hold
/// their previous output and latch the fault, so the commanded `XC` stays consistent.
///
/// ```
/// use mrac::{AxisConfig, CartesianContact, CartesianForceController};
/// let cfg = AxisConfig::thesis_sec5_2();
/// let mut c = CartesianForceController::new([cfg; 3], [0.0, 0.0, 0.0], CartesianContact::PerAxis).unwrap();
/// c.set_reference_forces_n([10.0, 10.0, -40.0]).unwrap(); // Fig. 5.6
/// let s = c.step([0.0, 0.0, 0.0], 1.0 / 120.0);
/// assert!(!s.axes[2].in_contact);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CartesianForceController {
    axes: [AxisController; 3],
    contact: CartesianContact,
}

impl CartesianForceController {
    /// Three axes with their own configurations, at rest at `x0_mm`.
    ///
    /// # Errors
    /// The first axis's [`ConfigError`].
    pub fn new(
        configs: [AxisConfig; 3],
        x0_mm: [f64; 3],
        contact: CartesianContact,
    ) -> Result<Self, ConfigError> {
        Ok(Self {
            axes: [
                AxisController::new(configs[0], x0_mm[0])?,
                AxisController::new(configs[1], x0_mm[1])?,
                AxisController::new(configs[2], x0_mm[2])?,
            ],
            contact,
        })
    }

    /// One axis.
    #[must_use]
    pub const fn axis(&self, axis: Axis) -> &AxisController {
        &self.axes[axis as usize]
    }

    /// One axis, mutable (online parameter changes).
    pub fn axis_mut(&mut self, axis: Axis) -> &mut AxisController {
        &mut self.axes[axis as usize]
    }

    /// The last snapshot.
    #[must_use]
    pub fn state(&self) -> CartesianState {
        CartesianState {
            axes: [
                self.axes[0].state(),
                self.axes[1].state(),
                self.axes[2].state(),
            ],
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
    }

    /// One step with the stored desired position: forces (N) and time step (s).
    pub fn step(&mut self, forces_n: [f64; 3], dt_s: f64) -> CartesianState {
        self.advance(forces_n, dt_s);
        self.state()
    }

    fn advance(&mut self, forces_n: [f64; 3], dt_s: f64) {
        let all_finite = forces_n.iter().all(|f| f.is_finite());
        if !(all_finite && dt_s.is_finite() && dt_s > 0.0) {
            // let every axis see (and latch) the fault without integrating anything
            for (a, f) in self.axes.iter_mut().zip(forces_n) {
                a.advance(if all_finite { f } else { f64::NAN }, dt_s, None);
            }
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

    /// One step with a new desired position `x_desired_mm`.
    pub fn step_tracking(
        &mut self,
        forces_n: [f64; 3],
        x_desired_mm: [f64; 3],
        dt_s: f64,
    ) -> CartesianState {
        if self.set_desired_position_mm(x_desired_mm).is_err() {
            for a in &mut self.axes {
                let _ = a.set_desired_position_mm(f64::NAN); // latch the fault on every axis
                a.reject();
            }
            return self.state();
        }
        self.step(forces_n, dt_s)
    }
}
