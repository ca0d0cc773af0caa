//! The cycle clock: a free-running hardware counter read over the bus, as the thesis timed its
//! loop with the 8253 (8.38 µs resolution, docs/reference/spec.md §1 "Timing").

use hal_isreg::IoBus;
use hal_isreg::pit::{PIT_CLOCK_HZ, PitDriver, PitMode, ticks_between};

/// A free-running down-counter the firmware reads through the bus to time its cycle.
pub trait CycleClock {
    /// Programs the counter (called once by [`crate::Firmware::startup`]).
    fn init<B: IoBus + ?Sized>(&mut self, bus: &mut B);
    /// Latches and reads the counter.
    fn read<B: IoBus + ?Sized>(&mut self, bus: &mut B) -> u16;
    /// Ticks elapsed from reading `earlier` to reading `later` (modulo one counter period).
    fn elapsed_ticks(&self, earlier: u16, later: u16) -> u32;
    /// Counter frequency, Hz.
    fn tick_hz(&self) -> f64;
}

/// The 8253 PIT, counter 0 reprogrammed to mode 2 (rate generator, reload 65536: one
/// decrement per 0.838 µs tick, period 54.9 ms) — [`PitDriver::program`] + latch reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PitClock {
    /// The 8253 driver.
    pub driver: PitDriver,
    /// Counter used (0…2).
    pub counter: u8,
}

impl PitClock {
    /// Counter 0 of the 8253 at `base`.
    #[must_use]
    pub const fn new(base: u16) -> Self {
        Self {
            driver: PitDriver::new(base),
            counter: 0,
        }
    }
}

impl CycleClock for PitClock {
    fn init<B: IoBus + ?Sized>(&mut self, bus: &mut B) {
        self.driver
            .program(bus, self.counter, PitMode::RateGenerator, 0);
    }

    #[inline]
    fn read<B: IoBus + ?Sized>(&mut self, bus: &mut B) -> u16 {
        self.driver.read_counter(bus, self.counter)
    }

    #[inline]
    fn elapsed_ticks(&self, earlier: u16, later: u16) -> u32 {
        ticks_between(earlier, later, PitMode::RateGenerator)
    }

    fn tick_hz(&self) -> f64 {
        PIT_CLOCK_HZ
    }
}
