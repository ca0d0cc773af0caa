//! The PID external force controller (Fig. 5.10 baseline, after Dégoulange & Dauchez): with an
//! ideal position loop `X = XD + XP` against a spring, the integral action removes the
//! steady-state error on a soft surface; on the hard surface at 40 N, gains that work on the
//! soft one overshoot strongly and keep oscillating, while the adaptive controller settles.

mod common;

use common::{Spring, run_ideal};
use mrac::{AxisConfig, AxisController, PidForceController, PidGains};

/// Run the PID loop; returns (peak force, final force, peak-to-peak over the last second).
fn run_pid(gains: PidGains, env: Spring, f_r: f64, dt: f64, t_end: f64) -> (f64, f64, f64) {
    let mut pid = PidForceController::new(gains);
    let x0 = env.x_e_mm - 1.0;
    let mut x = x0;
    let (mut peak, mut last) = (0.0f64, 0.0);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let n = (t_end / dt) as u32;
    for k in 0..n {
        let t = f64::from(k) * dt;
        let f = env.force_n(x);
        // approach at 20 mm/s until contact, then hold the contact point as XD
        let xd = (x0 + 20.0 * t).min(env.x_e_mm);
        let xp = pid.step(f_r, f, dt).unwrap();
        x = xd + xp;
        peak = peak.max(f);
        last = f;
        if t > t_end - 1.0 {
            lo = lo.min(f);
            hi = hi.max(f);
        }
    }
    (peak, last, hi - lo)
}

#[test]
fn pid_removes_steady_error_on_a_soft_surface() {
    let soft = Spring {
        k_e_n_per_mm: 2.0,
        x_e_mm: 187.0,
    };
    let g = PidGains::new(0.05, 0.5, 0.0, 50.0, 0.0).unwrap();
    let (peak, last, p2p) = run_pid(g, soft, 10.0, 1.0 / 204.0, 20.0);
    assert!((last - 10.0).abs() < 0.01, "final {last} N");
    assert!(p2p < 0.02 && peak < 15.0, "peak {peak} N, p-p {p2p} N");
}

#[test]
fn pid_overshoots_and_oscillates_on_the_hard_table_at_40_n() {
    let hard = Spring {
        k_e_n_per_mm: 64.0,
        x_e_mm: 187.0,
    };
    let g = PidGains::new(0.05, 0.5, 0.0, 50.0, 0.0).unwrap();
    let (peak, _, p2p) = run_pid(g, hard, 40.0, 1.0 / 204.0, 20.0);
    println!("PID on 64 N/mm at 40 N: peak {peak:.1} N, last-second p-p {p2p:.1} N");
    assert!(peak > 60.0, "strong overshoot: peak {peak} N");
    assert!(p2p > 5.0, "keeps oscillating: p-p {p2p} N");

    // the adaptive impedance controller on the same surface and reference settles
    let mut cfg = AxisConfig::thesis_sec4();
    cfg.reference_force_n = 40.0;
    let mut axis = AxisController::new(cfg, 186.0).unwrap();
    let r = run_ideal(&mut axis, hard, 186.0, 20.0, 1.0 / 204.0, 20.0, |_, _| {});
    assert!(
        (r.last.force_n - 40.0).abs() < 0.05,
        "MRAC: {} N",
        r.last.force_n
    );
}
