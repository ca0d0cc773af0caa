//! Burr-Brown A/D card (8 channels, 12-bit two's complement, ±10 V) and the JR3 scaling.
//!
//! The register map of the real card (a Burr-Brown / Intelligent Instrumentation PCI-20000
//! family carrier, docs/reference/hardware.md §4) is not known; this crate uses an invented, documented map of
//! [`ADC_PORTS`] ports at a configurable base (default [`DEFAULT_ADC_BASE`]):
//!
//! | offset | write | read |
//! |---|---|---|
//! | 0 | bits 2–0 select the channel **and start a conversion** | status: bit 7 busy, bits 2–0 channel |
//! | 1 | — | result low byte |
//! | 2 | — | result high byte (sign-extended 12-bit two's complement) |
//! | 3 | — | reads 0x00 (reserved) |
//!
//! Conversion: the input is sampled at the start (track-and-hold), the result is ready after the
//! conversion time (default 20 µs, UNVERIFIED; docs/reference/hardware.md §4 suggests 30–100 kS/s aggregate).
//! `code = clamp(round(v / LSB), −2048, 2047)`, LSB = 20 V / 4096 = 4.8828 mV.
//!
//! JR3 scaling (thesis §5, docs/reference/hardware.md §4): Fz 22 N/V, Fx/Fy 11 N/V, Mz 1 N·m/V.
//!
//! ```
//! # #[cfg(feature = "emulator")] {
//! use hal_isreg::XtBus;
//! use hal_isreg::adc::{AdcDriver, DEFAULT_ADC_BASE, Jr3Scaling, read_jr3};
//! let mut bus = XtBus::with_defaults();
//! bus.adc_mut().set_input_v(2, 40.0 / 22.0).unwrap(); // Fz = 40 N
//! let r = read_jr3(&mut bus, &AdcDriver::new(DEFAULT_ADC_BASE), &Jr3Scaling::default()).unwrap();
//! assert!((r.fz_n - 40.0).abs() < 0.06);
//! assert!(!r.any_saturated());
//! # }
//! ```

use core::fmt;

use crate::bus::IoBus;

/// Ports decoded by the card.
pub const ADC_PORTS: u16 = 4;
/// Default (invented) base address.
pub const DEFAULT_ADC_BASE: u16 = 0x320;
/// Number of A/D channels.
pub const ADC_CHANNELS: usize = 8;
/// Status bit: conversion in progress.
pub const ADC_BUSY: u8 = 0x80;
/// Full scale, volts (±).
pub const ADC_FULL_SCALE_V: f64 = 10.0;
/// One LSB in volts (20 V / 4096).
pub const ADC_LSB_V: f64 = 20.0 / 4096.0;
/// Smallest code.
pub const ADC_CODE_MIN: i16 = -2048;
/// Largest code.
pub const ADC_CODE_MAX: i16 = 2047;
/// Default busy-poll budget.
pub const DEFAULT_ADC_RETRY_BUDGET: u32 = 10_000;

/// Errors of the A/D driver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AdcError {
    /// A channel number ≥ 8.
    InvalidChannel(u8),
    /// The busy bit did not clear within the retry budget.
    BusyTimeout {
        /// Status port.
        port: u16,
        /// Polls spent.
        polls: u32,
    },
}

impl fmt::Display for AdcError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::InvalidChannel(c) => write!(f, "A/D channel {c} does not exist (0..=7)"),
            Self::BusyTimeout { port, polls } => write!(
                f,
                "A/D card at port {port:#06x} stayed busy for {polls} status polls"
            ),
        }
    }
}

impl core::error::Error for AdcError {}

/// One conversion result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdcSample {
    /// The 12-bit two's-complement code (−2048…2047).
    pub code: i16,
    /// The code in volts (`code · LSB`).
    pub volts: f64,
    /// `true` when the code is at either end of the range (input possibly clipped).
    pub saturated: bool,
}

impl AdcSample {
    /// Builds a sample from a raw code.
    #[must_use]
    pub fn from_code(code: i16) -> Self {
        let code = code.clamp(ADC_CODE_MIN, ADC_CODE_MAX);
        Self {
            code,
            volts: f64::from(code) * ADC_LSB_V,
            saturated: code == ADC_CODE_MIN || code == ADC_CODE_MAX,
        }
    }
}

/// Quantises a voltage like the card: round to the nearest LSB, clamp to the code range;
/// a non-finite input gives code 0 (never NaN).
#[must_use]
pub fn quantize_volts(v: f64) -> i16 {
    if !v.is_finite() {
        return 0;
    }
    let x = v / ADC_LSB_V;
    let x = x.clamp(f64::from(ADC_CODE_MIN) - 1.0, f64::from(ADC_CODE_MAX) + 1.0);
    (crate::units::round_i64(x) as i16).clamp(ADC_CODE_MIN, ADC_CODE_MAX)
}

/// Driver of the A/D card.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AdcDriver {
    /// Base port.
    pub base: u16,
    /// Busy-poll budget per conversion.
    pub retry_budget: u32,
}

impl AdcDriver {
    /// A driver for the card at `base`.
    #[must_use]
    pub const fn new(base: u16) -> Self {
        Self {
            base,
            retry_budget: DEFAULT_ADC_RETRY_BUDGET,
        }
    }

    /// Starts a conversion on `channel`, polls busy, reads the code.
    ///
    /// # Errors
    /// [`AdcError::InvalidChannel`], [`AdcError::BusyTimeout`].
    pub fn read_code<B: IoBus + ?Sized>(&self, bus: &mut B, channel: u8) -> Result<i16, AdcError> {
        if usize::from(channel) >= ADC_CHANNELS {
            return Err(AdcError::InvalidChannel(channel));
        }
        bus.write_u8(self.base, channel);
        let mut polls = 0u32;
        loop {
            let s = bus.read_u8(self.base);
            polls += 1;
            if s & ADC_BUSY == 0 {
                break;
            }
            if polls >= self.retry_budget.max(1) {
                return Err(AdcError::BusyTimeout {
                    port: self.base,
                    polls,
                });
            }
        }
        let raw = bus.read_u16_le_pair(self.base.wrapping_add(1)) as i16;
        // sign-extend the 12-bit field (the card already does; this guards other cards)
        Ok((raw << 4) >> 4)
    }

    /// One conversion in volts with the saturation flag.
    ///
    /// # Errors
    /// As [`AdcDriver::read_code`].
    pub fn read<B: IoBus + ?Sized>(&self, bus: &mut B, channel: u8) -> Result<AdcSample, AdcError> {
        Ok(AdcSample::from_code(self.read_code(bus, channel)?))
    }
}

/// JR3 4-axis sensor wiring and scaling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jr3Scaling {
    /// A/D channels of Fx, Fy, Fz, Mz.
    pub channels: [u8; 4],
    /// Fx scale, N per V (default 11).
    pub fx_n_per_v: f64,
    /// Fy scale, N per V (default 11).
    pub fy_n_per_v: f64,
    /// Fz scale, N per V (default 22).
    pub fz_n_per_v: f64,
    /// Mz scale, N·m per V (default 1).
    pub mz_nm_per_v: f64,
}

impl Default for Jr3Scaling {
    fn default() -> Self {
        Self {
            channels: [0, 1, 2, 3],
            fx_n_per_v: 11.0,
            fy_n_per_v: 11.0,
            fz_n_per_v: 22.0,
            mz_nm_per_v: 1.0,
        }
    }
}

/// One JR3 reading in physical units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jr3Reading {
    /// Force along x, N.
    pub fx_n: f64,
    /// Force along y, N.
    pub fy_n: f64,
    /// Force along z, N.
    pub fz_n: f64,
    /// Torque about z, N·m.
    pub mz_nm: f64,
    /// Saturation flags of Fx, Fy, Fz, Mz (the A/D code was at a range end).
    pub saturated: [bool; 4],
}

impl Jr3Reading {
    /// `true` if any axis saturated.
    #[must_use]
    pub fn any_saturated(&self) -> bool {
        self.saturated.iter().any(|&s| s)
    }
}

/// Reads the four JR3 channels and scales them.
///
/// # Errors
/// As [`AdcDriver::read_code`].
pub fn read_jr3<B: IoBus + ?Sized>(
    bus: &mut B,
    adc: &AdcDriver,
    s: &Jr3Scaling,
) -> Result<Jr3Reading, AdcError> {
    let mut v = [AdcSample::from_code(0); 4];
    for (slot, &ch) in v.iter_mut().zip(s.channels.iter()) {
        *slot = adc.read(bus, ch)?;
    }
    Ok(Jr3Reading {
        fx_n: v[0].volts * s.fx_n_per_v,
        fy_n: v[1].volts * s.fy_n_per_v,
        fz_n: v[2].volts * s.fz_n_per_v,
        mz_nm: v[3].volts * s.mz_nm_per_v,
        saturated: [
            v[0].saturated,
            v[1].saturated,
            v[2].saturated,
            v[3].saturated,
        ],
    })
}

#[cfg(feature = "emulator")]
pub use emu::{AdcConfig, AdcInputError, BurrBrownAdc};

#[cfg(feature = "emulator")]
mod emu {
    use super::{ADC_BUSY, ADC_CHANNELS, ADC_PORTS, quantize_volts};
    use crate::bus::PortDevice;
    use core::fmt;

    /// Emulator parameters.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub struct AdcConfig {
        /// Conversion time, ns (default 20 µs, UNVERIFIED).
        pub conversion_ns: u32,
    }

    impl Default for AdcConfig {
        fn default() -> Self {
            Self {
                conversion_ns: 20_000,
            }
        }
    }

    /// A rejected input voltage.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub enum AdcInputError {
        /// Channel ≥ 8.
        InvalidChannel(usize),
        /// The voltage is NaN or infinite.
        NotFinite {
            /// The channel.
            channel: usize,
        },
    }

    impl fmt::Display for AdcInputError {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            match *self {
                Self::InvalidChannel(c) => write!(f, "A/D channel {c} does not exist (0..=7)"),
                Self::NotFinite { channel } => {
                    write!(f, "A/D input voltage on channel {channel} is not finite")
                }
            }
        }
    }

    impl core::error::Error for AdcInputError {}

    /// The emulated A/D card.
    #[derive(Debug, Clone)]
    pub struct BurrBrownAdc {
        cfg: AdcConfig,
        inputs_v: [f64; ADC_CHANNELS],
        channel: u8,
        busy_until_ns: u64,
        result: i16,
        pending: i16,
        conversions: u64,
        stuck_busy: bool,
    }

    impl BurrBrownAdc {
        /// A card with all inputs at 0 V.
        #[must_use]
        pub fn new(cfg: AdcConfig) -> Self {
            Self {
                cfg,
                inputs_v: [0.0; ADC_CHANNELS],
                channel: 0,
                busy_until_ns: 0,
                result: 0,
                pending: 0,
                conversions: 0,
                stuck_busy: false,
            }
        }

        /// Sets the analog input of `channel`, volts (out-of-range values clip in the converter).
        ///
        /// # Errors
        /// Channel ≥ 8 or a non-finite voltage (the input is left unchanged).
        pub fn set_input_v(&mut self, channel: usize, volts: f64) -> Result<(), AdcInputError> {
            if channel >= ADC_CHANNELS {
                return Err(AdcInputError::InvalidChannel(channel));
            }
            if !volts.is_finite() {
                return Err(AdcInputError::NotFinite { channel });
            }
            self.inputs_v[channel] = volts;
            Ok(())
        }

        /// The analog input of `channel` (0 V for a channel ≥ 8).
        #[must_use]
        pub fn input_v(&self, channel: usize) -> f64 {
            self.inputs_v.get(channel).copied().unwrap_or(0.0)
        }

        /// Fault injection: `true` makes the busy bit stay set for ever (a hung converter),
        /// so no conversion ever completes; `false` restores normal conversions.
        pub fn set_stuck_busy(&mut self, stuck: bool) {
            self.stuck_busy = stuck;
        }

        /// Number of conversions started.
        #[must_use]
        pub const fn conversions(&self) -> u64 {
            self.conversions
        }

        #[inline]
        fn settle(&mut self, now_ns: u64) {
            if !self.stuck_busy && now_ns >= self.busy_until_ns {
                self.result = self.pending;
            }
        }
    }

    impl PortDevice for BurrBrownAdc {
        fn port_count(&self) -> u16 {
            ADC_PORTS
        }

        fn read_port(&mut self, offset: u16, now_ns: u64) -> u8 {
            self.settle(now_ns);
            match offset {
                0 => {
                    let busy = if self.stuck_busy || now_ns < self.busy_until_ns {
                        ADC_BUSY
                    } else {
                        0
                    };
                    busy | self.channel
                }
                1 => self.result as u8,
                2 => (self.result as u16 >> 8) as u8,
                _ => 0,
            }
        }

        fn write_port(&mut self, offset: u16, value: u8, now_ns: u64) {
            if offset != 0 {
                return;
            }
            self.settle(now_ns);
            self.channel = value & 0x07;
            self.pending = quantize_volts(self.inputs_v[usize::from(self.channel)]);
            self.busy_until_ns = now_ns.saturating_add(u64::from(self.cfg.conversion_ns));
            self.conversions = self.conversions.saturating_add(1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(feature = "emulator")]
    #[test]
    fn a_stuck_busy_card_times_out_and_recovers_when_released() {
        use crate::IoBus as _;
        let mut bus = crate::XtBus::with_defaults();
        bus.adc_mut().set_input_v(2, 1.0).unwrap();
        let drv = AdcDriver::new(0x320);
        assert_eq!(drv.read_code(&mut bus, 2), Ok(quantize_volts(1.0)));
        bus.adc_mut().set_stuck_busy(true);
        assert_eq!(
            drv.read_code(&mut bus, 2),
            Err(AdcError::BusyTimeout {
                port: 0x320,
                polls: drv.retry_budget
            })
        );
        assert!(bus.read_u8(0x320) & ADC_BUSY != 0);
        bus.adc_mut().set_stuck_busy(false);
        bus.adc_mut().set_input_v(2, -2.0).unwrap();
        assert_eq!(drv.read_code(&mut bus, 2), Ok(quantize_volts(-2.0)));
    }

    #[test]
    fn quantization_reference_values() {
        assert_eq!(quantize_volts(0.0), 0);
        assert_eq!(quantize_volts(ADC_LSB_V), 1);
        assert_eq!(quantize_volts(-ADC_LSB_V * 0.49), 0);
        assert_eq!(quantize_volts(5.0), 1024);
        assert_eq!(quantize_volts(-10.0), -2048);
        assert_eq!(quantize_volts(10.0), 2047);
        assert_eq!(quantize_volts(1e9), 2047);
        assert_eq!(quantize_volts(f64::NAN), 0);
        assert!(AdcSample::from_code(2047).saturated);
        assert!(!AdcSample::from_code(2046).saturated);
    }
}
