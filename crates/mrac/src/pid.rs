//! A plain PID *external* force controller, the Fig. 5.10 baseline.
//!
//! The thesis only says it was "realised on the ASEA robot after Dégoulange and Dauchez \[43\]"
//! (External force control of an industrial PUMA 560 robot, J. Robotic Systems 11(6), 1994) and
//! that it works on soft surfaces and below ≈ 10 N on the hard table but overshoots strongly
//! and keeps oscillating at 40 N (Fig. 5.10). External force control wraps the unchanged
//! position loop: the force error `e = fR − F` passes a PID whose output is a position
//! correction added to the desired trajectory, `XC = XD + Kp e + Ki ∫e dt + Kd ė`. The gains
//! of the thesis's experiment are not printed (UNVERIFIED: parameters).

use crate::error::{ConfigError, Fault, Param, non_negative, positive};
use crate::impedance::check_dt;

/// PID gains (mm per N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidGains {
    kp_mm_per_n: f64,
    ki_mm_per_n_s: f64,
    kd_mm_s_per_n: f64,
    output_limit_mm: f64,
    derivative_tau_s: f64,
}

impl PidGains {
    /// Validated gains: all `≥ 0`; `output_limit_mm > 0` (may be ∞) bounds the correction and
    /// stops the integrator while saturated (anti-windup); `derivative_tau_s ≥ 0` is the time
    /// constant of the first-order low-pass on `ė` (0 = plain backward difference).
    ///
    /// # Errors
    /// [`ConfigError`] naming the parameter.
    pub fn new(
        kp_mm_per_n: f64,
        ki_mm_per_n_s: f64,
        kd_mm_s_per_n: f64,
        output_limit_mm: f64,
        derivative_tau_s: f64,
    ) -> Result<Self, ConfigError> {
        if output_limit_mm.is_nan() || output_limit_mm <= 0.0 {
            return Err(ConfigError::NotPositive {
                param: Param::PidOutputLimit,
                value: output_limit_mm,
            });
        }
        Ok(Self {
            kp_mm_per_n: non_negative(Param::PidKp, kp_mm_per_n)?,
            ki_mm_per_n_s: non_negative(Param::PidKi, ki_mm_per_n_s)?,
            kd_mm_s_per_n: non_negative(Param::PidKd, kd_mm_s_per_n)?,
            output_limit_mm: positive(Param::PidOutputLimit, output_limit_mm.min(f64::MAX))?,
            derivative_tau_s: non_negative(Param::DerivativeTimeConstant, derivative_tau_s)?,
        })
    }
}

/// The PID external force controller: [`Self::step`] returns the position correction `XP`
/// (mm) to add to the desired trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidForceController {
    gains: PidGains,
    integral_mm: f64,
    prev_e_n: f64,
    e_dot_n_s: f64,
    primed: bool,
    output_mm: f64,
}

impl PidForceController {
    /// A controller at rest.
    #[must_use]
    pub const fn new(gains: PidGains) -> Self {
        Self {
            gains,
            integral_mm: 0.0,
            prev_e_n: 0.0,
            e_dot_n_s: 0.0,
            primed: false,
            output_mm: 0.0,
        }
    }

    /// Last output, mm.
    #[must_use]
    pub const fn output_mm(&self) -> f64 {
        self.output_mm
    }

    /// Reset to rest.
    pub fn reset(&mut self) {
        *self = Self::new(self.gains);
    }

    /// One sample with reference and measured force (N) over `dt_s`; returns the correction
    /// `XP`, mm, clamped to `±output_limit`.
    ///
    /// # Errors
    /// A [`Fault`] for non-finite inputs or bad `dt_s`; the state is unchanged and the last
    /// output stays valid ([`Self::output_mm`]).
    pub fn step(&mut self, force_ref_n: f64, force_n: f64, dt_s: f64) -> Result<f64, Fault> {
        if !(force_n.is_finite() && force_ref_n.is_finite()) {
            return Err(Fault::NonFiniteForce);
        }
        check_dt(dt_s)?;
        let g = &self.gains;
        let e = force_ref_n - force_n;
        let raw_d = if self.primed {
            (e - self.prev_e_n) / dt_s
        } else {
            0.0
        };
        let e_dot = if g.derivative_tau_s > 0.0 {
            let alpha = dt_s / (g.derivative_tau_s + dt_s);
            self.e_dot_n_s + alpha * (raw_d - self.e_dot_n_s)
        } else {
            raw_d
        };
        let p_d = g.kp_mm_per_n * e + g.kd_mm_s_per_n * e_dot;
        let lim = g.output_limit_mm;
        let mut integral = self.integral_mm + g.ki_mm_per_n_s * e * dt_s;
        let mut u = p_d + integral;
        if u > lim || u < -lim {
            // conditional integration: keep the integrator where it was unless it unwinds
            if (u > lim && e < 0.0) || (u < -lim && e > 0.0) {
                // moving back inside: accept
            } else {
                integral = self.integral_mm;
            }
            u = (p_d + integral).clamp(-lim, lim);
        }
        if !(u.is_finite() && integral.is_finite() && e_dot.is_finite()) {
            return Err(Fault::NonFiniteState);
        }
        self.integral_mm = integral;
        self.prev_e_n = e;
        self.e_dot_n_s = e_dot;
        self.primed = true;
        self.output_mm = u;
        Ok(u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_steps_and_saturation() {
        let g = PidGains::new(0.1, 0.5, 0.01, 2.0, 0.0).unwrap();
        let mut c = PidForceController::new(g);
        let u1 = c.step(10.0, 4.0, 0.01).unwrap(); // e = 6, ė = 0 (first sample)
        assert!((u1 - (0.6 + 0.5 * 6.0 * 0.01)).abs() < 1e-12);
        let u2 = c.step(10.0, 6.0, 0.01).unwrap(); // e = 4, ė = -200
        assert!((u2 - (0.4 + 0.03 + 0.02 - 2.0)).abs() < 1e-12);
        // huge error saturates at the limit and does not wind up
        for _ in 0..1000 {
            assert!(c.step(1000.0, 0.0, 0.01).unwrap() <= 2.0);
        }
        assert!(c.integral_mm < 2.1);
        assert_eq!(c.step(f64::NAN, 0.0, 0.01), Err(Fault::NonFiniteForce));
        assert!(matches!(
            PidGains::new(-1.0, 0.0, 0.0, 1.0, 0.0),
            Err(ConfigError::Negative {
                param: Param::PidKp,
                ..
            })
        ));
    }
}
