//! The resolver: a rotary transformer excited by `A sin ωt` (2.1) whose two stator windings give
//! `R A sin ωt sin θ` and `R A sin ωt cos θ` (2.2), with optional non-idealities.

use crate::error::ResolverError;
use crate::math::sincos_rad;
use crate::prng::SplitMix64;
use core::f64::consts::TAU;

/// Largest shaft angle magnitude accepted, in radians (≈ 1.6·10¹¹ turns; keeps f64 exact
/// to far below one LSB).
pub const MAX_ANGLE_RAD: f64 = 1.0e12;

/// One spatial harmonic of the winding functions (a common resolver imperfection).
///
/// Both stator functions get `amplitude · sin(order·θ + phase_rad)` resp.
/// `amplitude · cos(order·θ + phase_rad)`, i.e. the complex signal `C + jS` gains
/// `amplitude · e^{j(order·θ + phase)}`; a tracking converter then reads
/// `θ + amplitude·sin((order−1)·θ + phase)` to first order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Harmonic {
    /// Harmonic order (2…255; 0 or 1 are rejected as they are not harmonics).
    pub order: u8,
    /// Amplitude relative to the fundamental (0 = none).
    pub amplitude: f64,
    /// Phase of the harmonic in radians.
    pub phase_rad: f64,
}

/// Parameters of the resolver signal model. Defaults: ideal signals, thesis excitation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResolverParams {
    /// Excitation frequency (Wien oscillator): 3.2 kHz [TH §2.2].
    pub excitation_hz: f64,
    /// Excitation amplitude `A` of (2.1): 2.4 V [TH §2.2] (taken as peak value).
    pub excitation_peak_v: f64,
    /// Transformation ratio `R` of (2.2). UNVERIFIED; default 1.0.
    pub transformation_ratio: f64,
    /// Relative gain error of the sine winding: `S = (1 + ε) R A sin θ` (0 = matched).
    pub amplitude_mismatch: f64,
    /// Phase shift of both stator signals against the excitation/reference, radians. The
    /// converter's synchronous demodulator keeps only the in-phase part `cos(phase)`.
    pub phase_shift_rad: f64,
    /// Quadrature (orthogonality) error of the cosine winding: `C = R A cos(θ + γ)`, radians.
    pub quadrature_error_rad: f64,
    /// One optional spatial harmonic.
    pub harmonic: Harmonic,
    /// White Gaussian noise added to each stator output, V rms per sample.
    pub noise_rms_v: f64,
    /// Seed of the deterministic noise generator.
    pub noise_seed: u64,
}

impl Default for ResolverParams {
    fn default() -> Self {
        Self {
            excitation_hz: 3200.0,
            excitation_peak_v: 2.4,
            transformation_ratio: 1.0,
            amplitude_mismatch: 0.0,
            phase_shift_rad: 0.0,
            quadrature_error_rad: 0.0,
            harmonic: Harmonic {
                order: 3,
                amplitude: 0.0,
                phase_rad: 0.0,
            },
            noise_rms_v: 0.0,
            noise_seed: 0x1995_06AD_2590,
        }
    }
}

impl ResolverParams {
    /// Peak stator amplitude `R·A` for a perfectly aligned winding, volts.
    #[must_use]
    pub fn signal_peak_v(&self) -> f64 {
        self.transformation_ratio * self.excitation_peak_v
    }

    /// Checks every field; returns the first offending one.
    ///
    /// # Errors
    /// [`ResolverError::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<(), ResolverError> {
        let bad = |name, value: f64| Err(ResolverError::InvalidParameter { name, value });
        if !(self.excitation_hz.is_finite() && self.excitation_hz > 0.0) {
            return bad("excitation_hz", self.excitation_hz);
        }
        if !(self.excitation_peak_v.is_finite() && self.excitation_peak_v > 0.0) {
            return bad("excitation_peak_v", self.excitation_peak_v);
        }
        if !(self.transformation_ratio.is_finite() && self.transformation_ratio > 0.0) {
            return bad("transformation_ratio", self.transformation_ratio);
        }
        if !(self.amplitude_mismatch.is_finite() && self.amplitude_mismatch.abs() < 1.0) {
            return bad("amplitude_mismatch", self.amplitude_mismatch);
        }
        if !(self.phase_shift_rad.is_finite() && self.phase_shift_rad.abs() < 1.5) {
            return bad("phase_shift_rad", self.phase_shift_rad);
        }
        if !(self.quadrature_error_rad.is_finite() && self.quadrature_error_rad.abs() < 1.0) {
            return bad("quadrature_error_rad", self.quadrature_error_rad);
        }
        let h = self.harmonic;
        if !(h.amplitude.is_finite() && h.amplitude.abs() < 0.5) {
            return bad("harmonic.amplitude", h.amplitude);
        }
        if !h.phase_rad.is_finite() {
            return bad("harmonic.phase_rad", h.phase_rad);
        }
        if h.order < 2 {
            return bad("harmonic.order", f64::from(h.order));
        }
        if !(self.noise_rms_v.is_finite() && self.noise_rms_v >= 0.0) {
            return bad("noise_rms_v", self.noise_rms_v);
        }
        Ok(())
    }
}

/// Demodulated stator amplitudes ("envelopes"), volts: what a synchronous demodulator
/// referenced to the excitation extracts from (2.2), i.e. `R A sin θ` and `R A cos θ` for an
/// ideal resolver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Envelope {
    /// Sine-winding envelope, V (signed).
    pub sin_v: f64,
    /// Cosine-winding envelope, V (signed).
    pub cos_v: f64,
}

/// Instantaneous carrier-level voltages at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CarrierSample {
    /// Sine winding S1–S3, V.
    pub sin_v: f64,
    /// Cosine winding S2–S4, V.
    pub cos_v: f64,
    /// Excitation / converter reference `A sin ωt` (2.1), V.
    pub ref_v: f64,
}

/// The resolver signal model (one motor).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resolver {
    params: ResolverParams,
    rng: SplitMix64,
    /// Carrier phase in cycles, kept in [0, 1).
    carrier_phase_cycles: f64,
    signal_lost: bool,
    /// `R·A·cos(phase_shift)`: the in-phase envelope gain.
    envelope_gain_v: f64,
}

impl Resolver {
    /// A resolver with the given parameters.
    ///
    /// # Errors
    /// [`ResolverError::InvalidParameter`] if a parameter is out of range.
    pub fn new(params: ResolverParams) -> Result<Self, ResolverError> {
        params.validate()?;
        Ok(Self {
            params,
            rng: SplitMix64::new(params.noise_seed),
            carrier_phase_cycles: 0.0,
            signal_lost: false,
            envelope_gain_v: params.signal_peak_v() * libm::cos(params.phase_shift_rad),
        })
    }

    /// An ideal resolver with the thesis excitation (3.2 kHz, 2.4 V) and `R = 1`.
    #[must_use]
    pub fn ideal() -> Self {
        let params = ResolverParams::default();
        Self {
            params,
            rng: SplitMix64::new(params.noise_seed),
            carrier_phase_cycles: 0.0,
            signal_lost: false,
            envelope_gain_v: params.signal_peak_v(),
        }
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &ResolverParams {
        &self.params
    }

    /// Simulates a broken cable / lost excitation: both stator outputs become 0 (sin = cos = 0;
    /// noise, if configured, remains). `false` restores the signals.
    pub fn set_signal_loss(&mut self, lost: bool) {
        self.signal_lost = lost;
    }

    /// Whether the signal-loss fault is active.
    #[must_use]
    pub fn signal_lost(&self) -> bool {
        self.signal_lost
    }

    /// The dimensionless winding functions `(s(θ), c(θ))` including mismatch, quadrature
    /// error and harmonic (ideal: `(sin θ, cos θ)`).
    fn winding(&self, theta_rad: f64) -> (f64, f64) {
        let p = &self.params;
        let (s, c) = sincos_rad(theta_rad);
        let mut sv = (1.0 + p.amplitude_mismatch) * s;
        let mut cv = if p.quadrature_error_rad == 0.0 {
            c
        } else {
            let (sg, cg) = sincos_rad(p.quadrature_error_rad);
            c * cg - s * sg
        };
        let h = p.harmonic;
        if h.amplitude != 0.0 {
            let (sh, ch) = sincos_rad(f64::from(h.order) * theta_rad + h.phase_rad);
            sv += h.amplitude * sh;
            cv += h.amplitude * ch;
        }
        (sv, cv)
    }

    fn check_theta(theta_rad: f64) -> Result<(), ResolverError> {
        if !theta_rad.is_finite() {
            return Err(ResolverError::NonFiniteInput { name: "theta_rad" });
        }
        if theta_rad.abs() > MAX_ANGLE_RAD {
            return Err(ResolverError::InputOutOfRange {
                name: "theta_rad",
                value: theta_rad,
                limit: MAX_ANGLE_RAD,
            });
        }
        Ok(())
    }

    /// Demodulated envelopes at shaft angle `theta_rad` (the fast path). The in-phase gain
    /// `cos(phase_shift)` of a synchronous demodulator is applied; noise (if any) is one
    /// Gaussian sample per call per channel.
    ///
    /// # Errors
    /// [`ResolverError::NonFiniteInput`] / [`ResolverError::InputOutOfRange`] for a bad angle.
    pub fn envelope(&mut self, theta_rad: f64) -> Result<Envelope, ResolverError> {
        Self::check_theta(theta_rad)?;
        let p = self.params;
        let (mut sv, mut cv) = if self.signal_lost {
            (0.0, 0.0)
        } else {
            let (s, c) = self.winding(theta_rad);
            (self.envelope_gain_v * s, self.envelope_gain_v * c)
        };
        if p.noise_rms_v > 0.0 {
            sv += p.noise_rms_v * self.rng.next_normal();
            cv += p.noise_rms_v * self.rng.next_normal();
        }
        Ok(Envelope {
            sin_v: sv,
            cos_v: cv,
        })
    }

    /// Advances the excitation by `dt_s` and returns the carrier-level voltages (2.1)–(2.2)
    /// at the new instant for shaft angle `theta_rad`.
    ///
    /// # Errors
    /// As [`Resolver::envelope`], and [`ResolverError::InvalidStep`] for a non-finite or
    /// negative `dt_s`.
    pub fn carrier(&mut self, theta_rad: f64, dt_s: f64) -> Result<CarrierSample, ResolverError> {
        Self::check_theta(theta_rad)?;
        if !(dt_s.is_finite() && (0.0..=1.0).contains(&dt_s)) {
            return Err(ResolverError::InvalidStep { dt_s });
        }
        let p = self.params;
        let ph = self.carrier_phase_cycles + p.excitation_hz * dt_s;
        self.carrier_phase_cycles = ph - libm::floor(ph);
        let wt = TAU * self.carrier_phase_cycles;
        let (sref, _) = sincos_rad(wt);
        let (scar, _) = sincos_rad(wt + p.phase_shift_rad);
        let (s, c) = if self.signal_lost {
            (0.0, 0.0)
        } else {
            self.winding(theta_rad)
        };
        let amp = p.signal_peak_v() * scar;
        let mut sv = amp * s;
        let mut cv = amp * c;
        if p.noise_rms_v > 0.0 {
            sv += p.noise_rms_v * self.rng.next_normal();
            cv += p.noise_rms_v * self.rng.next_normal();
        }
        Ok(CarrierSample {
            sin_v: sv,
            cos_v: cv,
            ref_v: p.excitation_peak_v * sref,
        })
    }
}
