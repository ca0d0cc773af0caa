//! Impact compensation (beyond the thesis; its §6 proposed next step): at contact, the force
//! transient predicted from the approach speed is subtracted from the force fed to the
//! adaptive law, so the adaptation does not over-react to the impact.
//!
//! The impact model is a discrete impulse response per unit approach speed, sampled at the
//! control period:
//!
//! ```text
//! H(z) = (b0 + b1 z⁻¹ + b2 z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²)      [N per mm/s]
//! F̂[n] = w[n] · v · h[n],   n = 0, 1, … after the contact sample
//! ```
//!
//! `v` is the approach speed at contact (mm/s, signed along the axis: the rate of `XC` in the
//! last free-motion sample), `h` the impulse response of `H`, `w` a window: 1 for
//! `window_s − fade_s`, then a linear fade to 0 at `window_s`, after which the compensator is
//! idle. The model is identified from impact runs (the `sim` crate fits it by ARX least squares
//! on the speed-proportional part of the force transient of two approach speeds) or derived
//! physically (e.g. a mass-spring-damper impact discretised at the cycle rate).
//!
//! [`ImpactCompensation::Off`] (the default, the thesis's scheme) leaves the controller exactly
//! as without this module. `no_std`, no allocation; a non-finite speed or a step that would
//! produce a non-finite value is a typed [`Fault`] and the compensator returns to idle
//! (subtracting nothing), never NaN.

use crate::error::{ConfigError, Fault, Param};

/// Discrete impulse-response model of the impact force per unit approach speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpactModel {
    /// Numerator `b0, b1, b2`, N per (mm/s).
    pub b: [f64; 3],
    /// Denominator `a1, a2` (`a0 = 1`).
    pub a: [f64; 2],
}

impl ImpactModel {
    /// Impulse response sample `h[n]` (for tests and plots; `O(n)`).
    #[must_use]
    pub fn impulse(&self, n: usize) -> f64 {
        let mut s = ImpactState::default();
        let mut y = s.step(self, 1.0);
        for _ in 0..n {
            y = s.step(self, 0.0);
        }
        y
    }

    /// Whether both poles lie strictly inside the unit circle (Jury: `|a2| < 1`,
    /// `|a1| < 1 + a2`).
    #[must_use]
    pub fn is_stable(&self) -> bool {
        let [a1, a2] = self.a;
        a2.abs() < 1.0 && a1.abs() < 1.0 + a2
    }
}

/// Validated compensator settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpactConfig {
    model: ImpactModel,
    window_s: f64,
    fade_s: f64,
    gain: f64,
}

impl ImpactConfig {
    /// Checks and builds the settings: finite coefficients, a stable model, `window_s > 0`,
    /// `0 ≤ fade_s ≤ window_s`, `0 ≤ gain ≤ 2` (1 = subtract the model as identified).
    ///
    /// # Errors
    /// [`ConfigError`] naming [`Param::ImpactModel`], [`Param::ImpactWindow`],
    /// [`Param::ImpactFade`] or [`Param::ImpactGain`].
    pub fn new(
        model: ImpactModel,
        window_s: f64,
        fade_s: f64,
        gain: f64,
    ) -> Result<Self, ConfigError> {
        for &c in model.b.iter().chain(model.a.iter()) {
            if !c.is_finite() {
                return Err(ConfigError::NonFinite {
                    param: Param::ImpactModel,
                    value: c,
                });
            }
        }
        if !model.is_stable() {
            return Err(ConfigError::UnstableModel {
                a1: model.a[0],
                a2: model.a[1],
            });
        }
        if !window_s.is_finite() {
            return Err(ConfigError::NonFinite {
                param: Param::ImpactWindow,
                value: window_s,
            });
        }
        if window_s <= 0.0 {
            return Err(ConfigError::NotPositive {
                param: Param::ImpactWindow,
                value: window_s,
            });
        }
        if !(0.0..=window_s).contains(&fade_s) {
            return Err(ConfigError::OutOfRange {
                param: Param::ImpactFade,
                value: fade_s,
                min: 0.0,
                max: window_s,
            });
        }
        if !(0.0..=2.0).contains(&gain) {
            return Err(ConfigError::OutOfRange {
                param: Param::ImpactGain,
                value: gain,
                min: 0.0,
                max: 2.0,
            });
        }
        Ok(Self {
            model,
            window_s,
            fade_s,
            gain,
        })
    }

    /// The model.
    #[must_use]
    pub const fn model(&self) -> ImpactModel {
        self.model
    }

    /// Window length after contact, s.
    #[must_use]
    pub const fn window_s(&self) -> f64 {
        self.window_s
    }

    /// Fade-out length at the end of the window, s.
    #[must_use]
    pub const fn fade_s(&self) -> f64 {
        self.fade_s
    }

    /// Gain on the model (1 = as identified).
    #[must_use]
    pub const fn gain(&self) -> f64 {
        self.gain
    }
}

/// Whether impact compensation runs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum ImpactCompensation {
    /// The thesis's scheme: nothing is subtracted (default).
    #[default]
    Off,
    /// Subtract the predicted impact transient after contact.
    On(ImpactConfig),
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct ImpactState {
    s1: f64,
    s2: f64,
}

impl ImpactState {
    /// DF-II transposed step.
    fn step(&mut self, m: &ImpactModel, x: f64) -> f64 {
        let y = m.b[0] * x + self.s1;
        self.s1 = m.b[1] * x - m.a[0] * y + self.s2;
        self.s2 = m.b[2] * x - m.a[1] * y;
        y
    }
}

/// The running compensator (one per axis).
///
/// ```
/// use mrac::impact::{ImpactCompensator, ImpactConfig, ImpactModel};
/// // a decaying impulse 0.5·0.8ⁿ N per mm/s, 0.2 s window, no fade
/// let m = ImpactModel { b: [0.5, 0.0, 0.0], a: [-0.8, 0.0] };
/// let mut c = ImpactCompensator::new(ImpactConfig::new(m, 0.2, 0.0, 1.0).unwrap());
/// c.trigger(30.0).unwrap(); // contact at 30 mm/s
/// let dt = 0.01;
/// assert!((c.next(dt).unwrap() - 15.0).abs() < 1e-12);
/// assert!((c.next(dt).unwrap() - 12.0).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpactCompensator {
    cfg: ImpactConfig,
    state: ImpactState,
    input: f64,
    elapsed_s: f64,
    active: bool,
    last_n: f64,
}

impl ImpactCompensator {
    /// An idle compensator.
    #[must_use]
    pub const fn new(cfg: ImpactConfig) -> Self {
        Self {
            cfg,
            state: ImpactState { s1: 0.0, s2: 0.0 },
            input: 0.0,
            elapsed_s: 0.0,
            active: false,
            last_n: 0.0,
        }
    }

    /// The settings.
    #[must_use]
    pub const fn config(&self) -> ImpactConfig {
        self.cfg
    }

    /// Whether a transient is being subtracted.
    #[must_use]
    pub const fn is_active(&self) -> bool {
        self.active
    }

    /// The last predicted (subtracted) force, N.
    #[must_use]
    pub const fn last_prediction_n(&self) -> f64 {
        self.last_n
    }

    /// Back to idle.
    pub fn reset(&mut self) {
        *self = Self::new(self.cfg);
    }

    /// Starts a transient for a contact at `approach_speed_mm_s` (signed along the axis); the
    /// next [`Self::next`] returns `h[0]`.
    ///
    /// # Errors
    /// [`Fault::NonFiniteState`] for a non-finite speed (the compensator stays idle).
    pub fn trigger(&mut self, approach_speed_mm_s: f64) -> Result<(), Fault> {
        self.reset();
        if !approach_speed_mm_s.is_finite() {
            return Err(Fault::NonFiniteState);
        }
        self.input = approach_speed_mm_s * self.cfg.gain;
        self.active = true;
        Ok(())
    }

    /// The force to subtract in this sample, N (0 when idle); advances by `dt_s`.
    ///
    /// # Errors
    /// [`Fault::NonFiniteDt`] / [`Fault::NonPositiveDt`] for a bad step, or
    /// [`Fault::NonFiniteState`] if the prediction overflows; the compensator then goes idle.
    pub fn next(&mut self, dt_s: f64) -> Result<f64, Fault> {
        if !self.active {
            return Ok(0.0);
        }
        if !dt_s.is_finite() {
            self.reset();
            return Err(Fault::NonFiniteDt);
        }
        if dt_s <= 0.0 {
            self.reset();
            return Err(Fault::NonPositiveDt);
        }
        let t = self.elapsed_s;
        if t >= self.cfg.window_s {
            self.reset();
            return Ok(0.0);
        }
        let x = self.input;
        self.input = 0.0;
        let y = self.state.step(&self.cfg.model, x);
        let fade_start = self.cfg.window_s - self.cfg.fade_s;
        let w = if t <= fade_start || self.cfg.fade_s <= 0.0 {
            1.0
        } else {
            1.0 - (t - fade_start) / self.cfg.fade_s
        };
        let out = w * y;
        if !out.is_finite() {
            self.reset();
            return Err(Fault::NonFiniteState);
        }
        self.elapsed_s = t + dt_s;
        self.last_n = out;
        Ok(out)
    }
}
