//! Random port operations (proptest "fuzz"; the case count is bounded so CI stays fast):
//! the emulated bus never panics and every chip keeps its invariants.

use hal_isreg::lm628::emu::{Arithmetic, Lm628Config, Lm628Emu};
use hal_isreg::lm628::status;
use hal_isreg::{IoBus, XtBus, XtBusConfig};
use proptest::prelude::*;

/// Case count: `default`, or `PROPTEST_CASES` from the environment for a longer fuzz run.
fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

#[derive(Debug, Clone)]
enum Op {
    Write(u16, u8),
    Read(u16),
    Sample,
    Counts(i32),
    Encoder(bool, bool, bool),
    Advance(u32),
}

fn port() -> impl Strategy<Value = u16> {
    prop_oneof![
        8 => 0x300u16..0x304,   // board 0: both chips
        1 => 0x300u16..0x30C,   // all boards
        1 => 0x31Eu16..0x326,   // around the A/D card
        1 => 0x3Eu16..0x46,     // around the PIT
        1 => any::<u16>(),
    ]
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        6 => (port(), prop_oneof![4 => 0u8..0x22, 1 => any::<u8>()]).prop_map(|(p, v)| Op::Write(p, v)),
        4 => port().prop_map(Op::Read),
        2 => Just(Op::Sample),
        1 => any::<i32>().prop_map(Op::Counts),
        1 => (any::<bool>(), any::<bool>(), any::<bool>()).prop_map(|(a, b, i)| Op::Encoder(a, b, i)),
        2 => (0u32..200_000).prop_map(Op::Advance),
    ]
}

fn check(c: &Lm628Emu, now: u64) {
    let code = c.output_code();
    if c.output_is_8bit() {
        assert!(code <= 0xFF);
    } else {
        assert!(code <= 0xFFF);
    }
    if c.motor_off() {
        assert_eq!(code, if c.output_is_8bit() { 0x80 } else { 0x800 });
    }
    let il = i32::from(c.filter().il);
    assert!(
        c.integral_term().abs() <= il,
        "|I| {} > il {il}",
        c.integral_term()
    );
    assert!((-(1 << 23)..(1 << 23)).contains(&c.integrator()));
    assert!((-32768..=32767).contains(&c.filter_output()));
    assert_eq!(c.flags() & !status::INTERRUPT_FLAGS, 0);
    assert_eq!(c.hi(), c.flags() & c.interrupt_mask() != 0);
    let st = c.status_at(now);
    if !c.in_reset(now) {
        assert_eq!(
            c.signals() & 0x00FE,
            u16::from(st & 0xFE),
            "signals 7..1 copy status"
        );
        assert_eq!(st & status::MOTOR_OFF != 0, c.motor_off());
    } else {
        assert_eq!(st, 0);
    }
    assert!(c.log().len() <= c.log().capacity());
    assert!(c.working_velocity() <= 0x3FFF_FFFF && c.working_velocity() >= 0);
    assert!(c.working_acceleration() <= 0x3FFF_FFFF && c.working_acceleration() >= 0);
}

fn run(ops: &[Op], arith: Arithmetic) {
    let mut bus = XtBus::new(XtBusConfig {
        lm628: Lm628Config {
            arithmetic: arith,
            ..Lm628Config::default()
        },
        ..XtBusConfig::default()
    })
    .unwrap();
    for op in ops {
        match *op {
            Op::Write(p, v) => bus.write_u8(p, v),
            Op::Read(p) => {
                let v = bus.read_u8(p);
                let mapped = (0x300..0x30C).contains(&p)
                    || (0x320..0x324).contains(&p)
                    || (0x324..0x328).contains(&p) // DIO lines of the Burr-Brown card
                    || (0x40..0x44).contains(&p);
                if !mapped {
                    assert_eq!(v, 0xFF, "open bus at {p:#x}");
                }
            }
            Op::Sample => bus.sample(),
            Op::Counts(n) => bus.chip_mut(0).unwrap().add_counts(n),
            Op::Encoder(a, b, i) => {
                let t = bus.now_ns();
                bus.chip_mut(1).unwrap().encoder_input(a, b, i, t);
            }
            Op::Advance(dt) => bus.advance_ns(u64::from(dt)),
        }
        let now = bus.now_ns();
        for ch in 0..6 {
            check(bus.chip(ch).unwrap(), now);
        }
        if let Some(v) = bus.dac_output_v(0) {
            assert!(v.is_finite() && v.abs() <= 10.0);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(64), ..ProptestConfig::default() })]

    #[test]
    fn random_port_operations_keep_invariants(ops in prop::collection::vec(op(), 1..300)) {
        run(&ops, Arithmetic::Saturating);
    }

    #[test]
    fn random_port_operations_wrapping_arithmetic(ops in prop::collection::vec(op(), 1..300)) {
        run(&ops, Arithmetic::Wrapping);
    }
}

/// A scripted "valid" fuzz: random but well-formed command streams through the driver keep the
/// chip free of protocol violations.
mod valid_streams {
    use hal_isreg::XtBus;
    use hal_isreg::lm628::FilterParams;
    use hal_isreg::lm628::driver::{Lm628Driver, Trajectory};
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: super::cases(32), ..ProptestConfig::default() })]
        #[test]
        fn driver_streams_are_violation_free(
            moves in prop::collection::vec((1u32..5000, 1u32..500_000, -100_000i32..100_000, 0usize..50), 1..8),
            kp in 0u16..200,
        ) {
            let mut bus = XtBus::with_defaults();
            let drv = Lm628Driver::new(bus.channel_ports(0).unwrap());
            drv.reset(&mut bus).unwrap();
            drv.port12(&mut bus).unwrap();
            drv.lfil(&mut bus, &FilterParams { kp, ki: 1, kd: 10, il: 100, ds: 1 }).unwrap();
            drv.udf(&mut bus).unwrap();
            let mut first = true;
            for (a, v, p, n) in moves {
                // acceleration only while stopped (first move): later moves reload v and p
                let mut t = Trajectory::position_move(a, v, p);
                if !first { t.accel = None; }
                first = false;
                drv.ltrj(&mut bus, &t).unwrap();
                drv.stt(&mut bus).unwrap();
                for _ in 0..n { bus.sample(); bus.advance_ns(1_562_500); }
                let _ = drv.read_real_position(&mut bus).unwrap();
                let _ = drv.read_signals(&mut bus).unwrap();
            }
            prop_assert_eq!(bus.violation_count(), 0);
        }
    }
}
