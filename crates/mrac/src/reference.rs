//! The reference model (3.10)–(3.11) `ëm + 2ζω ėm + ω² em = 0` with its free-motion /
//! contact switching.

use crate::error::{ConfigError, Fault, Param, positive};
use crate::impedance::{Discretisation, check_dt};
use crate::math::{expm_companion, flush};

/// The desired course of the force error.
///
/// - In free motion it *follows* the actual error (`em = e`, `ėm = ė`), so `ε = 0`, `q = 0` and
///   the adaptation is idle (§4.1).
/// - At contact it starts from `em = fR`, `ėm = 0` and decays to zero as the response of
///   (3.10) to that initial state.
///
/// `ω` is in **rad/s** (the thesis writes "ω = 20 Hz" but enters the number directly as a gain
/// of its Simulink blocks; see `docs/errata/mrac.md`).
///
/// ```
/// use mrac::{Discretisation, ReferenceModel};
/// let mut r = ReferenceModel::new(1.0, 20.0, Discretisation::ExactZoh).unwrap();
/// r.start_contact(10.0);
/// let (em, _) = r.step(0.1).unwrap();
/// // ζ = 1: em = fR (1 + ωt) e^{−ωt}
/// assert!((em - 10.0 * 3.0 * (-2.0f64).exp()).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceModel {
    zeta: f64,
    omega_rad_s: f64,
    method: Discretisation,
    em_n: f64,
    em_dot_n_s: f64,
    active: bool,
    cache_dt_s: f64,
    cache_phi: [[f64; 2]; 2],
}

impl ReferenceModel {
    /// A model with damping ratio `zeta` and natural frequency `omega_rad_s` (rad/s), idle.
    ///
    /// # Errors
    /// [`ConfigError`] naming [`Param::Zeta`] or [`Param::Omega`] if not finite and positive.
    pub fn new(zeta: f64, omega_rad_s: f64, method: Discretisation) -> Result<Self, ConfigError> {
        Ok(Self {
            zeta: positive(Param::Zeta, zeta)?,
            omega_rad_s: positive(Param::Omega, omega_rad_s)?,
            method,
            em_n: 0.0,
            em_dot_n_s: 0.0,
            active: false,
            cache_dt_s: f64::NAN,
            cache_phi: [[1.0, 0.0], [0.0, 1.0]],
        })
    }

    /// Damping ratio `ζ`.
    #[must_use]
    pub const fn zeta(&self) -> f64 {
        self.zeta
    }

    /// Natural frequency `ω`, rad/s.
    #[must_use]
    pub const fn omega_rad_s(&self) -> f64 {
        self.omega_rad_s
    }

    /// Desired force error `em`, N.
    #[must_use]
    pub const fn em_n(&self) -> f64 {
        self.em_n
    }

    /// Its derivative `ėm`, N/s.
    #[must_use]
    pub const fn em_dot_n_s(&self) -> f64 {
        self.em_dot_n_s
    }

    /// Whether the model is running its contact transient (else it follows `e`).
    #[must_use]
    pub const fn is_active(&self) -> bool {
        self.active
    }

    /// Free motion: follow the actual error, `em = e`, `ėm = ė` (values ignored if not finite).
    pub fn follow(&mut self, e_n: f64, e_dot_n_s: f64) {
        self.active = false;
        if e_n.is_finite() && e_dot_n_s.is_finite() {
            self.em_n = e_n;
            self.em_dot_n_s = e_dot_n_s;
        }
    }

    /// Contact made: start the transient from `em = em0_n` (the thesis: `fR`), `ėm = 0`.
    pub fn start_contact(&mut self, em0_n: f64) {
        self.active = true;
        if em0_n.is_finite() {
            self.em_n = em0_n;
        }
        self.em_dot_n_s = 0.0;
    }

    /// Set `ėm` (N/s) without changing `em` or the mode (ignored if not finite).
    pub fn set_rate(&mut self, em_dot_n_s: f64) {
        if em_dot_n_s.is_finite() {
            self.em_dot_n_s = em_dot_n_s;
        }
    }

    /// The mutable state `(em, ėm, active)`, for save/restore.
    pub(crate) const fn raw_state(&self) -> (f64, f64, bool) {
        (self.em_n, self.em_dot_n_s, self.active)
    }

    /// Restore a state saved by [`Self::raw_state`].
    pub(crate) fn set_raw_state(&mut self, s: (f64, f64, bool)) {
        (self.em_n, self.em_dot_n_s, self.active) = s;
    }

    /// Shift the transient by `delta_n` (used when the reference force is changed in contact,
    /// so the error follows a prescribed second-order course to the new reference).
    pub fn shift(&mut self, delta_n: f64) {
        if delta_n.is_finite() {
            self.em_n += delta_n;
        }
    }

    /// Advance the contact transient by `dt_s`; returns `(em, ėm)`. Does nothing when idle.
    ///
    /// # Errors
    /// [`Fault::NonFiniteDt`] / [`Fault::NonPositiveDt`] (state unchanged).
    #[inline]
    pub fn step(&mut self, dt_s: f64) -> Result<(f64, f64), Fault> {
        check_dt(dt_s)?;
        if self.active {
            let w2 = self.omega_rad_s * self.omega_rad_s;
            let c = 2.0 * self.zeta * self.omega_rad_s;
            let (em, emd) = (self.em_n, self.em_dot_n_s);
            let (a, b) = match self.method {
                Discretisation::Euler => (em + dt_s * emd, emd + dt_s * (-c * emd - w2 * em)),
                Discretisation::ExactZoh => {
                    if dt_s.to_bits() != self.cache_dt_s.to_bits() {
                        self.cache_phi = expm_companion(w2, c, dt_s);
                        self.cache_dt_s = dt_s;
                    }
                    let p = &self.cache_phi;
                    (p[0][0] * em + p[0][1] * emd, p[1][0] * em + p[1][1] * emd)
                }
            };
            if !(a.is_finite() && b.is_finite()) {
                return Err(Fault::NonFiniteState);
            }
            self.em_n = flush(a);
            self.em_dot_n_s = flush(b);
        }
        Ok((self.em_n, self.em_dot_n_s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decayed_transient_reaches_exact_zero_not_subnormals() {
        for method in [Discretisation::Euler, Discretisation::ExactZoh] {
            let mut r = ReferenceModel::new(1.0, 20.0, method).unwrap();
            r.start_contact(10.0);
            for _ in 0..200_000 {
                let (em, emd) = r.step(1e-3).unwrap();
                assert!(em == 0.0 || em.abs() >= 1e-200, "{em}");
                assert!(emd == 0.0 || emd.abs() >= 1e-200, "{emd}");
            }
            assert_eq!((r.em_n(), r.em_dot_n_s()), (0.0, 0.0));
        }
    }

    #[test]
    fn idle_model_follows_and_parameters_are_validated() {
        let mut r = ReferenceModel::new(1.0, 20.0, Discretisation::Euler).unwrap();
        r.follow(10.0, 0.5);
        assert_eq!(r.step(0.01).unwrap(), (10.0, 0.5));
        assert!(matches!(
            ReferenceModel::new(0.0, 20.0, Discretisation::Euler),
            Err(ConfigError::NotPositive {
                param: Param::Zeta,
                ..
            })
        ));
        assert!(matches!(
            ReferenceModel::new(1.0, f64::NAN, Discretisation::Euler),
            Err(ConfigError::NonFinite {
                param: Param::Omega,
                ..
            })
        ));
        assert_eq!(r.step(-1.0), Err(Fault::NonPositiveDt));
    }
}
