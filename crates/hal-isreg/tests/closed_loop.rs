//! Closed loop: driver + emulated bus + a DC motor model in this test.
//!
//! Motor (armature-voltage drive, constant load torque T):
//! `J dω/dt = Kt·i − T`, `i = (G·V − Ke·ω)/R`, `θ` in rad, 4096 counts/rev.
//! At standstill the drive must supply `V* = T·R/(G·Kt)`; with a P(D) filter the chip needs a
//! steady error `e = V*/(kp · 10 V/(2048·16))` counts (DAC12 = 0x800 + u>>4, ±10 V), i.e.
//! proportional to the load; with the integral term the error goes to zero.

mod common;

use common::bus_and_driver;
use hal_isreg::XtBus;
use hal_isreg::lm628::FilterParams;
use hal_isreg::lm628::driver::{InitParams, Lm628Driver, Trajectory};
use hal_isreg::lm628::status;

const TS_S: f64 = 1.0 / 640.0;
const G: f64 = 2.4; // power stage gain, V/V
const R_OHM: f64 = 1.0;
const KT: f64 = 0.05; // N·m/A = V·s/rad
const J: f64 = 1e-4; // kg·m²
const COUNTS_PER_RAD: f64 = 4096.0 / (2.0 * std::f64::consts::PI);
const TARGET: i32 = 5000;

struct Motor {
    theta: f64,
    omega: f64,
    counts: i64,
}

impl Motor {
    /// Integrates one LM628 sample with the DAC voltage held, feeding the counter.
    fn step(&mut self, bus: &mut XtBus, load_nm: f64) {
        let v = bus.dac_output_v(0).unwrap();
        assert!(v.is_finite());
        let n = 16;
        let dt = TS_S / f64::from(n);
        for _ in 0..n {
            let i = (G * v - KT * self.omega) / R_OHM;
            self.omega += (KT * i - load_nm) / J * dt;
            self.theta += self.omega * dt;
        }
        let c = (self.theta * COUNTS_PER_RAD).floor() as i64;
        let d = (c - self.counts) as i32;
        self.counts = c;
        bus.chip_mut(0).unwrap().add_counts(d);
    }
}

/// Moves to TARGET under a constant load and returns (mean error, max |error|) over the last
/// second of a 5 s hold, read back through RDRP.
fn run_loop(f: FilterParams, load_nm: f64) -> (f64, i32) {
    let (mut bus, drv): (XtBus, Lm628Driver) = bus_and_driver(0);
    drv.init(
        &mut bus,
        &InitParams {
            interrupt_mask: 0,
            filter: f,
            error_threshold: Some((0x7FFF, false)),
        },
    )
    .unwrap();
    drv.ltrj(&mut bus, &Trajectory::position_move(2000, 300_000, TARGET))
        .unwrap();
    drv.stt(&mut bus).unwrap();
    let mut m = Motor {
        theta: 0.0,
        omega: 0.0,
        counts: 0,
    };
    let total = 640 * 6;
    let mut errs = Vec::new();
    for n in 0..total {
        bus.sample();
        m.step(&mut bus, load_nm);
        bus.advance_ns(1_562_500);
        if n >= total - 640 {
            let p = drv.read_real_position(&mut bus).unwrap();
            errs.push(TARGET - p);
        }
    }
    let s = drv.read_status(&mut bus);
    assert_eq!(
        s & (status::MOTOR_OFF | status::POSITION_ERROR),
        0,
        "{s:#x}"
    );
    assert_eq!(drv.read_desired_position(&mut bus).unwrap(), TARGET);
    let mean = errs.iter().map(|&e| f64::from(e)).sum::<f64>() / errs.len() as f64;
    let max = errs.iter().map(|e| e.abs()).max().unwrap();
    (mean, max)
}

fn predicted_p_error_counts(kp: u16, load_nm: f64) -> f64 {
    let v_needed = load_nm * R_OHM / (G * KT);
    v_needed / (f64::from(kp) * 10.0 / (2048.0 * 16.0))
}

const PD: FilterParams = FilterParams {
    kp: 16,
    ki: 0,
    kd: 160,
    il: 0,
    ds: 0,
};

#[test]
fn integral_term_removes_steady_state_error() {
    let f = FilterParams {
        ki: 8,
        il: 5000,
        ..PD
    };
    let (mean, max) = run_loop(f, 0.01);
    assert!(mean.abs() <= 0.5, "mean error {mean} counts");
    assert!(max <= 1, "max error {max} counts");
    // the same load without the integral leaves ≈ 17 counts: the integral is what removed it
    let (mean_p, _) = run_loop(PD, 0.01);
    assert!(mean_p > 10.0, "{mean_p}");
}

#[test]
fn without_integral_error_is_proportional_to_load() {
    let (e1, max1) = run_loop(PD, 0.01);
    let (e2, _) = run_loop(PD, 0.02);
    let (e0, _) = run_loop(PD, 0.0);
    let p1 = predicted_p_error_counts(PD.kp, 0.01); // 17.07 counts
    assert!((e1 - p1).abs() <= 1.0, "e1 {e1} vs predicted {p1}");
    assert!(
        (e2 - 2.0 * p1).abs() <= 1.0,
        "e2 {e2} vs predicted {}",
        2.0 * p1
    );
    assert!(e0.abs() <= 1.0, "no load, no error: {e0}");
    assert!((e2 / e1 - 2.0).abs() < 0.1, "ratio {}", e2 / e1);
    assert!(max1 as f64 <= p1 + 2.0, "steady, not oscillating");
}
