//! Shared helpers of the integration tests.
#![allow(dead_code)]

use hal_isreg::XtBus;
use hal_isreg::lm628::FilterParams;
use hal_isreg::lm628::driver::{InitParams, Lm628Driver};

/// A default bus and the driver of channel `ch`.
pub fn bus_and_driver(ch: usize) -> (XtBus, Lm628Driver) {
    let bus = XtBus::with_defaults();
    let drv = Lm628Driver::new(bus.channel_ports(ch).expect("channel fitted"));
    (bus, drv)
}

/// Init with the given filter, no interrupts, no error threshold.
pub fn init(bus: &mut XtBus, drv: &Lm628Driver, f: FilterParams) {
    let p = InitParams {
        interrupt_mask: 0,
        filter: f,
        error_threshold: None,
    };
    drv.init(bus, &p).expect("init");
}

/// `n` LM628 samples on the whole bus, advancing bus time by one sample period each.
pub fn run(bus: &mut XtBus, n: usize) {
    for _ in 0..n {
        bus.sample();
        bus.advance_ns(1_562_500);
    }
}

/// `n` samples with an ideal motor on channel `ch` (actual position = desired position after
/// each sample, as counts fed through the fast path).
pub fn run_following(bus: &mut XtBus, ch: usize, n: usize) {
    for _ in 0..n {
        bus.sample();
        let c = bus.chip_mut(ch).unwrap();
        let d = c.desired_position().wrapping_sub(c.actual_position());
        c.add_counts(d);
        bus.advance_ns(1_562_500);
    }
}
