//! Fuzz targets (test support): byte-driven drivers of the LM628 port protocol and the A/D
//! driver that assert the invariants which must hold for **any** input. Called by the
//! cargo-fuzz targets in `fuzz/` (long runs on nightly) and by the bounded runs in
//! `tests/fuzz_bounded.rs` (stable, CI). Each panics (= a finding) if an invariant breaks.

use crate::adc::{ADC_CHANNELS, AdcDriver, AdcError, Jr3Scaling, read_jr3};
use crate::bus::IoBus;
use crate::xtbus::XtBus;

/// Random command/data-port reads and writes, samples, encoder counts, time steps and
/// resets against the emulated LM628s of the first ISREG-2 board (through the XT bus).
///
/// Invariants after every step: the status byte read from the command port is the chip's
/// status (bit 7 = motor off, bit 0 = busy, 0x00 only during a reset); a chip with its motor
/// off outputs the zero code; every DAC voltage is finite and within ±10 V.
///
/// # Panics
/// When an invariant breaks (that is the finding).
pub fn lm628_ports(data: &[u8]) {
    let mut bus = XtBus::with_defaults();
    let mut it = data.iter().copied();
    while let Some(op) = it.next() {
        let ch = usize::from(op >> 7); // chips 0 and 1 of board 0
        let Some(p) = bus.channel_ports(ch) else {
            return;
        };
        match op & 0x07 {
            0 => {
                let v = it.next().unwrap_or(0);
                bus.write_u8(p.command, v);
            }
            1 => {
                let v = it.next().unwrap_or(0);
                bus.write_u8(p.data, v);
            }
            2 => {
                let now = bus.now_ns();
                let expected = bus.chip(ch).map(|c| c.status_at(now));
                let s = bus.read_u8(p.command);
                assert_eq!(Some(s), expected, "status read = chip status");
                if let Some(c) = bus.chip(ch) {
                    if s != 0 {
                        assert_eq!(s & 0x80 != 0, c.motor_off(), "bit 7 = motor off");
                    }
                }
            }
            3 => {
                let _ = bus.read_u8(p.data);
            }
            4 => bus.sample(),
            5 => bus.advance_ns(u64::from(it.next().unwrap_or(0)) * 1_000),
            6 => {
                let d = i32::from(it.next().unwrap_or(0) as i8) * 16;
                if let Some(c) = bus.chip_mut(ch) {
                    c.add_counts(d);
                }
            }
            _ => {
                if it.next() == Some(0xA5) {
                    let now = bus.now_ns();
                    if let Some(c) = bus.chip_mut(ch) {
                        c.hardware_reset(now);
                    }
                }
            }
        }
        for c in 0..2 {
            let Some(chip) = bus.chip(c) else { continue };
            if chip.motor_off() {
                let zero = if chip.output_is_8bit() { 0x80 } else { 0x800 };
                assert_eq!(chip.output_code(), zero, "motor off outputs the zero code");
            }
            let v = bus.dac_output_v(c).unwrap_or(0.0);
            assert!(v.is_finite() && v.abs() <= 10.0 + 1e-9, "DAC {v} V");
        }
    }
}

/// A bus whose reads return the fuzz bytes in turn (garbage A/D responses and busy
/// patterns); writes are ignored. After the data it reads `0x80` (busy for ever).
struct GarbageBus<'a> {
    data: &'a [u8],
    pos: usize,
}

impl IoBus for GarbageBus<'_> {
    fn read_u8(&mut self, _port: u16) -> u8 {
        let v = self.data.get(self.pos).copied().unwrap_or(0x80);
        self.pos += 1;
        v
    }
    fn write_u8(&mut self, _port: u16, _value: u8) {}
}

/// The A/D driver and the JR3 read-out against a card answering with `data`.
///
/// Invariants: a code is a sign-extended 12-bit value (−2048…2047); a busy timeout reports
/// exactly the retry budget of polls; an invalid channel is refused without a bus access; a
/// JR3 reading is finite and within ±10 V × scale.
///
/// # Panics
/// When an invariant breaks.
pub fn adc_driver(data: &[u8]) {
    let (first, rest) = data.split_first().map_or((0, data), |(f, r)| (*f, r));
    let mut drv = AdcDriver::new(0x320);
    drv.retry_budget = u32::from(first >> 4) + 1;
    let mut bus = GarbageBus { data: rest, pos: 0 };
    let ch = first & 0x0F;
    match drv.read_code(&mut bus, ch) {
        Ok(code) => assert!((-2048..=2047).contains(&code), "code {code}"),
        Err(AdcError::BusyTimeout { polls, .. }) => assert_eq!(polls, drv.retry_budget),
        Err(AdcError::InvalidChannel(c)) => {
            assert!(usize::from(c) >= ADC_CHANNELS);
            assert_eq!(bus.pos, 0, "no bus access for an invalid channel");
        }
    }
    let s = Jr3Scaling::default();
    if let Ok(r) = read_jr3(&mut bus, &drv, &s) {
        for (v, k) in [
            (r.fx_n, s.fx_n_per_v),
            (r.fy_n, s.fy_n_per_v),
            (r.fz_n, s.fz_n_per_v),
            (r.mz_nm, s.mz_nm_per_v),
        ] {
            assert!(v.is_finite() && v.abs() <= 10.0 * k + 1e-9, "{v}");
        }
    }
}
