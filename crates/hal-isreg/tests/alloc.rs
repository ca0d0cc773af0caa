//! A counting (per-thread) global allocator proves the hot paths allocate nothing: the LM628 sample, driver
//! word transfers and reads, trajectory load + STT, the JR3 read and the PIT read.

use hal_isreg::XtBus;
use hal_isreg::adc::{AdcDriver, DEFAULT_ADC_BASE, Jr3Scaling, read_jr3};
use hal_isreg::lm628::FilterParams;
use hal_isreg::lm628::driver::{InitParams, Lm628Driver, Trajectory, load_and_start};
use hal_isreg::pit::{DEFAULT_PIT_BASE, PitDriver};

use testkit::alloc::allocations_here as allocs_here;

// per thread: the test harness's own threads (bookkeeping while the test body runs) are not
// counted; on a loaded CI machine they were
#[global_allocator]
static GLOBAL: testkit::alloc::Counting = testkit::alloc::Counting;

#[test]
fn hot_paths_do_not_allocate() {
    let mut bus = XtBus::with_defaults();
    let drivers = [
        Lm628Driver::new(bus.channel_ports(0).unwrap()),
        Lm628Driver::new(bus.channel_ports(1).unwrap()),
    ];
    let adc = AdcDriver::new(DEFAULT_ADC_BASE);
    let pit = PitDriver::new(DEFAULT_PIT_BASE);
    let jr3 = Jr3Scaling::default();
    let init = InitParams {
        interrupt_mask: 0x7E,
        filter: FilterParams {
            kp: 30,
            ki: 2,
            kd: 200,
            il: 1000,
            ds: 1,
        },
        error_threshold: Some((2000, true)),
    };

    let before = allocs_here();
    for d in &drivers {
        d.init(&mut bus, &init).unwrap();
    }
    let loads = [
        (drivers[0], Trajectory::position_move(1000, 100_000, 4000)),
        (drivers[1], Trajectory::position_move(1000, 100_000, -4000)),
    ];
    load_and_start(&mut bus, &loads).unwrap();
    for n in 0..4000 {
        bus.sample();
        for ch in 0..2 {
            let c = bus.chip_mut(ch).unwrap();
            let d = c.desired_position().wrapping_sub(c.actual_position());
            c.add_counts(d);
        }
        bus.advance_ns(1_562_500);
        if n % 10 == 0 {
            let _ = drivers[0].read_real_position(&mut bus).unwrap();
            let _ = drivers[1].read_signals(&mut bus).unwrap();
            let _ = read_jr3(&mut bus, &adc, &jr3).unwrap();
            let _ = pit.read_counter(&mut bus, 0);
            let _ = bus.dac_output_v(0);
        }
    }
    let after = allocs_here();
    assert_eq!(after - before, 0, "allocations in the hot path");
    assert_eq!(bus.chip(0).unwrap().desired_position(), 4000);
}
