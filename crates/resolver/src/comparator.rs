//! The module's protective circuit: a comparator that switches the servo amplifiers off when the
//! converter loses track [TH §2.2], latched until reset.

use crate::error::ResolverError;

/// Thresholds of the loss-of-track comparator. `None` disables a criterion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComparatorParams {
    /// Trip when |VCO rate| exceeds this, rev/s. This is the thesis's circuit: a comparator on
    /// the VCO voltage (equivalently VEL = rate·4096/K2 volts). UNVERIFIED default 100 rev/s,
    /// twice the motors' ≈ 50 rev/s no-load speed.
    pub velocity_threshold_rps: Option<f64>,
    /// Trip when the true tracking error |θ − φ| (wrapped to ±π) exceeds this, radians. An
    /// observer the twin adds (it knows θ); the real module had only the VCO criterion.
    /// UNVERIFIED default 10°.
    pub error_threshold_rad: Option<f64>,
}

impl Default for ComparatorParams {
    fn default() -> Self {
        Self {
            velocity_threshold_rps: Some(100.0),
            error_threshold_rad: Some(10.0_f64.to_radians()),
        }
    }
}

impl ComparatorParams {
    /// Checks the thresholds (each must be finite and > 0 when enabled).
    ///
    /// # Errors
    /// [`ResolverError::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<(), ResolverError> {
        if let Some(v) = self.velocity_threshold_rps {
            if !(v.is_finite() && v > 0.0) {
                return Err(ResolverError::InvalidParameter {
                    name: "velocity_threshold_rps",
                    value: v,
                });
            }
        }
        if let Some(e) = self.error_threshold_rad {
            if !(e.is_finite() && e > 0.0) {
                return Err(ResolverError::InvalidParameter {
                    name: "error_threshold_rad",
                    value: e,
                });
            }
        }
        Ok(())
    }
}

/// Why the comparator tripped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TripCause {
    /// |VCO rate| (VEL) exceeded its threshold.
    Velocity,
    /// |θ − φ| exceeded its threshold.
    TrackingError,
    /// A non-finite value reached the comparator (fail-safe trip).
    InvalidSignal,
}

/// Latched loss-of-track comparator: once tripped, the servo-enable output stays low until
/// [`LossOfTrackComparator::reset`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LossOfTrackComparator {
    params: ComparatorParams,
    trip: Option<TripCause>,
}

impl LossOfTrackComparator {
    /// A comparator with the given thresholds, not tripped.
    ///
    /// # Errors
    /// [`ResolverError::InvalidParameter`] for a bad threshold.
    pub fn new(params: ComparatorParams) -> Result<Self, ResolverError> {
        params.validate()?;
        Ok(Self { params, trip: None })
    }

    /// The thresholds.
    #[must_use]
    pub fn params(&self) -> &ComparatorParams {
        &self.params
    }

    /// Evaluates the comparator for the current VCO rate (rev/s) and tracking error (rad);
    /// returns the servo-enable signal (`false` = servo amplifiers off).
    pub fn update(&mut self, velocity_rps: f64, error_rad: f64) -> bool {
        if self.trip.is_none() {
            if !(velocity_rps.is_finite() && error_rad.is_finite()) {
                self.trip = Some(TripCause::InvalidSignal);
            } else if self
                .params
                .velocity_threshold_rps
                .is_some_and(|t| velocity_rps.abs() > t)
            {
                self.trip = Some(TripCause::Velocity);
            } else if self
                .params
                .error_threshold_rad
                .is_some_and(|t| error_rad.abs() > t)
            {
                self.trip = Some(TripCause::TrackingError);
            }
        }
        self.trip.is_none()
    }

    /// Servo-enable output (`false` once tripped, until reset).
    #[must_use]
    pub fn servo_enabled(&self) -> bool {
        self.trip.is_none()
    }

    /// The latched trip cause, if tripped.
    #[must_use]
    pub fn trip_cause(&self) -> Option<TripCause> {
        self.trip
    }

    /// Clears the latch (the servo may be enabled again at the next [`update`](Self::update)
    /// if the condition has gone).
    pub fn reset(&mut self) {
        self.trip = None;
    }
}
