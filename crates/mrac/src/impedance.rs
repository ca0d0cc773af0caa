//! The impedance filter (3.1) `E = M ẌC + B ẊC + K (XC − XR)`, one Cartesian axis.

use crate::error::{ConfigError, Fault, Param, non_negative, positive};
use crate::math::{expm_companion, flush};

/// How a continuous second-order block is advanced over one sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Discretisation {
    /// Explicit (forward) Euler, as the thesis's Pascal program did (§5: "Eulerjeva metoda"):
    /// `x ← x + dt·v`, `v ← v + dt·a(x, v)`, both from the old state.
    #[default]
    Euler,
    /// Exact discretisation for inputs held constant over the sample (zero-order hold):
    /// the state is advanced with the matrix exponential of the block. Exact for any `dt`.
    ExactZoh,
}

/// Impedance parameters of one axis (3.1), units N and mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpedanceParams {
    mass: f64,
    damping: f64,
    stiffness: f64,
    inv_mass: f64,
}

impl ImpedanceParams {
    /// The thesis's §4/§5.1 impedance `m = 1, b = 6.32, k = 10` (critically damped:
    /// `b ≈ 2√(km)`).
    pub const THESIS: Self = Self {
        mass: 1.0,
        damping: 6.32,
        stiffness: 10.0,
        inv_mass: 1.0,
    };

    /// Validated parameters: `m > 0` (N·s²/mm), `b ≥ 0` (N·s/mm), `k > 0` (N/mm).
    ///
    /// # Errors
    /// [`ConfigError::NotPositive`]/[`ConfigError::Negative`]/[`ConfigError::NonFinite`]
    /// naming [`Param::Mass`], [`Param::Damping`] or [`Param::Stiffness`].
    pub fn new(
        mass_n_s2_per_mm: f64,
        damping_n_s_per_mm: f64,
        stiffness_n_per_mm: f64,
    ) -> Result<Self, ConfigError> {
        let mass = positive(Param::Mass, mass_n_s2_per_mm)?;
        Ok(Self {
            mass,
            damping: non_negative(Param::Damping, damping_n_s_per_mm)?,
            stiffness: positive(Param::Stiffness, stiffness_n_per_mm)?,
            inv_mass: 1.0 / mass,
        })
    }

    /// Inertia `m`, N·s²/mm.
    #[must_use]
    pub const fn mass_n_s2_per_mm(&self) -> f64 {
        self.mass
    }

    /// Damping `b`, N·s/mm.
    #[must_use]
    pub const fn damping_n_s_per_mm(&self) -> f64 {
        self.damping
    }

    /// Stiffness `k`, N/mm.
    #[must_use]
    pub const fn stiffness_n_per_mm(&self) -> f64 {
        self.stiffness
    }
}

/// One axis of the impedance filter (3.1): from force error `E` (N) and reference `XR` (mm)
/// it produces the control trajectory `XC` (mm) for the position loop.
///
/// State: `XC` (mm) and `ẊC` (mm/s). Changing M, B, K online ([`Self::set_params`]) keeps the
/// state, so `XC` and `ẊC` are continuous across the change (bumpless): only `ẌC` jumps.
///
/// ```
/// use mrac::{Discretisation, ImpedanceFilter, ImpedanceParams};
/// let mut f = ImpedanceFilter::new(ImpedanceParams::THESIS, Discretisation::ExactZoh, 0.0);
/// // a constant 10 N error against k = 10 N/mm settles 1 mm from the reference (3.1)
/// for _ in 0..20_000 {
///     f.step(10.0, 5.0, 1e-3).unwrap();
/// }
/// assert!((f.position_mm() - 6.0).abs() < 1e-9);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpedanceFilter {
    params: ImpedanceParams,
    method: Discretisation,
    xc_mm: f64,
    vc_mm_s: f64,
    cache_dt_s: f64,
    cache_phi: [[f64; 2]; 2],
}

impl ImpedanceFilter {
    /// A filter at rest at `xc_mm`.
    #[must_use]
    pub fn new(params: ImpedanceParams, method: Discretisation, xc_mm: f64) -> Self {
        Self {
            params,
            method,
            xc_mm: if xc_mm.is_finite() { xc_mm } else { 0.0 },
            vc_mm_s: 0.0,
            cache_dt_s: f64::NAN,
            cache_phi: [[1.0, 0.0], [0.0, 1.0]],
        }
    }

    /// Control position `XC`, mm.
    #[must_use]
    pub const fn position_mm(&self) -> f64 {
        self.xc_mm
    }

    /// Control velocity `ẊC`, mm/s.
    #[must_use]
    pub const fn velocity_mm_s(&self) -> f64 {
        self.vc_mm_s
    }

    /// Current parameters.
    #[must_use]
    pub const fn params(&self) -> ImpedanceParams {
        self.params
    }

    /// Discretisation in use.
    #[must_use]
    pub const fn method(&self) -> Discretisation {
        self.method
    }

    /// Select the discretisation (state kept).
    pub fn set_method(&mut self, method: Discretisation) {
        self.method = method;
    }

    /// Change M, B, K online, bumplessly: `XC` and `ẊC` are kept.
    pub fn set_params(&mut self, params: ImpedanceParams) {
        self.params = params;
        self.cache_dt_s = f64::NAN;
    }

    /// Set the state to rest at `xc_mm` (ignored if not finite).
    pub fn reset(&mut self, xc_mm: f64) {
        if xc_mm.is_finite() {
            self.xc_mm = xc_mm;
        }
        self.vc_mm_s = 0.0;
    }

    /// Reset the velocity state to zero (§4.1: done at contact so that the filter and the
    /// reference model start from the same initial conditions, `ė = 0`).
    pub fn reset_velocity(&mut self) {
        self.vc_mm_s = 0.0;
    }

    /// Set position and velocity (e.g. to track a free-motion trajectory).
    pub fn set_state(&mut self, xc_mm: f64, vc_mm_s: f64) {
        if xc_mm.is_finite() && vc_mm_s.is_finite() {
            self.xc_mm = xc_mm;
            self.vc_mm_s = vc_mm_s;
        }
    }

    /// Advance one sample with force error `force_error_n` (`E = FR − F`, N) and reference
    /// `x_ref_mm` held over `dt_s`; returns the new `XC` (mm).
    ///
    /// # Errors
    /// A [`Fault`] (state unchanged) for non-finite inputs, `dt_s <= 0`, or a non-finite result.
    #[inline]
    pub fn step(&mut self, force_error_n: f64, x_ref_mm: f64, dt_s: f64) -> Result<f64, Fault> {
        if !force_error_n.is_finite() {
            return Err(Fault::NonFiniteForce);
        }
        if !x_ref_mm.is_finite() {
            return Err(Fault::NonFiniteSetpoint);
        }
        check_dt(dt_s)?;
        let ImpedanceParams {
            mass: m,
            damping: b,
            stiffness: k,
            inv_mass,
        } = self.params;
        let (x, v) = match self.method {
            Discretisation::Euler => {
                let a = (force_error_n - b * self.vc_mm_s - k * (self.xc_mm - x_ref_mm)) * inv_mass;
                (self.xc_mm + dt_s * self.vc_mm_s, self.vc_mm_s + dt_s * a)
            }
            Discretisation::ExactZoh => {
                if dt_s.to_bits() != self.cache_dt_s.to_bits() {
                    self.cache_phi = expm_companion(k / m, b / m, dt_s);
                    self.cache_dt_s = dt_s;
                }
                let p = &self.cache_phi;
                // equilibrium for the held inputs: XC = XR + E/k, ẊC = 0
                let x_eq = x_ref_mm + force_error_n / k;
                let d = self.xc_mm - x_eq;
                (
                    x_eq + p[0][0] * d + p[0][1] * self.vc_mm_s,
                    p[1][0] * d + p[1][1] * self.vc_mm_s,
                )
            }
        };
        if !(x.is_finite() && v.is_finite()) {
            return Err(Fault::NonFiniteState);
        }
        self.xc_mm = x;
        self.vc_mm_s = flush(v);
        Ok(x)
    }
}

/// Check a time step.
#[inline]
pub(crate) fn check_dt(dt_s: f64) -> Result<(), Fault> {
    if !dt_s.is_finite() {
        Err(Fault::NonFiniteDt)
    } else if dt_s <= 0.0 {
        Err(Fault::NonPositiveDt)
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn params_are_validated_and_named() {
        assert_eq!(
            ImpedanceParams::new(0.0, 1.0, 1.0),
            Err(ConfigError::NotPositive {
                param: Param::Mass,
                value: 0.0
            })
        );
        assert!(matches!(
            ImpedanceParams::new(1.0, -1.0, 1.0),
            Err(ConfigError::Negative {
                param: Param::Damping,
                ..
            })
        ));
        assert!(matches!(
            ImpedanceParams::new(1.0, 1.0, f64::NAN),
            Err(ConfigError::NonFinite {
                param: Param::Stiffness,
                ..
            })
        ));
    }

    /// Closed form of (3.1) with constant E and XR, critically damped (b = 2√(km)):
    /// XC(t) = x_eq + (d0 + (v0 + w d0) t) e^{−wt}, w = √(k/m).
    #[test]
    fn exact_zoh_matches_closed_form_and_euler_converges_to_it() {
        let k: f64 = 10.0;
        let m: f64 = 1.0;
        let b = 2.0 * (k * m).sqrt();
        let p = ImpedanceParams::new(m, b, k).unwrap();
        let (e, xr, x0, v0) = (10.0, 5.0, 0.0, 3.0);
        let w = (k / m).sqrt();
        let x_eq = xr + e / k;
        let closed = |t: f64| {
            let d0 = x0 - x_eq;
            x_eq + (d0 + (v0 + w * d0) * t) * (-w * t).exp()
        };
        let mut exact = ImpedanceFilter::new(p, Discretisation::ExactZoh, x0);
        exact.set_state(x0, v0);
        let mut euler = ImpedanceFilter::new(p, Discretisation::Euler, x0);
        euler.set_state(x0, v0);
        let dt = 0.0049;
        let mut max_euler_err: f64 = 0.0;
        for n in 1..=400 {
            let t = f64::from(n) * dt;
            exact.step(e, xr, dt).unwrap();
            euler.step(e, xr, dt).unwrap();
            assert!((exact.position_mm() - closed(t)).abs() < 1e-12);
            max_euler_err = max_euler_err.max((euler.position_mm() - closed(t)).abs());
        }
        // first-order method: error O(dt), here below 2 % of the 6 mm travel but not zero
        assert!(
            max_euler_err < 0.12 && max_euler_err > 1e-4,
            "{max_euler_err}"
        );
    }

    #[test]
    fn euler_step_is_the_thesis_forward_euler() {
        let p = ImpedanceParams::new(2.0, 6.0, 10.0).unwrap();
        let mut f = ImpedanceFilter::new(p, Discretisation::Euler, 1.0);
        f.set_state(1.0, 4.0);
        let (e, xr, dt) = (10.0, 3.0, 0.01);
        let x1 = f.step(e, xr, dt).unwrap();
        // a = (E − b v − k (x − xR))/m = (10 − 24 + 20)/2 = 3
        assert!((x1 - (1.0 + 0.01 * 4.0)).abs() < 1e-15);
        assert!((f.velocity_mm_s() - (4.0 + 0.01 * 3.0)).abs() < 1e-15);
    }

    #[test]
    fn online_parameter_change_is_bumpless() {
        let mut f = ImpedanceFilter::new(ImpedanceParams::THESIS, Discretisation::ExactZoh, 0.0);
        for _ in 0..100 {
            f.step(10.0, 0.0, 1e-3).unwrap();
        }
        let (x, v) = (f.position_mm(), f.velocity_mm_s());
        f.set_params(ImpedanceParams::new(1.0, 5.0, 3.0).unwrap());
        assert_eq!((f.position_mm(), f.velocity_mm_s()), (x, v));
        let x1 = f.step(10.0, 0.0, 1e-3).unwrap();
        // the next sample moves by about v·dt, not by a jump
        assert!((x1 - x - v * 1e-3).abs() < 1e-5);
    }

    #[test]
    fn bad_inputs_leave_state_untouched() {
        let mut f = ImpedanceFilter::new(ImpedanceParams::THESIS, Discretisation::Euler, 1.0);
        let before = f;
        assert_eq!(f.step(f64::NAN, 0.0, 1e-3), Err(Fault::NonFiniteForce));
        assert_eq!(f.step(1.0, 0.0, 0.0), Err(Fault::NonPositiveDt));
        assert_eq!(f.step(1.0, 0.0, f64::INFINITY), Err(Fault::NonFiniteDt));
        assert_eq!(f.step(1.0, f64::NAN, 1e-3), Err(Fault::NonFiniteSetpoint));
        assert_eq!(f.step(f64::MAX, 0.0, 1e300), Err(Fault::NonFiniteState));
        assert_eq!(f.position_mm(), before.position_mm());
        assert_eq!(f.velocity_mm_s(), before.velocity_mm_s());
    }
}
