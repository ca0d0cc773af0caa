//! The emulated PC + plant closed loop: LM628 position loop through the power stage, motor,
//! resolver module and encoder counts; loss of track; determinism.

use sim::drive::{P_ONLY, init_channels, move_to, real_position};
use sim::twin::{Twin, TwinConfig};

const COUNTS_PER_RAD: f64 = 4096.0 / std::f64::consts::TAU;

fn twin() -> Twin {
    let mut cfg = TwinConfig::new().unwrap();
    cfg.motor0_deg = [0.0, 0.0, -300.0, 0.0, 0.0];
    Twin::new(&cfg).unwrap()
}

#[test]
fn lm628_position_move_closes_through_resolver_counts() {
    let mut t = twin();
    init_channels(t.bus_mut(), 5, P_ONLY).unwrap();
    let m0 = t.axes()[2].state().motor_rad;
    move_to(t.bus_mut(), 2, 2000, 3600.0, 36_000.0).unwrap();
    let t0 = t.bus().now_ns();
    t.advance_to_ns(t0 + 1_500_000_000).unwrap();
    let pos = real_position(t.bus_mut(), 2).unwrap();
    assert!((pos - 2000).abs() <= 3, "LM628 real position {pos}");
    let dm = (t.axes()[2].state().motor_rad - m0) * COUNTS_PER_RAD;
    assert!(
        (dm - f64::from(pos)).abs() < 2.0,
        "motor moved {dm} counts, LM628 counted {pos}"
    );
    // the other axes held still (gravity sag only on the load side)
    for k in [0, 1, 3, 4] {
        assert!(real_position(t.bus_mut(), k).unwrap().abs() <= 2);
    }
    assert!(t.state().servo_on.iter().all(|&s| s));
}

#[test]
fn loss_of_track_switches_the_servo_off_and_raises_the_dio_line() {
    let mut cfg = TwinConfig::new().unwrap();
    cfg.motor0_deg = [0.0, 0.0, -300.0, 0.0, 0.0];
    // a comparator that trips at 2 rev/s (the real one: 100 rev/s) so that a fast move trips it
    cfg.resolver.comparator.velocity_threshold_rps = Some(2.0);
    let mut t = Twin::new(&cfg).unwrap();
    init_channels(t.bus_mut(), 5, P_ONLY).unwrap();
    move_to(t.bus_mut(), 2, 40_000, 3600.0, 36_000.0).unwrap();
    let t0 = t.bus().now_ns();
    t.advance_to_ns(t0 + 1_000_000_000).unwrap();
    let s = t.state();
    assert!(!s.servo_on[2], "servo should be off");
    assert!(s.servo_on[0] && s.servo_on[1]);
    assert_eq!(t.bus().dio().inputs() & (1 << 2), 1 << 2);
    assert!(t.axes()[2].state().current_a.abs() < 1e-9);
}

#[test]
fn two_twin_runs_are_bit_identical() {
    let run = || {
        let mut t = twin();
        init_channels(t.bus_mut(), 5, P_ONLY).unwrap();
        for ch in 0..5 {
            move_to(t.bus_mut(), ch, 500 * (ch as i32 + 1), 1800.0, 20_000.0).unwrap();
        }
        let t0 = t.bus().now_ns();
        t.advance_to_ns(t0 + 300_000_000).unwrap();
        let s = t.state();
        (
            s.motor_deg.map(f64::to_bits),
            s.tool_mm.map(f64::to_bits),
            t.bus().now_ns(),
        )
    };
    assert_eq!(run(), run());
}
