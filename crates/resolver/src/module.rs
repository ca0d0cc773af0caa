//! One converter module of the IRb 6: resolver + AD2S90 + protective comparator (+ the serial
//! port), as the simulator wires it to an LM628 channel.

use crate::comparator::{ComparatorParams, LossOfTrackComparator, TripCause};
use crate::converter::{Ad2s90, Ad2s90Params, StepOutput};
use crate::error::ResolverError;
use crate::resolver::{Resolver, ResolverParams};
use crate::serial::{DataLine, SerialReadout};

/// How the resolver signals reach the converter on [`ResolverModule::step`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SignalPath {
    /// The ideal fast path ([`Ad2s90::step`]) when the resolver is ideal (no mismatch, phase
    /// shift, quadrature error, harmonic, noise or signal loss), the envelope path otherwise.
    #[default]
    Auto,
    /// Always the ideal fast path (ignores the resolver's non-idealities and faults).
    Ideal,
    /// Always the envelope path ([`Resolver::envelope`] → [`Ad2s90::step_envelope`]).
    Envelope,
}

/// Parameters of one module.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ModuleParams {
    /// Resolver signal model.
    pub resolver: ResolverParams,
    /// Converter.
    pub converter: Ad2s90Params,
    /// Protective comparator.
    pub comparator: ComparatorParams,
    /// Signal path used by [`ResolverModule::step`].
    pub path: SignalPath,
}

/// Result of one module step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModuleOutput {
    /// The converter's outputs (counts, angle, velocity, …).
    pub converter: StepOutput,
    /// True tracking error `θ − φ`, radians (multi-turn; the comparator uses it modulo 2π,
    /// wrapped to ±π).
    pub tracking_error_rad: f64,
    /// Servo-enable signal from the comparator (`false` = servo amplifiers off, latched).
    pub servo_enabled: bool,
    /// Latched trip cause, if any.
    pub trip: Option<TripCause>,
}

/// Resolver + AD2S90 + loss-of-track comparator + serial port.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResolverModule {
    resolver: Resolver,
    converter: Ad2s90,
    comparator: LossOfTrackComparator,
    serial: SerialReadout,
    path: SignalPath,
}

impl ResolverModule {
    /// A module whose converter is already locked onto the shaft angle `theta0_rad`.
    ///
    /// # Errors
    /// [`ResolverError::InvalidParameter`] for a bad parameter, or a bad `theta0_rad`.
    pub fn new(params: ModuleParams, theta0_rad: f64) -> Result<Self, ResolverError> {
        Ok(Self {
            resolver: Resolver::new(params.resolver)?,
            converter: Ad2s90::locked_at(params.converter, theta0_rad)?,
            comparator: LossOfTrackComparator::new(params.comparator)?,
            serial: SerialReadout::new(),
            path: params.path,
        })
    }

    fn use_envelope(&self) -> bool {
        match self.path {
            SignalPath::Ideal => false,
            SignalPath::Envelope => true,
            SignalPath::Auto => {
                let p = self.resolver.params();
                self.resolver.signal_lost()
                    || p.amplitude_mismatch != 0.0
                    || p.phase_shift_rad != 0.0
                    || p.quadrature_error_rad != 0.0
                    || p.harmonic.amplitude != 0.0
                    || p.noise_rms_v != 0.0
                    || (p.signal_peak_v() - self.converter.params().nominal_signal_peak_v).abs()
                        > 1e-12
            }
        }
    }

    fn finish(&mut self, theta_rad: f64, out: StepOutput) -> ModuleOutput {
        let err = theta_rad - out.phi_rad;
        // The comparator sees the error modulo one turn: a converter that slipped whole
        // turns and re-locked tracks again (its lost counts are the LM628's problem).
        let wrapped = err - core::f64::consts::TAU * libm::round(err / core::f64::consts::TAU);
        let servo_enabled = self.comparator.update(out.velocity_rps, wrapped);
        ModuleOutput {
            converter: out,
            tracking_error_rad: err,
            servo_enabled,
            trip: self.comparator.trip_cause(),
        }
    }

    /// Advances the module by `dt_s` (≤ 50 µs) with the motor shaft at `theta_rad` at the end
    /// of the step.
    ///
    /// # Errors
    /// Input or step errors of [`Ad2s90::step`]; nothing changes on error.
    pub fn step(&mut self, theta_rad: f64, dt_s: f64) -> Result<ModuleOutput, ResolverError> {
        let out = if self.use_envelope() {
            let mut res = self.resolver;
            let env = res.envelope(theta_rad)?;
            let out = self.converter.step_envelope(env, dt_s)?;
            self.resolver = res;
            out
        } else {
            self.converter.step(theta_rad, dt_s)?
        };
        Ok(self.finish(theta_rad, out))
    }

    /// Advances the module by `dt_s` on the carrier-level path (use ≥ 16 steps per carrier
    /// period).
    ///
    /// # Errors
    /// Input or step errors; nothing changes on error.
    pub fn step_carrier(
        &mut self,
        theta_rad: f64,
        dt_s: f64,
    ) -> Result<ModuleOutput, ResolverError> {
        let mut res = self.resolver;
        let sample = res.carrier(theta_rad, dt_s)?;
        let out = self.converter.step_carrier(sample, dt_s)?;
        self.resolver = res;
        Ok(self.finish(theta_rad, out))
    }

    /// The resolver.
    #[must_use]
    pub fn resolver(&self) -> &Resolver {
        &self.resolver
    }

    /// The resolver, mutable (e.g. to inject [`Resolver::set_signal_loss`]).
    pub fn resolver_mut(&mut self) -> &mut Resolver {
        &mut self.resolver
    }

    /// The converter.
    #[must_use]
    pub fn converter(&self) -> &Ad2s90 {
        &self.converter
    }

    /// The comparator.
    #[must_use]
    pub fn comparator(&self) -> &LossOfTrackComparator {
        &self.comparator
    }

    /// Servo-enable output of the comparator.
    #[must_use]
    pub fn servo_enabled(&self) -> bool {
        self.comparator.servo_enabled()
    }

    /// Resets the comparator latch.
    pub fn reset_comparator(&mut self) {
        self.comparator.reset();
    }

    /// Drives the serial port's `/CS` (latches the current 12-bit angle on its falling edge).
    pub fn serial_set_cs(&mut self, high: bool) -> DataLine {
        let a = self.converter.angle_12bit();
        self.serial.set_cs(high, a)
    }

    /// Drives the serial port's `SCLK`.
    pub fn serial_set_sclk(&mut self, high: bool) -> DataLine {
        self.serial.set_sclk(high)
    }
}
