//! The MRAC adaptive laws (3.38) with the `f(t)` sign derived for the (3.2)–(3.3) convention.
//!
//! # The sign of the `f(t)` law
//!
//! With `x = xc` (ideal position loop), (3.1), (3.3) and (3.8) give the adjustable system (3.9)
//! `ë + α1 ė + α2 e = β0` with `β0 = k (fR + kE xE − kE f)/m`. Hence
//! `δ̇b0 = β̇0 = −(k kE/m) ḟ`; the thesis's (3.32) prints `+(k kE/m) ḟ`. Nulling the brace of
//! (3.27), (3.28) demands `δ̇b0 = −γ0 q − γ0' q̇`, so
//! `ḟ = (m/(k kE)) (γ0 q + γ0' q̇)` and
//!
//! ```text
//! f(t) = f(0) + a1 ∫ q dt + a2 q          (printed: f(0) − a1 ∫ q dt − a2 q)
//! ```
//!
//! Physically: a force smaller than the model prescribes (`ε = e − em > 0`, `q > 0`) must move the
//! reference *into* the surface (`+x` with `F = kE (x − xE)`). The printed sign moves it away and
//! the robot backs off; [`FLawSign::AsPrinted`] keeps that version selectable only so tests can
//! show it fails. The `kp` and `kd` laws are printed correctly (`α̇1 = (k kE/m) k̇d`,
//! `α̇2 = (k kE/m) k̇p`).
//!
//! The law's sign is tied to the sensor convention `F = +kE (X − XE)` along the same axis as
//! `X`: force and position must be expressed in the same axis direction.

//! # Robustness: σ-modification (leakage) and bounds (beyond the thesis, off by default)
//!
//! The laws (3.38) integrate `q e` and `q ė` with no restoring term. Without persistent
//! excitation, a bounded but non-zero-mean `q e` (sensor noise, friction ripple along a path)
//! integrates to an unbounded, linear **parameter drift** of `kp`, `kd` (measured in the
//! one-hour soak of Fig. 5.8: `docs/errata/sim.md` §14). The textbook remedy is the
//! σ-modification (Ioannou & Kokotović 1983; Ioannou & Sun, *Robust Adaptive Control*, 1996,
//! ch. 8, "fixed σ-modification"): each integral `I` of a law with rate `r` becomes
//!
//! ```text
//! dI/dt = r − σ I          (σ ≥ 0 in 1/s, per parameter: Leakage)
//! ```
//!
//! i.e. `dk/dt = law − σ (k − k(0))` for the integral state of `k`. It is integrated exactly
//! for `r` held over the sample (ZOH): `I ← e^{−σΔt} I + (1 − e^{−σΔt})/σ · r`, so with `r = 0`
//! the integral decays as exactly `e^{−σt}` and with a constant `r` it converges to `r/σ`.
//! Consequence (the bound): `|I_n| ≤ max(|I_0|, sup|r|/σ)` for all `n`, whatever the noise.
//! The price is a small **steady bias**: at equilibrium the law no longer drives `r` to zero
//! but to `σ I`. For `kp`, `kd` (which have no required steady value) this bias is harmless;
//! for `f`, whose integral must hold `xE + fR/kE − f(0)`, leakage leaves a steady force error
//! `q = σ_f I_f / a1` — leave `σ_f = 0` unless `f` is otherwise bounded. Choose `1/σ` much
//! longer than the force transient (`≫ 1/(ζω)`) so the transient is unchanged.
//!
//! `σ = 0` is the thesis law and is computed by the original rectangle rule, bit for bit.
//! Leakage and [`Bounds`] compose: the leakage update comes first, then the clamp. Since every
//! bound contains 0 and the leakage map contracts towards 0, pure leakage never leaves the
//! bounds, and the clamp only acts when the law itself pushes outwards (projection /
//! anti-windup). Bounds alone also bound the parameters, but a parameter drifting into its
//! bound then sits there (the drift is stopped, not undone); leakage keeps it near `sup|r|/σ`.

use crate::error::{ConfigError, Param, finite, non_negative, positive};
use crate::math::{exp, exp_m1};

/// σ-modification (leakage) rates of the three adaptive integrals, 1/s (see the module
/// docs). [`Leakage::OFF`] (all 0) is the thesis law.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Leakage {
    /// Leakage of the integral of `f(t)`, 1/s (a non-zero value biases the steady force).
    pub f_per_s: f64,
    /// Leakage of the integral of `kp(t)`, 1/s.
    pub kp_per_s: f64,
    /// Leakage of the integral of `kd(t)`, 1/s.
    pub kd_per_s: f64,
}

impl Leakage {
    /// No leakage: the thesis's (3.38).
    pub const OFF: Self = Self {
        f_per_s: 0.0,
        kp_per_s: 0.0,
        kd_per_s: 0.0,
    };

    /// Leakage `sigma_per_s` on `kp` and `kd` only (`f` unleaked, so no steady force bias).
    #[must_use]
    pub const fn gains_only(sigma_per_s: f64) -> Self {
        Self {
            f_per_s: 0.0,
            kp_per_s: sigma_per_s,
            kd_per_s: sigma_per_s,
        }
    }

    fn validate(self) -> Result<Self, ConfigError> {
        non_negative(Param::FLeakage, self.f_per_s)?;
        non_negative(Param::KpLeakage, self.kp_per_s)?;
        non_negative(Param::KdLeakage, self.kd_per_s)?;
        Ok(self)
    }
}

/// One sample of `dI/dt = r − σ I` with `r` held (exact ZOH); `σ = 0`: `I + r Δt` exactly.
#[inline]
fn leaky_step(integral: f64, rate: f64, sigma_per_s: f64, dt_s: f64) -> f64 {
    if sigma_per_s == 0.0 {
        integral + rate * dt_s
    } else {
        leaky_step_sigma(integral, rate, sigma_per_s, dt_s)
    }
}

/// The `σ > 0` branch of [`leaky_step`], kept out of line so the thesis path stays small.
#[inline(never)]
fn leaky_step_sigma(integral: f64, rate: f64, sigma_per_s: f64, dt_s: f64) -> f64 {
    let x = -sigma_per_s * dt_s;
    // (1 − e^{−σΔt})/σ without cancellation for small σΔt
    exp(x) * integral + (-exp_m1(x) / sigma_per_s) * rate
}

/// The six adaptive gains and two weights of (3.38) and `q = wp ε + wd ε̇`.
///
/// Units (N, mm, s): `a1` mm/(N·s), `a2` mm/N, `b1` mm/(N³·s), `b2` mm/N³, `c1` mm·s/N³,
/// `c2` mm·s²/N³, `wp` dimensionless, `wd` s. Validated by [`MracConfigBuilder::build`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MracGains {
    /// Integral gain of `f(t)`.
    pub a1: f64,
    /// Proportional gain of `f(t)`.
    pub a2: f64,
    /// Integral gain of `kp(t)`.
    pub b1: f64,
    /// Proportional gain of `kp(t)`.
    pub b2: f64,
    /// Integral gain of `kd(t)`.
    pub c1: f64,
    /// Proportional gain of `kd(t)`.
    pub c2: f64,
    /// Weight of `ε` in `q`.
    pub wp: f64,
    /// Weight of `ε̇` in `q`, s.
    pub wd: f64,
}

impl MracGains {
    /// §4 simulation and §5.1 (z axis): `a1 = 0.11, a2 = 0.03, b1 = 3e-5, b2 = 5e-5,
    /// c1 = c2 = 1e-8, wp = 5, wd = 2`.
    pub const THESIS_SEC4: Self = Self {
        a1: 0.11,
        a2: 0.03,
        b1: 3e-5,
        b2: 5e-5,
        c1: 1e-8,
        c2: 1e-8,
        wp: 5.0,
        wd: 2.0,
    };

    /// §5.2 (x, y, z; Figs. 5.5–5.7): `a1 = 0.11, a2 = 0.011, b1 = 2e-5, b2 = 5e-5,
    /// c1 = c2 = 1e-8, wp = 5, wd = 2`.
    pub const THESIS_SEC5_2: Self = Self {
        a1: 0.11,
        a2: 0.011,
        b1: 2e-5,
        b2: 5e-5,
        c1: 1e-8,
        c2: 1e-8,
        wp: 5.0,
        wd: 2.0,
    };

    /// §5.2 circle on the tilted table (Figs. 5.8–5.9): `a1 = 0.041, a2 = 0.0041,
    /// b1 = b2 = 1e-8, c1 = c2 = 1e-10, wp = 5, wd = 2`.
    pub const THESIS_FIG5_8: Self = Self {
        a1: 0.041,
        a2: 0.0041,
        b1: 1e-8,
        b2: 1e-8,
        c1: 1e-10,
        c2: 1e-10,
        wp: 5.0,
        wd: 2.0,
    };
}

/// Which sign the `f(t)` law uses (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FLawSign {
    /// `f = f(0) + a1 ∫q + a2 q`, derived for the (3.2)–(3.3) convention (stable).
    #[default]
    Derived,
    /// `f = f(0) − a1 ∫q − a2 q` as printed in (3.35)/(3.38). Backs away from the surface;
    /// kept only to demonstrate the erratum.
    AsPrinted,
}

impl FLawSign {
    /// `+1` or `−1`.
    #[must_use]
    pub const fn factor(self) -> f64 {
        match self {
            Self::Derived => 1.0,
            Self::AsPrinted => -1.0,
        }
    }
}

/// A closed interval `[low, high]` containing 0; integrators are clamped to it (anti-windup).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Lower end (≤ 0), may be −∞.
    pub low: f64,
    /// Upper end (≥ 0), may be +∞.
    pub high: f64,
}

impl Bounds {
    /// No bound (the thesis).
    pub const UNBOUNDED: Self = Self {
        low: f64::NEG_INFINITY,
        high: f64::INFINITY,
    };

    /// `[−limit, +limit]` for `limit ≥ 0`.
    #[must_use]
    pub const fn symmetric(limit: f64) -> Self {
        Self {
            low: -limit,
            high: limit,
        }
    }

    fn validate(self, param: Param) -> Result<Self, ConfigError> {
        if self.low.is_nan() || self.high.is_nan() || self.low > 0.0 || self.high < 0.0 {
            Err(ConfigError::InvalidBounds {
                param,
                low: self.low,
                high: self.high,
            })
        } else {
            Ok(self)
        }
    }

    /// Clamp `x` (NaN passes through; callers check finiteness).
    #[inline]
    fn clamp(self, x: f64) -> f64 {
        if x < self.low {
            self.low
        } else if x > self.high {
            self.high
        } else {
            x
        }
    }
}

/// A validated MRAC configuration: gains, reference model `ζ`, `ω`, initial gains, integrator
/// bounds and the `f` law's sign. Build it with [`MracConfig::builder`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MracConfig {
    gains: MracGains,
    zeta: f64,
    omega_rad_s: f64,
    kp0_mm_per_n: f64,
    kd0_mm_s_per_n: f64,
    f_bounds_mm: Bounds,
    kp_bounds_mm_per_n: Bounds,
    kd_bounds_mm_s_per_n: Bounds,
    f_sign: FLawSign,
    leakage: Leakage,
}

impl MracConfig {
    /// §4 / §5.1: [`MracGains::THESIS_SEC4`], `ζ = 1`, `ω = 20 rad/s`, `kp(0) = kd(0) = 0`,
    /// unbounded, derived sign.
    pub const THESIS_SEC4: Self = Self::preset(MracGains::THESIS_SEC4, 1.0, 20.0);

    /// §5.2: [`MracGains::THESIS_SEC5_2`], `ζ = 1`, `ω = 10 rad/s`.
    pub const THESIS_SEC5_2: Self = Self::preset(MracGains::THESIS_SEC5_2, 1.0, 10.0);

    const fn preset(gains: MracGains, zeta: f64, omega_rad_s: f64) -> Self {
        Self {
            gains,
            zeta,
            omega_rad_s,
            kp0_mm_per_n: 0.0,
            kd0_mm_s_per_n: 0.0,
            f_bounds_mm: Bounds::UNBOUNDED,
            kp_bounds_mm_per_n: Bounds::UNBOUNDED,
            kd_bounds_mm_s_per_n: Bounds::UNBOUNDED,
            f_sign: FLawSign::Derived,
            leakage: Leakage::OFF,
        }
    }

    /// Start a builder with the §4 gains, `ζ = 1`, `ω = 20 rad/s`, `kp(0) = kd(0) = 0`,
    /// unbounded integrators and the derived `f` sign.
    #[must_use]
    pub const fn builder() -> MracConfigBuilder {
        MracConfigBuilder {
            gains: MracGains::THESIS_SEC4,
            zeta: 1.0,
            omega_rad_s: 20.0,
            kp0_mm_per_n: 0.0,
            kd0_mm_s_per_n: 0.0,
            f_bounds_mm: Bounds::UNBOUNDED,
            kp_bounds_mm_per_n: Bounds::UNBOUNDED,
            kd_bounds_mm_s_per_n: Bounds::UNBOUNDED,
            f_sign: FLawSign::Derived,
            leakage: Leakage::OFF,
        }
    }

    /// The gains.
    #[must_use]
    pub const fn gains(&self) -> MracGains {
        self.gains
    }

    /// Reference-model damping ratio `ζ`.
    #[must_use]
    pub const fn zeta(&self) -> f64 {
        self.zeta
    }

    /// Reference-model natural frequency `ω`, rad/s.
    #[must_use]
    pub const fn omega_rad_s(&self) -> f64 {
        self.omega_rad_s
    }

    /// `kp(0)`, mm/N.
    #[must_use]
    pub const fn kp0_mm_per_n(&self) -> f64 {
        self.kp0_mm_per_n
    }

    /// `kd(0)`, mm·s/N.
    #[must_use]
    pub const fn kd0_mm_s_per_n(&self) -> f64 {
        self.kd0_mm_s_per_n
    }

    /// The `f` law's sign.
    #[must_use]
    pub const fn f_sign(&self) -> FLawSign {
        self.f_sign
    }

    /// Bounds of the integral part of `f`, mm.
    #[must_use]
    pub const fn f_bounds_mm(&self) -> Bounds {
        self.f_bounds_mm
    }

    /// Bounds of the integral part of `kp`, mm/N.
    #[must_use]
    pub const fn kp_bounds_mm_per_n(&self) -> Bounds {
        self.kp_bounds_mm_per_n
    }

    /// Bounds of the integral part of `kd`, mm·s/N.
    #[must_use]
    pub const fn kd_bounds_mm_s_per_n(&self) -> Bounds {
        self.kd_bounds_mm_s_per_n
    }

    /// σ-modification (leakage) rates, 1/s ([`Leakage::OFF`]: the thesis).
    #[must_use]
    pub const fn leakage(&self) -> Leakage {
        self.leakage
    }

    /// A builder pre-filled with this configuration.
    #[must_use]
    pub const fn to_builder(&self) -> MracConfigBuilder {
        MracConfigBuilder {
            gains: self.gains,
            zeta: self.zeta,
            omega_rad_s: self.omega_rad_s,
            kp0_mm_per_n: self.kp0_mm_per_n,
            kd0_mm_s_per_n: self.kd0_mm_s_per_n,
            f_bounds_mm: self.f_bounds_mm,
            kp_bounds_mm_per_n: self.kp_bounds_mm_per_n,
            kd_bounds_mm_s_per_n: self.kd_bounds_mm_s_per_n,
            f_sign: self.f_sign,
            leakage: self.leakage,
        }
    }
}

/// Builder of [`MracConfig`]; [`Self::build`] validates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MracConfigBuilder {
    gains: MracGains,
    zeta: f64,
    omega_rad_s: f64,
    kp0_mm_per_n: f64,
    kd0_mm_s_per_n: f64,
    f_bounds_mm: Bounds,
    kp_bounds_mm_per_n: Bounds,
    kd_bounds_mm_s_per_n: Bounds,
    f_sign: FLawSign,
    leakage: Leakage,
}

impl MracConfigBuilder {
    /// Set all gains.
    #[must_use]
    pub const fn gains(mut self, gains: MracGains) -> Self {
        self.gains = gains;
        self
    }

    /// Reference model (3.10): damping ratio and natural frequency in rad/s.
    #[must_use]
    pub const fn reference_model(mut self, zeta: f64, omega_rad_s: f64) -> Self {
        self.zeta = zeta;
        self.omega_rad_s = omega_rad_s;
        self
    }

    /// Initial adaptive gains `kp(0)` (mm/N) and `kd(0)` (mm·s/N); default 0.
    #[must_use]
    pub const fn initial_gains(mut self, kp0_mm_per_n: f64, kd0_mm_s_per_n: f64) -> Self {
        self.kp0_mm_per_n = kp0_mm_per_n;
        self.kd0_mm_s_per_n = kd0_mm_s_per_n;
        self
    }

    /// Anti-windup: clamp the integrated parts `a1∫q` (mm), `b1∫qe` (mm/N), `c1∫qė` (mm·s/N)
    /// to these intervals (each must contain 0). Default: unbounded, as the thesis.
    #[must_use]
    pub const fn integrator_bounds(
        mut self,
        f_mm: Bounds,
        kp_mm_per_n: Bounds,
        kd_mm_s_per_n: Bounds,
    ) -> Self {
        self.f_bounds_mm = f_mm;
        self.kp_bounds_mm_per_n = kp_mm_per_n;
        self.kd_bounds_mm_s_per_n = kd_mm_s_per_n;
        self
    }

    /// σ-modification (leakage) of the three integrals, 1/s (default [`Leakage::OFF`], the
    /// thesis). See the [module docs](self) for the trade-off.
    #[must_use]
    pub const fn leakage(mut self, leakage: Leakage) -> Self {
        self.leakage = leakage;
        self
    }

    /// Select the `f` law's sign (default [`FLawSign::Derived`]).
    #[must_use]
    pub const fn f_sign(mut self, sign: FLawSign) -> Self {
        self.f_sign = sign;
        self
    }

    /// Validate: all six gains and both weights finite and `> 0`, `ζ, ω > 0`, `kp(0), kd(0)`
    /// finite, bounds well formed, leakage rates finite and `≥ 0`, and the Lyapunov condition (3.31) `wp/wd < 2ζω`.
    ///
    /// # Errors
    /// The first violated rule as a [`ConfigError`] naming its [`Param`].
    pub fn build(self) -> Result<MracConfig, ConfigError> {
        let g = self.gains;
        positive(Param::A1, g.a1)?;
        positive(Param::A2, g.a2)?;
        positive(Param::B1, g.b1)?;
        positive(Param::B2, g.b2)?;
        positive(Param::C1, g.c1)?;
        positive(Param::C2, g.c2)?;
        positive(Param::Wp, g.wp)?;
        positive(Param::Wd, g.wd)?;
        positive(Param::Zeta, self.zeta)?;
        positive(Param::Omega, self.omega_rad_s)?;
        finite(Param::Kp0, self.kp0_mm_per_n)?;
        finite(Param::Kd0, self.kd0_mm_s_per_n)?;
        let wp_over_wd = g.wp / g.wd;
        let two_zeta_omega = 2.0 * self.zeta * self.omega_rad_s;
        if wp_over_wd >= two_zeta_omega || wp_over_wd.is_nan() {
            return Err(ConfigError::LyapunovCondition {
                wp_over_wd,
                two_zeta_omega,
            });
        }
        Ok(MracConfig {
            gains: g,
            zeta: self.zeta,
            omega_rad_s: self.omega_rad_s,
            kp0_mm_per_n: self.kp0_mm_per_n,
            kd0_mm_s_per_n: self.kd0_mm_s_per_n,
            f_bounds_mm: self.f_bounds_mm.validate(Param::FIntegralBounds)?,
            kp_bounds_mm_per_n: self.kp_bounds_mm_per_n.validate(Param::KpIntegralBounds)?,
            kd_bounds_mm_s_per_n: self
                .kd_bounds_mm_s_per_n
                .validate(Param::KdIntegralBounds)?,
            f_sign: self.f_sign,
            leakage: self.leakage.validate()?,
        })
    }
}

/// The integrated parts of the three adaptive parameters.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AdaptiveIntegrals {
    /// `±a1 ∫ q dt`, mm (sign per [`FLawSign`]).
    pub f_mm: f64,
    /// `b1 ∫ q e dt`, mm/N.
    pub kp_mm_per_n: f64,
    /// `c1 ∫ q ė dt`, mm·s/N.
    pub kd_mm_s_per_n: f64,
}

/// Output of the adaptive laws for one sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AdaptiveOutput {
    /// `q = wp (e − em) + wd (ė − ėm)`, N.
    pub q_n: f64,
    /// `f(t)`, mm.
    pub f_mm: f64,
    /// `kp(t)`, mm/N.
    pub kp_mm_per_n: f64,
    /// `kd(t)`, mm·s/N.
    pub kd_mm_s_per_n: f64,
    /// `xR = f + kp e + kd ė` (3.8), mm.
    pub x_ref_mm: f64,
}

/// The adaptive controller (3.8) with laws (3.38): state = the three integrals.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveLaw {
    config: MracConfig,
    integrals: AdaptiveIntegrals,
}

impl AdaptiveLaw {
    /// A law with zero integrals.
    #[must_use]
    pub const fn new(config: MracConfig) -> Self {
        Self {
            config,
            integrals: AdaptiveIntegrals {
                f_mm: 0.0,
                kp_mm_per_n: 0.0,
                kd_mm_s_per_n: 0.0,
            },
        }
    }

    /// The configuration.
    #[must_use]
    pub const fn config(&self) -> &MracConfig {
        &self.config
    }

    /// Replace the configuration (integrals kept, so the output stays continuous except for
    /// the proportional terms).
    pub fn set_config(&mut self, config: MracConfig) {
        self.config = config;
    }

    /// The integrals.
    #[must_use]
    pub const fn integrals(&self) -> AdaptiveIntegrals {
        self.integrals
    }

    /// Set the integrals (clamped to the configured bounds; non-finite values ignored).
    pub fn set_integrals(&mut self, integrals: AdaptiveIntegrals) {
        let c = &self.config;
        if integrals.f_mm.is_finite() {
            self.integrals.f_mm = c.f_bounds_mm.clamp(integrals.f_mm);
        }
        if integrals.kp_mm_per_n.is_finite() {
            self.integrals.kp_mm_per_n = c.kp_bounds_mm_per_n.clamp(integrals.kp_mm_per_n);
        }
        if integrals.kd_mm_s_per_n.is_finite() {
            self.integrals.kd_mm_s_per_n = c.kd_bounds_mm_s_per_n.clamp(integrals.kd_mm_s_per_n);
        }
    }

    /// Zero the integrals.
    pub fn reset(&mut self) {
        self.integrals = AdaptiveIntegrals::default();
    }

    /// `q = wp (e − em) + wd (ė − ėm)`, N.
    #[inline]
    #[must_use]
    pub fn q_n(&self, e_n: f64, e_dot_n_s: f64, em_n: f64, em_dot_n_s: f64) -> f64 {
        let g = &self.config.gains;
        g.wp * (e_n - em_n) + g.wd * (e_dot_n_s - em_dot_n_s)
    }

    /// The laws' rates for `q`, `e`, `ė`: `(±a1 q, b1 q e, c1 q ė)` — the time derivatives
    /// of the integrals without leakage (with it, [`Self::step`] integrates `rate − σ I`).
    #[inline]
    #[must_use]
    pub fn integral_rates(&self, q_n: f64, e_n: f64, e_dot_n_s: f64) -> AdaptiveIntegrals {
        let g = &self.config.gains;
        AdaptiveIntegrals {
            f_mm: self.config.f_sign.factor() * g.a1 * q_n,
            kp_mm_per_n: g.b1 * q_n * e_n,
            kd_mm_s_per_n: g.c1 * q_n * e_dot_n_s,
        }
    }

    /// Evaluate (3.38) and (3.8) with the current integrals, without integrating.
    /// `f0_mm` is `f(0)`: the free-motion trajectory, held at the contact position in contact.
    #[inline]
    #[must_use]
    pub fn evaluate(
        &self,
        f0_mm: f64,
        e_n: f64,
        e_dot_n_s: f64,
        em_n: f64,
        em_dot_n_s: f64,
    ) -> AdaptiveOutput {
        let c = &self.config;
        let g = &c.gains;
        let q = self.q_n(e_n, e_dot_n_s, em_n, em_dot_n_s);
        let f = f0_mm + self.integrals.f_mm + c.f_sign.factor() * g.a2 * q;
        let kp = c.kp0_mm_per_n + self.integrals.kp_mm_per_n + g.b2 * q * e_n;
        let kd = c.kd0_mm_s_per_n + self.integrals.kd_mm_s_per_n + g.c2 * q * e_dot_n_s;
        AdaptiveOutput {
            q_n: q,
            f_mm: f,
            kp_mm_per_n: kp,
            kd_mm_s_per_n: kd,
            x_ref_mm: f + kp * e_n + kd * e_dot_n_s,
        }
    }

    /// One sample: integrate the laws over `dt_s` (rectangle rule with the current `q`; with
    /// leakage the exact ZOH solution of `dI/dt = r − σ I`), integrals clamped to their bounds
    /// — a clamped integrator simply stops, which is the anti-windup — then evaluate. The
    /// caller validates the inputs.
    #[inline]
    pub fn step(
        &mut self,
        f0_mm: f64,
        e_n: f64,
        e_dot_n_s: f64,
        em_n: f64,
        em_dot_n_s: f64,
        dt_s: f64,
    ) -> AdaptiveOutput {
        let q = self.q_n(e_n, e_dot_n_s, em_n, em_dot_n_s);
        let r = self.integral_rates(q, e_n, e_dot_n_s);
        let c = &self.config;
        let s = c.leakage;
        let i = self.integrals;
        self.integrals.f_mm = c
            .f_bounds_mm
            .clamp(leaky_step(i.f_mm, r.f_mm, s.f_per_s, dt_s));
        self.integrals.kp_mm_per_n =
            c.kp_bounds_mm_per_n
                .clamp(leaky_step(i.kp_mm_per_n, r.kp_mm_per_n, s.kp_per_s, dt_s));
        self.integrals.kd_mm_s_per_n = c.kd_bounds_mm_s_per_n.clamp(leaky_step(
            i.kd_mm_s_per_n,
            r.kd_mm_s_per_n,
            s.kd_per_s,
            dt_s,
        ));
        self.evaluate(f0_mm, e_n, e_dot_n_s, em_n, em_dot_n_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_pass_validation() {
        for p in [MracConfig::THESIS_SEC4, MracConfig::THESIS_SEC5_2] {
            assert_eq!(p.to_builder().build(), Ok(p));
        }
    }

    #[test]
    fn anti_windup_clamps_the_integral() {
        let cfg = MracConfig::builder()
            .integrator_bounds(Bounds::symmetric(2.0), Bounds::UNBOUNDED, Bounds::UNBOUNDED)
            .build()
            .unwrap();
        let mut law = AdaptiveLaw::new(cfg);
        for _ in 0..10_000 {
            law.step(0.0, 10.0, 0.0, 0.0, 0.0, 0.01);
        }
        assert_eq!(law.integrals().f_mm, 2.0);
        // and it leaves the bound as soon as q changes sign (no wound-up excess)
        law.step(0.0, -10.0, 0.0, 0.0, 0.0, 0.01);
        assert!((law.integrals().f_mm - (2.0 - 0.11 * 50.0 * 0.01)).abs() < 1e-12);
    }

    #[test]
    fn hand_computed_step() {
        let cfg = MracConfig::builder()
            .initial_gains(0.01, 0.001)
            .build()
            .unwrap();
        let mut law = AdaptiveLaw::new(cfg);
        let (e, ed, em, emd, dt) = (4.0, -20.0, 6.0, -10.0, 0.005);
        let out = law.step(100.0, e, ed, em, emd, dt);
        let q = 5.0 * (e - em) + 2.0 * (ed - emd); // -30
        assert_eq!(out.q_n, q);
        let f = 100.0 + 0.11 * q * dt + 0.03 * q;
        let kp = 0.01 + 3e-5 * q * e * dt + 5e-5 * q * e;
        let kd = 0.001 + 1e-8 * q * ed * dt + 1e-8 * q * ed;
        assert!((out.f_mm - f).abs() < 1e-12);
        assert!((out.kp_mm_per_n - kp).abs() < 1e-15);
        assert!((out.kd_mm_s_per_n - kd).abs() < 1e-15);
        assert!((out.x_ref_mm - (f + kp * e + kd * ed)).abs() < 1e-12);
    }
}
