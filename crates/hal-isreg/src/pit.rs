//! Intel 8253 programmable interval timer: the free-running 1.19318 MHz counter the thesis read
//! for loop timing (thesis, chapter 5 introduction: "PIT 8253 ... 1.19318 MHz"; docs/reference/spec.md §1 "Timing").
//!
//! Ports (the standard PC map, base 0x40): counters 0–2 at base+0…2, control word at base+3.
//! Reading a counter consistently uses the **counter-latch command** (control word with RW = 00)
//! followed by two reads (low byte, high byte) — [`PitDriver::read_counter`] does exactly that.
//!
//! After the BIOS, counter 0 runs in mode 3 (square wave) with reload 0 (= 65536), i.e. the
//! 18.2 Hz / 55 ms system tick; in mode 3 the count decrements by **2** per clock, so one pass
//! 65536 → 0 lasts half of the 55 ms period. For loop timing reprogram counter 0 to mode 2
//! (rate generator, −1 per clock) with [`PitDriver::program`]; [`ticks_between`] converts two
//! readings to elapsed clock ticks in either mode.
//!
//! ```
//! # #[cfg(feature = "emulator")] {
//! use hal_isreg::XtBus;
//! use hal_isreg::pit::{DEFAULT_PIT_BASE, PitDriver, PitMode, ticks_between, ticks_to_s};
//! let mut bus = XtBus::with_defaults();
//! let pit = PitDriver::new(DEFAULT_PIT_BASE);
//! pit.program(&mut bus, 0, PitMode::RateGenerator, 0); // 65536-tick period, −1 per tick
//! let a = pit.read_counter(&mut bus, 0);
//! bus.advance_ns(5_000_000); // the firmware's cycle: 5 ms
//! let b = pit.read_counter(&mut bus, 0);
//! let dt = ticks_to_s(u64::from(ticks_between(a, b, PitMode::RateGenerator)));
//! assert!((dt - 0.005).abs() < 5e-6);
//! # }
//! ```

use crate::bus::IoBus;

/// Standard PC base port of the 8253.
pub const DEFAULT_PIT_BASE: u16 = 0x40;
/// Ports decoded (3 counters + control).
pub const PIT_PORTS: u16 = 4;
/// The PIT input clock: 14.31818 MHz / 12 = 105/88 MHz ≈ 1 193 181.8 Hz.
pub const PIT_CLOCK_HZ: f64 = 105.0e6 / 88.0;

/// Counter operating mode (control word bits 3–1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PitMode {
    /// Mode 0: interrupt on terminal count (counts N, N−1, … through 0 and wraps).
    TerminalCount,
    /// Mode 1: hardware-retriggerable one-shot (needs a gate edge; not triggered here).
    OneShot,
    /// Mode 2: rate generator (N, N−1, …, 1, N, …).
    RateGenerator,
    /// Mode 3: square wave (decrements by 2, two passes per period).
    SquareWave,
    /// Mode 4: software-triggered strobe (counts like mode 0).
    SoftwareStrobe,
    /// Mode 5: hardware-triggered strobe (needs a gate edge; not triggered here).
    HardwareStrobe,
}

impl PitMode {
    /// Decodes control-word bits 3–1 (6 and 7 alias modes 2 and 3, as on the 8253).
    #[must_use]
    pub const fn from_bits(bits: u8) -> Self {
        match bits & 7 {
            0 => Self::TerminalCount,
            1 => Self::OneShot,
            2 | 6 => Self::RateGenerator,
            3 | 7 => Self::SquareWave,
            4 => Self::SoftwareStrobe,
            _ => Self::HardwareStrobe,
        }
    }

    /// Control-word bits 3–1.
    #[must_use]
    pub const fn bits(self) -> u8 {
        match self {
            Self::TerminalCount => 0,
            Self::OneShot => 1,
            Self::RateGenerator => 2,
            Self::SquareWave => 3,
            Self::SoftwareStrobe => 4,
            Self::HardwareStrobe => 5,
        }
    }
}

/// Elapsed PIT clock ticks between two binary readings of a down-counter with reload 65536.
/// Mode 3 counts two per tick, so its result is modulo 32768 ticks; mode 2 modulo 65536.
#[must_use]
pub const fn ticks_between(earlier: u16, later: u16, mode: PitMode) -> u32 {
    let d = earlier.wrapping_sub(later) as u32;
    match mode {
        PitMode::SquareWave => d / 2,
        _ => d,
    }
}

/// Converts PIT ticks to seconds.
#[must_use]
pub fn ticks_to_s(ticks: u64) -> f64 {
    ticks as f64 / PIT_CLOCK_HZ
}

/// Driver of the 8253.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PitDriver {
    /// Base port (0x40 on a PC).
    pub base: u16,
}

impl PitDriver {
    /// A driver at `base`.
    #[must_use]
    pub const fn new(base: u16) -> Self {
        Self { base }
    }

    /// Latches counter `counter` (0–2; higher values use counter 2) and reads it, low byte first.
    pub fn read_counter<B: IoBus + ?Sized>(&self, bus: &mut B, counter: u8) -> u16 {
        let c = counter.min(2);
        bus.write_u8(self.base.wrapping_add(3), c << 6); // RW = 00: counter latch
        bus.read_u16_le_pair_same(self.base.wrapping_add(u16::from(c)))
    }

    /// Programs `counter` (0–2) in `mode`, binary, LSB-then-MSB, with `reload` (0 = 65536).
    pub fn program<B: IoBus + ?Sized>(&self, bus: &mut B, counter: u8, mode: PitMode, reload: u16) {
        let c = counter.min(2);
        bus.write_u8(
            self.base.wrapping_add(3),
            (c << 6) | (3 << 4) | (mode.bits() << 1),
        );
        let port = self.base.wrapping_add(u16::from(c));
        bus.write_u8(port, reload as u8);
        bus.write_u8(port, (reload >> 8) as u8);
    }
}

/// Helper for reading two bytes from the same port, low byte first (8253 counters).
trait SamePortLe {
    fn read_u16_le_pair_same(&mut self, port: u16) -> u16;
}

impl<B: IoBus + ?Sized> SamePortLe for B {
    fn read_u16_le_pair_same(&mut self, port: u16) -> u16 {
        let lo = self.read_u8(port);
        let hi = self.read_u8(port);
        u16::from_le_bytes([lo, hi])
    }
}

#[cfg(feature = "emulator")]
pub use emu::{Pit8253, PitConfig};

#[cfg(feature = "emulator")]
mod emu {
    use super::{PIT_PORTS, PitMode};
    use crate::bus::PortDevice;

    /// Emulator parameters: the clock as an exact rational number of ticks per ns.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub struct PitConfig {
        /// Numerator of ticks per ns (default 105: 105/88000 ticks/ns = 1.1931818 MHz).
        pub ticks_per_ns_num: u64,
        /// Denominator of ticks per ns (default 88 000).
        pub ticks_per_ns_den: u64,
    }

    impl Default for PitConfig {
        fn default() -> Self {
            Self {
                ticks_per_ns_num: 105,
                ticks_per_ns_den: 88_000,
            }
        }
    }

    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    struct Counter {
        mode: PitMode,
        /// 1 = LSB, 2 = MSB, 3 = LSB then MSB.
        rw: u8,
        bcd: bool,
        /// Reload value N (1…65536, or 1…10000 in BCD).
        reload: u32,
        load_tick: u64,
        loaded: bool,
        latch: Option<u16>,
        read_msb_next: bool,
        write_msb_next: bool,
        write_lsb: u8,
    }

    impl Counter {
        const fn new(mode: PitMode, reload: u32, loaded: bool) -> Self {
            Self {
                mode,
                rw: 3,
                bcd: false,
                reload,
                load_tick: 0,
                loaded,
                latch: None,
                read_msb_next: false,
                write_msb_next: false,
                write_lsb: 0,
            }
        }

        fn modulus(&self) -> u32 {
            if self.bcd { 10_000 } else { 65_536 }
        }

        /// The counting element at `tick` (binary value).
        fn value(&self, tick: u64) -> u16 {
            if !self.loaded {
                return 0;
            }
            let m = self.modulus();
            let n = u64::from(self.reload);
            let e = tick.saturating_sub(self.load_tick);
            let v: u64 = match self.mode {
                PitMode::TerminalCount | PitMode::SoftwareStrobe => {
                    let m = u64::from(m);
                    (n % m + m - e % m) % m
                }
                PitMode::RateGenerator => n - (e % n),
                PitMode::SquareWave => {
                    if n % 2 == 0 {
                        let half = n / 2;
                        n - 2 * (e % half)
                    } else {
                        let pos = e % n;
                        let first = n.div_ceil(2);
                        if pos < first {
                            n - 1 - 2 * pos
                        } else {
                            n - 1 - 2 * (pos - first)
                        }
                    }
                }
                // not triggered without a gate edge: the count register holds the reload
                PitMode::OneShot | PitMode::HardwareStrobe => n,
            };
            let v = (v % u64::from(m)) as u16;
            if self.bcd { to_bcd(v) } else { v }
        }
    }

    fn to_bcd(v: u16) -> u16 {
        let v = v % 10_000;
        ((v / 1000) << 12) | (((v / 100) % 10) << 8) | (((v / 10) % 10) << 4) | (v % 10)
    }

    fn from_bcd(v: u16) -> u32 {
        let d = |s: u16| u32::from((v >> s) & 0xF).min(9);
        d(12) * 1000 + d(8) * 100 + d(4) * 10 + d(0)
    }

    /// The emulated 8253, counting from bus time.
    #[derive(Debug, Clone)]
    pub struct Pit8253 {
        cfg: PitConfig,
        counters: [Counter; 3],
    }

    impl Pit8253 {
        /// The state the PC BIOS leaves: counter 0 mode 3 with reload 65536 (the 55 ms tick),
        /// counter 1 mode 2 with reload 18 (DRAM refresh), counter 2 not programmed; all
        /// loaded at bus time 0.
        #[must_use]
        pub fn new(cfg: PitConfig) -> Self {
            Self {
                cfg,
                counters: [
                    Counter::new(PitMode::SquareWave, 65_536, true),
                    Counter::new(PitMode::RateGenerator, 18, true),
                    Counter::new(PitMode::SquareWave, 65_536, false),
                ],
            }
        }

        /// PIT clock ticks elapsed at bus time `now_ns` (exact rational conversion).
        #[must_use]
        pub fn ticks_at(&self, now_ns: u64) -> u64 {
            let den = u128::from(self.cfg.ticks_per_ns_den.max(1));
            (u128::from(now_ns) * u128::from(self.cfg.ticks_per_ns_num) / den) as u64
        }

        /// The live count of `counter` (0–2) at bus time `now_ns`, as a latch would capture it.
        #[must_use]
        pub fn count_at(&self, counter: usize, now_ns: u64) -> u16 {
            self.counters[counter.min(2)].value(self.ticks_at(now_ns))
        }
    }

    impl PortDevice for Pit8253 {
        fn port_count(&self) -> u16 {
            PIT_PORTS
        }

        fn read_port(&mut self, offset: u16, now_ns: u64) -> u8 {
            if offset >= 3 {
                return 0xFF; // the control register is write-only on the 8253
            }
            let tick = self.ticks_at(now_ns);
            let c = &mut self.counters[usize::from(offset)];
            let v = c.latch.unwrap_or_else(|| c.value(tick));
            let (byte, done) = match c.rw {
                1 => (v as u8, true),
                2 => ((v >> 8) as u8, true),
                _ => {
                    if c.read_msb_next {
                        c.read_msb_next = false;
                        ((v >> 8) as u8, true)
                    } else {
                        c.read_msb_next = true;
                        (v as u8, false)
                    }
                }
            };
            if done {
                c.latch = None;
            }
            byte
        }

        fn write_port(&mut self, offset: u16, value: u8, now_ns: u64) {
            let tick = self.ticks_at(now_ns);
            if offset >= 3 {
                let sc = usize::from(value >> 6);
                if sc == 3 {
                    return; // read-back exists only on the 8254
                }
                let rw = (value >> 4) & 3;
                let c = &mut self.counters[sc];
                if rw == 0 {
                    if c.latch.is_none() {
                        c.latch = Some(c.value(tick));
                    }
                    return;
                }
                c.rw = rw;
                c.mode = PitMode::from_bits(value >> 1);
                c.bcd = value & 1 != 0;
                c.loaded = false;
                c.latch = None;
                c.read_msb_next = false;
                c.write_msb_next = false;
                return;
            }
            let c = &mut self.counters[usize::from(offset)];
            let raw: Option<u16> = match c.rw {
                1 => Some(u16::from(value)),
                2 => Some(u16::from(value) << 8),
                _ => {
                    if c.write_msb_next {
                        c.write_msb_next = false;
                        Some(u16::from_le_bytes([c.write_lsb, value]))
                    } else {
                        c.write_lsb = value;
                        c.write_msb_next = true;
                        None
                    }
                }
            };
            if let Some(r) = raw {
                let n = if c.bcd { from_bcd(r) } else { u32::from(r) };
                c.reload = if n == 0 { c.modulus() } else { n };
                if c.mode == PitMode::RateGenerator || c.mode == PitMode::SquareWave {
                    c.reload = c.reload.max(2);
                }
                c.load_tick = tick;
                c.loaded = true;
            }
        }
    }
}
