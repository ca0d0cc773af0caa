//! The crate's error type.

use core::fmt;

/// Everything that can go wrong in this crate. Small and `Copy`; no operation panics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ResolverError {
    /// An input angle or voltage was NaN or infinite; the state was left unchanged.
    NonFiniteInput {
        /// Which input (`"theta_rad"`, `"sin_v"`, `"cos_v"`, `"ref_v"`).
        name: &'static str,
    },
    /// An input was finite but outside the range the emulator accepts; state unchanged.
    InputOutOfRange {
        /// Which input.
        name: &'static str,
        /// The value received (rad or V).
        value: f64,
        /// The largest accepted magnitude (same unit).
        limit: f64,
    },
    /// The step length is not finite, shorter than 1 ns or longer than 50 µs (< 20 kHz).
    InvalidStep {
        /// The step length received, in seconds.
        dt_s: f64,
    },
    /// A construction parameter is non-finite or outside its physical range.
    InvalidParameter {
        /// The parameter's field name.
        name: &'static str,
        /// The value received (unit as in the field name).
        value: f64,
    },
}

impl fmt::Display for ResolverError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NonFiniteInput { name } => {
                write!(f, "input `{name}` is not finite (NaN or infinite)")
            }
            Self::InputOutOfRange { name, value, limit } => write!(
                f,
                "input `{name}` = {value} is outside the accepted range ±{limit}"
            ),
            Self::InvalidStep { dt_s } => write!(
                f,
                "step length {dt_s} s is invalid: it must be finite and within [1e-9 s, 50e-6 s] \
                 (step rate >= 20 kHz)"
            ),
            Self::InvalidParameter { name, value } => {
                write!(
                    f,
                    "parameter `{name}` = {value} is non-finite or out of range"
                )
            }
        }
    }
}

impl core::error::Error for ResolverError {}
