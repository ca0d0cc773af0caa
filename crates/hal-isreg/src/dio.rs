//! The Burr-Brown card's 32 digital I/O lines (docs/reference/hardware.md §4: "8 A/D channels, 32 digital
//! I/O"), used here as **inputs** carrying the five resolver modules' loss-of-track / servo-off
//! signals to the firmware.
//!
//! **Wiring choice (UNVERIFIED).** The thesis says the protective circuit of each converter
//! module switches the servo amplifier off when the AD2S90 loses track (docs/reference/spec.md §1) but not how the
//! PC learnt about it. This crate assumes the comparator outputs were also wired to the card's
//! digital inputs, motor `i` on line `i` (active high), so the program could see which module
//! tripped. The register map of the real card is unknown; the invented map is four read-only
//! ports at a configurable base (default [`DEFAULT_DIO_BASE`], right after the A/D block):
//!
//! | offset | read | write |
//! |---|---|---|
//! | 0 | lines 0–7 (bit n = line n) | output latch lines 0–7 |
//! | 1 | lines 8–15 | output latch lines 8–15 |
//! | 2 | lines 16–23 | output latch lines 16–23 |
//! | 3 | lines 24–31 | output latch lines 24–31 |
//!
//! A line reads the OR of its external input and its output latch (open-collector style).
//!
//! **Servo-power enable output (UNVERIFIED, beyond the thesis).** One output line
//! ([`DEFAULT_SERVO_ENABLE_LINE`] = line 8, port `base + 1` bit 0, so it never reads back on the
//! loss-of-track inputs 0–4) drives the servo amplifiers' enable relay: high = power stages
//! may be energised. The thesis describes only the external comparator that cuts servo power
//! on loss of track (docs/reference/hardware.md §2, LOS/DOS row); a PC-driven enable in series with it is the
//! path that stops a motor whose LM628 no longer takes commands. [`DioDriver::set_output_line`]
//! changes one line with **one** port write (the port that holds it), keeping the other
//! seven lines of that port from the caller's shadow of the latch (the latch is write-only on
//! the real card: a read returns the lines, not the latch).
//!
//! ```
//! # #[cfg(feature = "emulator")] {
//! use hal_isreg::XtBus;
//! use hal_isreg::dio::{DEFAULT_DIO_BASE, DioDriver};
//! let mut bus = XtBus::with_defaults();
//! bus.dio_mut().set_input_line(2, true); // motor 3's module lost track
//! let lines = DioDriver::new(DEFAULT_DIO_BASE).read_inputs(&mut bus);
//! assert_eq!(lines, 1 << 2);
//! # }
//! ```

use crate::bus::IoBus;

/// Ports decoded by the DIO block.
pub const DIO_PORTS: u16 = 4;
/// Default (invented) base: the four ports after the A/D card's block (0x320–0x323).
pub const DEFAULT_DIO_BASE: u16 = 0x324;
/// Number of lines.
pub const DIO_LINES: u8 = 32;
/// Default (invented, UNVERIFIED) output line of the servo-power enable: line 8 (port
/// `base + 1`, bit 0), outside the loss-of-track input lines 0–4.
pub const DEFAULT_SERVO_ENABLE_LINE: u8 = 8;

/// A DIO request the card cannot carry out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DioError {
    /// The line number is not 0…31.
    NoSuchLine {
        /// The line asked for.
        line: u8,
    },
}

impl core::fmt::Display for DioError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::NoSuchLine { line } => write!(
                f,
                "DIO line {line} does not exist (the card has lines 0…{})",
                DIO_LINES - 1
            ),
        }
    }
}

/// Driver of the 32 digital lines.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DioDriver {
    /// Base port.
    pub base: u16,
}

impl DioDriver {
    /// A driver at `base`.
    #[must_use]
    pub const fn new(base: u16) -> Self {
        Self { base }
    }

    /// Reads all 32 lines (four port reads, lines 0–7 first); bit n = line n.
    pub fn read_inputs<B: IoBus + ?Sized>(&self, bus: &mut B) -> u32 {
        let mut v = 0u32;
        for i in 0..DIO_PORTS {
            v |= u32::from(bus.read_u8(self.base.wrapping_add(i))) << (8 * i);
        }
        v
    }

    /// Sets output `line` high or low with one write to the port holding it; `latch` is the
    /// caller's shadow of the whole 32-line latch (updated; the other lines of that port are
    /// written from it unchanged). Allocates nothing.
    ///
    /// # Errors
    /// [`DioError::NoSuchLine`] for `line` ≥ 32 (nothing is written).
    pub fn set_output_line<B: IoBus + ?Sized>(
        &self,
        bus: &mut B,
        latch: &mut u32,
        line: u8,
        high: bool,
    ) -> Result<(), DioError> {
        if line >= DIO_LINES {
            return Err(DioError::NoSuchLine { line });
        }
        let m = 1u32 << line;
        if high {
            *latch |= m;
        } else {
            *latch &= !m;
        }
        let port = u16::from(line / 8);
        bus.write_u8(self.base.wrapping_add(port), (*latch >> (8 * port)) as u8);
        Ok(())
    }

    /// Writes the 32-line output latch (four port writes, lines 0–7 first).
    pub fn write_outputs<B: IoBus + ?Sized>(&self, bus: &mut B, value: u32) {
        for i in 0..DIO_PORTS {
            bus.write_u8(self.base.wrapping_add(i), (value >> (8 * i)) as u8);
        }
    }
}

#[cfg(feature = "emulator")]
pub use emu::BurrBrownDio;

#[cfg(feature = "emulator")]
mod emu {
    use super::{DIO_LINES, DIO_PORTS};
    use crate::bus::PortDevice;

    /// The emulated DIO block: external inputs (set by the plant) and the output latch.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    pub struct BurrBrownDio {
        inputs: u32,
        outputs: u32,
        reads: u64,
    }

    impl BurrBrownDio {
        /// All lines low.
        #[must_use]
        pub const fn new() -> Self {
            Self {
                inputs: 0,
                outputs: 0,
                reads: 0,
            }
        }

        /// Sets all 32 external inputs at once.
        pub fn set_inputs(&mut self, lines: u32) {
            self.inputs = lines;
        }

        /// Sets one external input line (0–31; other numbers are ignored).
        pub fn set_input_line(&mut self, line: u8, high: bool) {
            if line < DIO_LINES {
                let m = 1u32 << line;
                if high {
                    self.inputs |= m;
                } else {
                    self.inputs &= !m;
                }
            }
        }

        /// The external inputs.
        #[must_use]
        pub const fn inputs(&self) -> u32 {
            self.inputs
        }

        /// The output latch written by the host.
        #[must_use]
        pub const fn outputs(&self) -> u32 {
            self.outputs
        }

        /// Port reads so far.
        #[must_use]
        pub const fn reads(&self) -> u64 {
            self.reads
        }

        /// Whether output `line` (0–31) is latched high (`false` for other numbers).
        #[must_use]
        pub const fn output_line(&self, line: u8) -> bool {
            line < DIO_LINES && self.outputs >> line & 1 == 1
        }

        /// What a line reads: input OR output latch.
        #[must_use]
        pub const fn lines(&self) -> u32 {
            self.inputs | self.outputs
        }
    }

    impl PortDevice for BurrBrownDio {
        fn port_count(&self) -> u16 {
            DIO_PORTS
        }

        fn read_port(&mut self, offset: u16, _now_ns: u64) -> u8 {
            self.reads = self.reads.saturating_add(1);
            (self.lines() >> (8 * u32::from(offset & 3))) as u8
        }

        fn write_port(&mut self, offset: u16, value: u8, _now_ns: u64) {
            let sh = 8 * u32::from(offset & 3);
            self.outputs = (self.outputs & !(0xFF << sh)) | (u32::from(value) << sh);
        }
    }
}

#[cfg(all(test, feature = "emulator"))]
mod tests {
    use super::*;
    use crate::bus::PortDevice;

    #[test]
    fn lines_map_to_ports_lsb_first() {
        let mut d = BurrBrownDio::new();
        d.set_inputs(0x8040_2001);
        assert_eq!(d.read_port(0, 0), 0x01);
        assert_eq!(d.read_port(1, 0), 0x20);
        assert_eq!(d.read_port(2, 0), 0x40);
        assert_eq!(d.read_port(3, 0), 0x80);
        d.set_input_line(0, false);
        d.set_input_line(40, true); // ignored
        assert_eq!(d.inputs(), 0x8040_2000);
        d.write_port(1, 0x0F, 0);
        assert_eq!(d.outputs(), 0x0000_0F00);
        assert_eq!(d.read_port(1, 0), 0x2F, "input OR latch");
        assert_eq!(d.reads(), 5);
    }
}
