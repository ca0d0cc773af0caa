//! Contact detection: force threshold with hysteresis, latched or re-armed.

use crate::error::{ConfigError, Param, finite, non_negative};

/// What happens after contact is lost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ContactLatch {
    /// Once made, contact stays on until [`ContactDetector::reset`] (the thesis: its switching
    /// integrators trigger once, §4.1).
    #[default]
    Latched,
    /// Contact is lost when the force falls below the off threshold and can be made again.
    Rearm,
}

/// Which force component counts as pressing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ContactPolarity {
    /// `|F|` (either direction).
    #[default]
    Magnitude,
    /// `+F` (the (3.2) convention with the surface at `+x`, as §5.1's z axis).
    Positive,
    /// `−F` (surface at `−x`, e.g. the base z axis pointing up in §5.2, `Fr = −40 N`).
    Negative,
}

/// Validated contact-detector settings (thresholds in N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactConfig {
    on_threshold_n: f64,
    off_threshold_n: f64,
    latch: ContactLatch,
    polarity: ContactPolarity,
}

impl ContactConfig {
    /// Default detector: on at 1 N, off below 0.5 N, latched, magnitude. The thesis prints no
    /// threshold (UNVERIFIED values, parameters).
    pub const DEFAULT: Self = Self {
        on_threshold_n: 1.0,
        off_threshold_n: 0.5,
        latch: ContactLatch::Latched,
        polarity: ContactPolarity::Magnitude,
    };

    /// Settings with `0 ≤ off ≤ on` (N).
    ///
    /// # Errors
    /// [`ConfigError`] naming the threshold, or [`ConfigError::InvertedHysteresis`].
    pub fn new(
        on_threshold_n: f64,
        off_threshold_n: f64,
        latch: ContactLatch,
        polarity: ContactPolarity,
    ) -> Result<Self, ConfigError> {
        non_negative(Param::ContactOnThreshold, on_threshold_n)?;
        finite(Param::ContactOffThreshold, off_threshold_n)?;
        non_negative(Param::ContactOffThreshold, off_threshold_n)?;
        if off_threshold_n > on_threshold_n {
            return Err(ConfigError::InvertedHysteresis {
                on_n: on_threshold_n,
                off_n: off_threshold_n,
            });
        }
        Ok(Self {
            on_threshold_n,
            off_threshold_n,
            latch,
            polarity,
        })
    }

    /// Threshold to make contact, N.
    #[must_use]
    pub const fn on_threshold_n(&self) -> f64 {
        self.on_threshold_n
    }

    /// Threshold below which contact is lost (re-armed mode), N.
    #[must_use]
    pub const fn off_threshold_n(&self) -> f64 {
        self.off_threshold_n
    }

    /// Latched or re-armed.
    #[must_use]
    pub const fn latch(&self) -> ContactLatch {
        self.latch
    }

    /// Polarity.
    #[must_use]
    pub const fn polarity(&self) -> ContactPolarity {
        self.polarity
    }
}

impl Default for ContactConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// A change of contact state reported by [`ContactDetector::update`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactEvent {
    /// No change.
    None,
    /// Contact was made in this sample.
    Made,
    /// Contact was lost in this sample (re-armed mode only).
    Lost,
}

/// Force-threshold contact detector with hysteresis.
///
/// ```
/// use mrac::{ContactConfig, ContactDetector, ContactEvent, ContactLatch, ContactPolarity};
/// let cfg = ContactConfig::new(2.0, 1.0, ContactLatch::Rearm, ContactPolarity::Positive).unwrap();
/// let mut d = ContactDetector::new(cfg);
/// assert_eq!(d.update(1.5), ContactEvent::None);
/// assert_eq!(d.update(2.0), ContactEvent::Made);
/// assert_eq!(d.update(1.2), ContactEvent::None); // hysteresis
/// assert_eq!(d.update(0.9), ContactEvent::Lost);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactDetector {
    config: ContactConfig,
    in_contact: bool,
}

impl ContactDetector {
    /// A detector, not in contact.
    #[must_use]
    pub const fn new(config: ContactConfig) -> Self {
        Self {
            config,
            in_contact: false,
        }
    }

    /// Settings.
    #[must_use]
    pub const fn config(&self) -> &ContactConfig {
        &self.config
    }

    /// Whether in contact.
    #[must_use]
    pub const fn in_contact(&self) -> bool {
        self.in_contact
    }

    /// Back to "no contact".
    pub fn reset(&mut self) {
        self.in_contact = false;
    }

    /// Force the state (e.g. from an external contact sensor).
    pub fn set_in_contact(&mut self, in_contact: bool) -> ContactEvent {
        let ev = match (self.in_contact, in_contact) {
            (false, true) => ContactEvent::Made,
            (true, false) => ContactEvent::Lost,
            _ => ContactEvent::None,
        };
        self.in_contact = in_contact;
        ev
    }

    /// Feed one (filtered) force sample, N. A non-finite sample changes nothing.
    pub fn update(&mut self, force_n: f64) -> ContactEvent {
        if !force_n.is_finite() {
            return ContactEvent::None;
        }
        let s = match self.config.polarity {
            ContactPolarity::Magnitude => force_n.abs(),
            ContactPolarity::Positive => force_n,
            ContactPolarity::Negative => -force_n,
        };
        if !self.in_contact {
            if s >= self.config.on_threshold_n {
                self.in_contact = true;
                return ContactEvent::Made;
            }
        } else if self.config.latch == ContactLatch::Rearm && s < self.config.off_threshold_n {
            self.in_contact = false;
            return ContactEvent::Lost;
        }
        ContactEvent::None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn latched_detector_never_releases_and_polarity_counts() {
        let mut d = ContactDetector::new(ContactConfig::DEFAULT);
        assert_eq!(d.update(-1.5), ContactEvent::Made);
        assert_eq!(d.update(0.0), ContactEvent::None);
        assert!(d.in_contact());
        let cfg =
            ContactConfig::new(1.0, 0.5, ContactLatch::Latched, ContactPolarity::Negative).unwrap();
        let mut d = ContactDetector::new(cfg);
        assert_eq!(d.update(5.0), ContactEvent::None);
        assert_eq!(d.update(f64::NAN), ContactEvent::None);
        assert_eq!(d.update(-5.0), ContactEvent::Made);
    }

    #[test]
    fn config_errors_are_typed() {
        assert_eq!(
            ContactConfig::new(1.0, 2.0, ContactLatch::Rearm, ContactPolarity::Magnitude),
            Err(ConfigError::InvertedHysteresis {
                on_n: 1.0,
                off_n: 2.0
            })
        );
        assert!(matches!(
            ContactConfig::new(-1.0, 0.0, ContactLatch::Rearm, ContactPolarity::Magnitude),
            Err(ConfigError::Negative {
                param: Param::ContactOnThreshold,
                ..
            })
        ));
    }
}
