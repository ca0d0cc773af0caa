//! Small `Copy` error types: configuration errors (typed, naming the parameter) and run-time
//! faults of a control step.

use core::fmt;

/// A configuration parameter of this crate, named as in the thesis where it has a name there.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Param {
    /// Impedance inertia `m` of (3.1), N·s²/mm.
    Mass,
    /// Impedance damping `b` of (3.1), N·s/mm.
    Damping,
    /// Impedance stiffness `k` of (3.1), N/mm.
    Stiffness,
    /// Reference-model damping ratio `ζ` of (3.10).
    Zeta,
    /// Reference-model undamped natural frequency `ω` of (3.10), rad/s.
    Omega,
    /// Integral gain `a1` of the `f(t)` law (3.38), mm/(N·s).
    A1,
    /// Proportional gain `a2` of the `f(t)` law (3.38), mm/N.
    A2,
    /// Integral gain `b1` of the `kp(t)` law (3.38), mm/(N³·s).
    B1,
    /// Proportional gain `b2` of the `kp(t)` law (3.38), mm/N³.
    B2,
    /// Integral gain `c1` of the `kd(t)` law (3.38), mm·s/N³.
    C1,
    /// Proportional gain `c2` of the `kd(t)` law (3.38), mm·s²/N³.
    C2,
    /// Weight `wp` of `q = wp ε + wd ε̇` (dimensionless).
    Wp,
    /// Weight `wd` of `q = wp ε + wd ε̇`, s.
    Wd,
    /// Initial value `kp(0)` of the proportional adaptive gain, mm/N.
    Kp0,
    /// Initial value `kd(0)` of the derivative adaptive gain, mm·s/N.
    Kd0,
    /// Bounds of the integrated part of `f(t)`, mm.
    FIntegralBounds,
    /// Bounds of the integrated part of `kp(t)`, mm/N.
    KpIntegralBounds,
    /// Bounds of the integrated part of `kd(t)`, mm·s/N.
    KdIntegralBounds,
    /// Contact-detector threshold to make contact, N.
    ContactOnThreshold,
    /// Contact-detector threshold to lose contact, N.
    ContactOffThreshold,
    /// Reference force `fR`, N.
    ReferenceForce,
    /// IIR/Butterworth filter order.
    FilterOrder,
    /// Butterworth cut-off frequency, Hz.
    CutoffFrequency,
    /// Filter sample rate, Hz.
    SampleRate,
    /// IIR filter coefficients.
    FilterCoefficients,
    /// PID proportional gain, mm/N.
    PidKp,
    /// PID integral gain, mm/(N·s).
    PidKi,
    /// PID derivative gain, mm·s/N.
    PidKd,
    /// PID output (position correction) limit, mm.
    PidOutputLimit,
    /// Time constant of a derivative low-pass, s.
    DerivativeTimeConstant,
    /// Impact-compensation model coefficients (N per mm/s).
    ImpactModel,
    /// Impact-compensation window after contact, s.
    ImpactWindow,
    /// Impact-compensation fade-out length, s.
    ImpactFade,
    /// Impact-compensation gain on the model, -.
    ImpactGain,
    /// σ-modification (leakage) rate of the `f(t)` integral, 1/s.
    FLeakage,
    /// σ-modification (leakage) rate of the `kp(t)` integral, 1/s.
    KpLeakage,
    /// σ-modification (leakage) rate of the `kd(t)` integral, 1/s.
    KdLeakage,
}

impl Param {
    /// The parameter's name with its unit, as used in messages.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Mass => "impedance mass m [N·s²/mm]",
            Self::Damping => "impedance damping b [N·s/mm]",
            Self::Stiffness => "impedance stiffness k [N/mm]",
            Self::Zeta => "reference-model damping ratio ζ [-]",
            Self::Omega => "reference-model natural frequency ω [rad/s]",
            Self::A1 => "adaptive gain a1 [mm/(N·s)]",
            Self::A2 => "adaptive gain a2 [mm/N]",
            Self::B1 => "adaptive gain b1 [mm/(N³·s)]",
            Self::B2 => "adaptive gain b2 [mm/N³]",
            Self::C1 => "adaptive gain c1 [mm·s/N³]",
            Self::C2 => "adaptive gain c2 [mm·s²/N³]",
            Self::Wp => "weight wp [-]",
            Self::Wd => "weight wd [s]",
            Self::Kp0 => "initial gain kp(0) [mm/N]",
            Self::Kd0 => "initial gain kd(0) [mm·s/N]",
            Self::FIntegralBounds => "f(t) integral bounds [mm]",
            Self::KpIntegralBounds => "kp(t) integral bounds [mm/N]",
            Self::KdIntegralBounds => "kd(t) integral bounds [mm·s/N]",
            Self::ContactOnThreshold => "contact-on threshold [N]",
            Self::ContactOffThreshold => "contact-off threshold [N]",
            Self::ReferenceForce => "reference force fR [N]",
            Self::FilterOrder => "filter order [-]",
            Self::CutoffFrequency => "cut-off frequency [Hz]",
            Self::SampleRate => "sample rate [Hz]",
            Self::FilterCoefficients => "filter coefficients",
            Self::PidKp => "PID gain Kp [mm/N]",
            Self::PidKi => "PID gain Ki [mm/(N·s)]",
            Self::PidKd => "PID gain Kd [mm·s/N]",
            Self::PidOutputLimit => "PID output limit [mm]",
            Self::DerivativeTimeConstant => "derivative filter time constant [s]",
            Self::ImpactModel => "impact model coefficients [N/(mm/s)]",
            Self::ImpactWindow => "impact compensation window [s]",
            Self::ImpactFade => "impact compensation fade [s]",
            Self::ImpactGain => "impact compensation gain [-]",
            Self::FLeakage => "f(t) leakage rate σ_f [1/s]",
            Self::KpLeakage => "kp(t) leakage rate σ_kp [1/s]",
            Self::KdLeakage => "kd(t) leakage rate σ_kd [1/s]",
        }
    }
}

impl fmt::Display for Param {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Why a configuration was rejected.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ConfigError {
    /// The parameter is NaN or infinite.
    NonFinite {
        /// Which parameter.
        param: Param,
        /// Its value.
        value: f64,
    },
    /// The parameter must be strictly positive.
    NotPositive {
        /// Which parameter.
        param: Param,
        /// Its value.
        value: f64,
    },
    /// The parameter must not be negative.
    Negative {
        /// Which parameter.
        param: Param,
        /// Its value.
        value: f64,
    },
    /// The Lyapunov stability condition (3.31) `wp/wd < 2ζω` does not hold.
    LyapunovCondition {
        /// `wp/wd`, 1/s.
        wp_over_wd: f64,
        /// `2ζω`, 1/s.
        two_zeta_omega: f64,
    },
    /// A `(low, high)` pair has `low > high`, or an end is NaN, or the interval excludes 0.
    InvalidBounds {
        /// Which bounds.
        param: Param,
        /// Lower end.
        low: f64,
        /// Upper end.
        high: f64,
    },
    /// The contact-off threshold is above the contact-on threshold (negative hysteresis).
    InvertedHysteresis {
        /// Threshold to make contact, N.
        on_n: f64,
        /// Threshold to lose contact, N.
        off_n: f64,
    },
    /// Filter order outside `1..=MAX_ORDER`.
    FilterOrder {
        /// Requested order.
        order: usize,
        /// Largest supported order.
        max: usize,
    },
    /// The cut-off is not strictly between 0 and the Nyquist frequency.
    CutoffAboveNyquist {
        /// Cut-off, Hz.
        cutoff_hz: f64,
        /// Sample rate, Hz.
        sample_rate_hz: f64,
    },
    /// IIR coefficient slices are empty, of different lengths, too long, or `a[0] == 0`.
    FilterCoefficients {
        /// Length of `b`.
        b_len: usize,
        /// Length of `a`.
        a_len: usize,
    },
    /// The parameter lies outside `[min, max]`.
    OutOfRange {
        /// Which parameter.
        param: Param,
        /// Its value.
        value: f64,
        /// Lowest allowed value.
        min: f64,
        /// Highest allowed value.
        max: f64,
    },
    /// The impact model `1 + a1 z⁻¹ + a2 z⁻²` has a pole on or outside the unit circle.
    UnstableModel {
        /// `a1`.
        a1: f64,
        /// `a2`.
        a2: f64,
    },
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NonFinite { param, value } => write!(f, "{param} must be finite, got {value}"),
            Self::NotPositive { param, value } => write!(f, "{param} must be > 0, got {value}"),
            Self::Negative { param, value } => write!(f, "{param} must be >= 0, got {value}"),
            Self::LyapunovCondition {
                wp_over_wd,
                two_zeta_omega,
            } => write!(
                f,
                "Lyapunov condition (3.31) wp/wd < 2ζω violated: wp/wd = {wp_over_wd} 1/s, 2ζω = {two_zeta_omega} 1/s"
            ),
            Self::InvalidBounds { param, low, high } => write!(
                f,
                "{param}: need low <= 0 <= high and no NaN, got [{low}, {high}]"
            ),
            Self::InvertedHysteresis { on_n, off_n } => write!(
                f,
                "contact-off threshold {off_n} N must not exceed contact-on threshold {on_n} N"
            ),
            Self::FilterOrder { order, max } => {
                write!(f, "filter order must be in 1..={max}, got {order}")
            }
            Self::CutoffAboveNyquist {
                cutoff_hz,
                sample_rate_hz,
            } => write!(
                f,
                "cut-off {cutoff_hz} Hz must lie in (0, {}) Hz for sample rate {sample_rate_hz} Hz",
                0.5 * sample_rate_hz
            ),
            Self::FilterCoefficients { b_len, a_len } => write!(
                f,
                "IIR coefficients need 1..=MAX_ORDER+1 entries each, equal lengths and a[0] != 0 (got b: {b_len}, a: {a_len})"
            ),
            Self::OutOfRange {
                param,
                value,
                min,
                max,
            } => write!(f, "{param} must be in [{min}, {max}], got {value}"),
            Self::UnstableModel { a1, a2 } => write!(
                f,
                "impact model 1 + {a1} z^-1 + {a2} z^-2 has a pole on or outside the unit circle (need |a2| < 1, |a1| < 1 + a2)"
            ),
        }
    }
}

impl core::error::Error for ConfigError {}

/// A run-time fault of one control step. The step that reports it integrated nothing and
/// returned the last safe output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// The force sample was NaN or infinite.
    NonFiniteForce,
    /// The time step was NaN or infinite.
    NonFiniteDt,
    /// The time step was zero or negative.
    NonPositiveDt,
    /// The step would have produced a non-finite state or output (numerical blow-up).
    NonFiniteState,
    /// A non-finite value was passed to a setter (reference force or desired position).
    NonFiniteSetpoint,
}

impl Fault {
    /// The bit of this fault in [`FaultFlags`].
    #[must_use]
    pub const fn bit(self) -> u8 {
        match self {
            Self::NonFiniteForce => 1,
            Self::NonFiniteDt => 2,
            Self::NonPositiveDt => 4,
            Self::NonFiniteState => 8,
            Self::NonFiniteSetpoint => 16,
        }
    }
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::NonFiniteForce => "force sample [N] is not finite; sample rejected, output held",
            Self::NonFiniteDt => "time step dt [s] is not finite; step rejected, output held",
            Self::NonPositiveDt => "time step dt [s] is not > 0; step rejected, output held",
            Self::NonFiniteState => {
                "step would produce a non-finite state; step rejected, output held"
            }
            Self::NonFiniteSetpoint => "setpoint is not finite; setpoint rejected",
        })
    }
}

impl core::error::Error for Fault {}

/// Latched set of [`Fault`]s (a bit set). Cleared only by the owner.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FaultFlags(pub u8);

impl FaultFlags {
    /// No fault.
    pub const NONE: Self = Self(0);

    /// Whether any fault is latched.
    #[must_use]
    pub const fn any(self) -> bool {
        self.0 != 0
    }

    /// Whether `fault` is latched.
    #[must_use]
    pub const fn contains(self, fault: Fault) -> bool {
        self.0 & fault.bit() != 0
    }

    /// Latch `fault`.
    pub fn set(&mut self, fault: Fault) {
        self.0 |= fault.bit();
    }
}

/// Check a value is finite.
pub(crate) fn finite(param: Param, value: f64) -> Result<f64, ConfigError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ConfigError::NonFinite { param, value })
    }
}

/// Check a value is finite and strictly positive.
pub(crate) fn positive(param: Param, value: f64) -> Result<f64, ConfigError> {
    finite(param, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(ConfigError::NotPositive { param, value })
    }
}

/// Check a value is finite and not negative.
pub(crate) fn non_negative(param: Param, value: f64) -> Result<f64, ConfigError> {
    finite(param, value)?;
    if value >= 0.0 {
        Ok(value)
    } else {
        Err(ConfigError::Negative { param, value })
    }
}
