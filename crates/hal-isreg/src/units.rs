//! Conversions between physical motor units and LM628 words.
//!
//! * Position: **4096 counts per motor revolution** (1024-line encoder emulation × 4,
//!   docs/reference/hardware.md §2, §3), i.e. 4096/360 = 11.378 counts per motor degree.
//! * Velocity: 16.16 fixed point, counts per sample: `word = v[deg/s] · 4096/360 · T_s · 2^16`.
//! * Acceleration: 16.16, counts per sample²: `word = a[deg/s²] · 4096/360 · T_s² · 2^16`.
//!
//! Every conversion checks finiteness and the LM628 data ranges (docs/reference/hardware.md §1.4) and returns a
//! typed [`UnitError`] instead of saturating silently.

use core::fmt;

/// Counts per motor revolution.
pub const COUNTS_PER_REV: u32 = 4096;
/// Counts per motor degree (4096/360).
pub const COUNTS_PER_DEG: f64 = 4096.0 / 360.0;
/// Scale of the 16.16 fixed-point format.
pub const FIXED_ONE: f64 = 65536.0;

/// Which quantity a [`UnitError`] is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// A position in motor degrees.
    PositionDeg,
    /// A velocity in motor degrees per second.
    VelocityDegPerS,
    /// An acceleration in motor degrees per second².
    AccelerationDegPerS2,
    /// A sample period in seconds.
    SamplePeriodS,
    /// A position-error threshold in counts.
    ErrorThresholdCounts,
    /// A position / breakpoint in counts.
    PositionCounts,
    /// A 16.16 velocity or acceleration word.
    VelAccWord,
}

impl Quantity {
    const fn name(self) -> &'static str {
        match self {
            Self::PositionDeg => "position (motor deg)",
            Self::VelocityDegPerS => "velocity (motor deg/s)",
            Self::AccelerationDegPerS2 => "acceleration (motor deg/s^2)",
            Self::SamplePeriodS => "sample period (s)",
            Self::ErrorThresholdCounts => "position-error threshold (counts)",
            Self::PositionCounts => "position (counts)",
            Self::VelAccWord => "16.16 velocity/acceleration word",
        }
    }
}

/// A unit conversion or range check failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UnitError {
    /// The input was NaN or infinite.
    NotFinite {
        /// Which input.
        quantity: Quantity,
    },
    /// The input was negative where only magnitudes are allowed.
    Negative {
        /// Which input.
        quantity: Quantity,
        /// The offending value in the quantity's unit.
        value: f64,
    },
    /// The converted value lies outside the LM628 range.
    OutOfRange {
        /// Which input.
        quantity: Quantity,
        /// The offending value in the quantity's unit.
        value: f64,
        /// The largest allowed magnitude in the same unit.
        limit: f64,
    },
}

impl fmt::Display for UnitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NotFinite { quantity } => write!(f, "{} is not finite", quantity.name()),
            Self::Negative { quantity, value } => {
                write!(f, "{} must not be negative, got {value}", quantity.name())
            }
            Self::OutOfRange {
                quantity,
                value,
                limit,
            } => write!(
                f,
                "{} = {value} is outside the LM628 range (|x| <= {limit})",
                quantity.name()
            ),
        }
    }
}

impl core::error::Error for UnitError {}

/// A validated LM628 sample period (finite, 1 µs … 1 s).
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd)]
pub struct SamplePeriod {
    s: f64,
}

impl SamplePeriod {
    /// The project default, 1/640 s (SPEC "values"; docs/reference/hardware.md §5.1).
    pub const DEFAULT: Self = Self { s: 1.0 / 640.0 };

    /// Validates a period in seconds.
    ///
    /// # Errors
    /// [`UnitError::NotFinite`] or [`UnitError::OutOfRange`] outside 1 µs … 1 s.
    pub fn from_s(s: f64) -> Result<Self, UnitError> {
        let quantity = Quantity::SamplePeriodS;
        if !s.is_finite() {
            return Err(UnitError::NotFinite { quantity });
        }
        if !(1e-6..=1.0).contains(&s) {
            return Err(UnitError::OutOfRange {
                quantity,
                value: s,
                limit: 1.0,
            });
        }
        Ok(Self { s })
    }

    /// The period from the chip clock, T_s = 2048/f_clk (docs/reference/hardware.md §1.4).
    ///
    /// # Errors
    /// As [`SamplePeriod::from_s`].
    pub fn from_clock_hz(f_clk_hz: f64) -> Result<Self, UnitError> {
        if !f_clk_hz.is_finite() {
            return Err(UnitError::NotFinite {
                quantity: Quantity::SamplePeriodS,
            });
        }
        Self::from_s(2048.0 / f_clk_hz)
    }

    /// The period in seconds.
    #[must_use]
    pub const fn as_s(self) -> f64 {
        self.s
    }
}

impl Default for SamplePeriod {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Rounds half away from zero without `std` (`|x|` must fit in i64).
#[inline]
pub(crate) fn round_i64(x: f64) -> i64 {
    if x >= 0.0 {
        (x + 0.5) as i64
    } else {
        -((-x + 0.5) as i64)
    }
}

fn check_finite(x: f64, quantity: Quantity) -> Result<(), UnitError> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(UnitError::NotFinite { quantity })
    }
}

/// Motor degrees → position counts (rounded), checked against the ±2^30 command range.
///
/// # Errors
/// Non-finite input or a result outside 0xC0000000…0x3FFFFFFF.
pub fn deg_to_counts(deg: f64) -> Result<i32, UnitError> {
    let quantity = Quantity::PositionDeg;
    check_finite(deg, quantity)?;
    let limit = f64::from(super::lm628::POSITION_MAX_COUNTS) / COUNTS_PER_DEG;
    let c = deg * COUNTS_PER_DEG;
    if !(f64::from(super::lm628::POSITION_MIN_COUNTS)
        ..=f64::from(super::lm628::POSITION_MAX_COUNTS))
        .contains(&c)
    {
        return Err(UnitError::OutOfRange {
            quantity,
            value: deg,
            limit,
        });
    }
    Ok(round_i64(c) as i32)
}

/// Position counts → motor degrees.
#[must_use]
pub fn counts_to_deg(counts: i32) -> f64 {
    f64::from(counts) / COUNTS_PER_DEG
}

/// Speed magnitude (motor deg/s, ≥ 0) → 16.16 counts/sample velocity word.
///
/// # Errors
/// Non-finite or negative input, or a word above 0x3FFFFFFF.
pub fn velocity_word_from_deg_s(speed_deg_s: f64, ts: SamplePeriod) -> Result<u32, UnitError> {
    magnitude_word(
        speed_deg_s,
        COUNTS_PER_DEG * ts.s * FIXED_ONE,
        Quantity::VelocityDegPerS,
    )
}

/// Signed velocity (motor deg/s) → (16.16 magnitude word, forward?) for velocity mode.
///
/// # Errors
/// Non-finite input or a magnitude above 0x3FFFFFFF.
pub fn signed_velocity_from_deg_s(
    v_deg_s: f64,
    ts: SamplePeriod,
) -> Result<(u32, bool), UnitError> {
    check_finite(v_deg_s, Quantity::VelocityDegPerS)?;
    let w = velocity_word_from_deg_s(v_deg_s.abs(), ts).map_err(|e| match e {
        UnitError::OutOfRange {
            quantity, limit, ..
        } => UnitError::OutOfRange {
            quantity,
            value: v_deg_s,
            limit,
        },
        other => other,
    })?;
    Ok((w, v_deg_s >= 0.0))
}

/// 16.16 counts/sample velocity word → motor deg/s.
#[must_use]
pub fn deg_s_from_velocity_word(word: u32, ts: SamplePeriod) -> f64 {
    f64::from(word) / (COUNTS_PER_DEG * ts.s * FIXED_ONE)
}

/// Signed 16.16 counts/sample (RDDV) → motor deg/s.
#[must_use]
pub fn deg_s_from_signed_velocity_fp(fp: i32, ts: SamplePeriod) -> f64 {
    f64::from(fp) / (COUNTS_PER_DEG * ts.s * FIXED_ONE)
}

/// Integer counts/sample (RDRV) → motor deg/s.
#[must_use]
pub fn deg_s_from_counts_per_sample(counts: i32, ts: SamplePeriod) -> f64 {
    f64::from(counts) / (COUNTS_PER_DEG * ts.s)
}

/// Acceleration magnitude (motor deg/s², ≥ 0) → 16.16 counts/sample² word.
///
/// # Errors
/// Non-finite or negative input, or a word above 0x3FFFFFFF.
pub fn accel_word_from_deg_s2(accel_deg_s2: f64, ts: SamplePeriod) -> Result<u32, UnitError> {
    magnitude_word(
        accel_deg_s2,
        COUNTS_PER_DEG * ts.s * ts.s * FIXED_ONE,
        Quantity::AccelerationDegPerS2,
    )
}

/// 16.16 counts/sample² word → motor deg/s².
#[must_use]
pub fn deg_s2_from_accel_word(word: u32, ts: SamplePeriod) -> f64 {
    f64::from(word) / (COUNTS_PER_DEG * ts.s * ts.s * FIXED_ONE)
}

fn magnitude_word(x: f64, scale: f64, quantity: Quantity) -> Result<u32, UnitError> {
    check_finite(x, quantity)?;
    if x < 0.0 {
        return Err(UnitError::Negative { quantity, value: x });
    }
    let max = f64::from(super::lm628::VEL_ACC_MAX_WORD);
    let w = x * scale;
    if w > max {
        return Err(UnitError::OutOfRange {
            quantity,
            value: x,
            limit: max / scale,
        });
    }
    Ok(round_i64(w) as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_revolution_is_4096_counts() {
        assert_eq!(deg_to_counts(360.0), Ok(4096));
        assert_eq!(deg_to_counts(-360.0), Ok(-4096));
        assert!((counts_to_deg(4096) - 360.0).abs() < 1e-12);
    }

    #[test]
    fn velocity_word_independent_reference() {
        // 1 rev/s at 640 Hz: 4096/640 = 6.4 counts/sample = 6.4·65536 = 419430.4 → 419430
        let w = velocity_word_from_deg_s(360.0, SamplePeriod::DEFAULT).unwrap();
        assert_eq!(w, 419_430);
        // acceleration 1 rev/s²: 4096/640² = 0.01 counts/sample² → 655.36 → 655
        let a = accel_word_from_deg_s2(360.0, SamplePeriod::DEFAULT).unwrap();
        assert_eq!(a, 655);
        let back = deg_s_from_velocity_word(w, SamplePeriod::DEFAULT);
        assert!((back - 360.0).abs() < 360.0 / 419_430.0);
    }

    #[test]
    fn range_and_finiteness_errors() {
        let ts = SamplePeriod::DEFAULT;
        assert!(matches!(
            velocity_word_from_deg_s(f64::NAN, ts),
            Err(UnitError::NotFinite { .. })
        ));
        assert!(matches!(
            velocity_word_from_deg_s(-1.0, ts),
            Err(UnitError::Negative { .. })
        ));
        // limit: 0x3FFFFFFF/65536 = 16384 counts/sample = 16384·640/4096 rev/s = 2560 rev/s
        assert!(velocity_word_from_deg_s(2559.0 * 360.0, ts).is_ok());
        assert!(matches!(
            velocity_word_from_deg_s(2561.0 * 360.0, ts),
            Err(UnitError::OutOfRange { .. })
        ));
        assert!(deg_to_counts(1e9).is_err());
        assert!(deg_to_counts(f64::INFINITY).is_err());
        assert_eq!(signed_velocity_from_deg_s(-360.0, ts), Ok((419_430, false)));
        assert!(SamplePeriod::from_s(0.0).is_err());
        let t = SamplePeriod::from_clock_hz(8e6).unwrap();
        assert!((t.as_s() - 256e-6).abs() < 1e-15);
    }
}
