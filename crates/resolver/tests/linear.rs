//! Small-signal and large-signal dynamics of the AD2S90 loop: (2.4), bandwidth, step responses,
//! type-II behaviour, acceleration error, and the discretisation against a fine reference.

mod common;

use common::{first_peak, h24, measured_response, settling_time, step_response};
use resolver::{Ad2s90, Ad2s90Params, LSB_PER_RAD, LSB_PER_REV, LoopGain};

const DT20K: f64 = 50e-6;

/// −3 dB bandwidths of (2.4) computed with scipy.signal (tools/reference.py):
/// Rev D `Ka = 2.9952e6` → 771.5 Hz; printed `Ka = 7.28e7` → 6855.2 Hz.
const BW_REV_D_SCIPY_HZ: f64 = 771.5;
const BW_THESIS_SCIPY_HZ: f64 = 6855.2;

#[test]
fn test_formula_for_2_4_matches_scipy() {
    // (f, dB, deg) from tools/reference.py (scipy.signal.freqresp), Rev D gain.
    let reference = [
        (100.0, 0.879, -3.43),
        (500.0, 0.297, -63.74),
        (1000.0, -5.681, -104.53),
        (2000.0, -14.881, -136.85),
    ];
    for (f, gain_db, phase_deg) in reference {
        let (m, p) = h24(LoopGain::DatasheetRevD.ka(), 1e-3, 90e-6, f);
        assert!((db(m) - gain_db).abs() < 0.002, "{f}");
        assert!((p.to_degrees() - phase_deg).abs() < 0.01, "{f}");
    }
}

fn db(x: f64) -> f64 {
    20.0 * x.log10()
}

fn wrap_deg(mut d: f64) -> f64 {
    while d > 180.0 {
        d -= 360.0;
    }
    while d < -180.0 {
        d += 360.0;
    }
    d
}

#[test]
fn frequency_response_equals_2_4_at_11_frequencies() {
    let g = LoopGain::DatasheetRevD;
    for &f in &[
        10.0, 30.0, 50.0, 100.0, 200.0, 300.0, 500.0, 700.0, 1000.0, 1500.0, 2000.0,
    ] {
        let (m, p) = measured_response(g, f, DT20K, 2.0);
        let (m_ref, p_ref) = h24(g.ka(), 1e-3, 90e-6, f);
        let dm = db(m) - db(m_ref);
        let dp = wrap_deg((p - p_ref).to_degrees());
        eprintln!("{f} Hz: {dm:+.4} dB, {dp:+.3}° from (2.4)");
        // Stronger: the only deviation is the first-order hold of the sampled input, whose
        // fundamental is attenuated by sinc²(f·dt) with zero phase; the loop itself is exact.
        let x = core::f64::consts::PI * f * DT20K;
        let foh_db = db((x.sin() / x).powi(2));
        assert!(
            (dm - foh_db).abs() < 0.005,
            "{f} Hz: {dm} dB vs FOH {foh_db} dB"
        );
        assert!(dp.abs() < 0.05, "{f} Hz: phase {dp}°");
        assert!(
            dm.abs() < 0.5,
            "{f} Hz: gain {:.3} dB vs (2.4) {:.3} dB",
            db(m),
            db(m_ref)
        );
        assert!(
            dp.abs() < 5.0,
            "{f} Hz: phase {:.2}° vs (2.4) {:.2}°",
            p.to_degrees(),
            p_ref.to_degrees()
        );
    }
}

#[test]
fn frequency_response_is_not_a_pure_second_order_or_other_gain() {
    // The same measurement distinguishes (2.4) from the printed-gain loop at 500 Hz: the test
    // above could fail.
    let (m, _) = measured_response(LoopGain::DatasheetRevD, 700.0, DT20K, 2.0);
    let (m_thesis, _) = h24(LoopGain::ThesisPrinted.ka(), 1e-3, 90e-6, 700.0);
    assert!((db(m) - db(m_thesis)).abs() > 1.0);
}

fn bandwidth(g: LoopGain, dt: f64, lo: f64, hi: f64) -> f64 {
    let (mut lo, mut hi) = (lo, hi);
    let target = 10f64.powf(-3.0 / 20.0);
    for _ in 0..14 {
        let mid = 0.5 * (lo + hi);
        let (m, _) = measured_response(g, mid, dt, 2.0);
        if m > target { lo = mid } else { hi = mid }
    }
    0.5 * (lo + hi)
}

#[test]
fn bandwidth_770_hz_default_and_6_9_khz_printed_gain() {
    // Rate high enough that the first-order-hold input (sinc² attenuation) is negligible.
    let bw_d = bandwidth(LoopGain::DatasheetRevD, 5e-6, 400.0, 1500.0);
    let bw_t = bandwidth(LoopGain::ThesisPrinted, 1e-6, 3000.0, 12000.0);
    eprintln!("measured -3 dB: Rev D {bw_d:.1} Hz, thesis printed {bw_t:.1} Hz");
    assert!(
        (bw_d / BW_REV_D_SCIPY_HZ - 1.0).abs() < 0.01,
        "Rev D bandwidth {bw_d}"
    );
    assert!(
        (bw_t / BW_THESIS_SCIPY_HZ - 1.0).abs() < 0.01,
        "printed-gain bandwidth {bw_t}"
    );
    // The conflict: the thesis states "1 kHz"; only the datasheet gain comes near it, the
    // printed K1, K2 are off by a factor of ~7.
    assert!((bw_d - 1000.0).abs() < 300.0);
    assert!(bw_t > 5000.0);
    // And at the default 20 kHz the measured bandwidth is still within 2 % of (2.4).
    let bw_20k = bandwidth(LoopGain::DatasheetRevD, DT20K, 400.0, 1500.0);
    assert!(
        (bw_20k / BW_REV_D_SCIPY_HZ - 1.0).abs() < 0.02,
        "20 kHz: {bw_20k}"
    );
}

#[test]
fn small_steps_settle_within_7_ms() {
    for &deg in &[1.0, 5.0, 10.0, 20.0] {
        let s = deg / 360.0 * LSB_PER_REV;
        let ys = step_response(Ad2s90Params::ideal(), s, DT20K, 0.02);
        let ts = settling_time(&ys, s, 1.0, DT20K);
        eprintln!("{deg}° step: settles to 1 LSB in {:.2} ms", ts * 1e3);
        assert!(ts < 7e-3, "{deg}°: {ts}");
    }
    // The datasheet-derived figure: a 10° step settles to 1 LSB in about 3 ms.
    let s = 10.0 / 360.0 * LSB_PER_REV;
    let ts = settling_time(
        &step_response(Ad2s90Params::ideal(), s, DT20K, 0.02),
        s,
        1.0,
        DT20K,
    );
    assert!((2.5e-3..3.6e-3).contains(&ts), "10° settling {ts}");
}

#[test]
fn step_overshoot_is_that_of_2_4() {
    // Rev D: ≈ 22 % overshoot (docs/reference/hardware.md §2, computed from (2.4)).
    let ys = step_response(Ad2s90Params::ideal(), 10.0, 5e-6, 0.01);
    let (_, peak) = first_peak(&ys, 5e-6);
    let os = peak / 10.0 - 1.0;
    assert!((os - 0.223).abs() < 0.01, "overshoot {os}");
}

#[test]
fn large_179_degree_step_reaches_first_peak_about_3x_later() {
    let p = Ad2s90Params::ideal();
    let small = 10.0 / 360.0 * LSB_PER_REV;
    let big = 179.0 / 360.0 * LSB_PER_REV;
    let (t_small, _) = first_peak(&step_response(p, small, DT20K, 0.02), DT20K);
    let ys_big = step_response(p, big, DT20K, 0.03);
    let (t_big, _) = first_peak(&ys_big, DT20K);
    let ratio = t_big / t_small;
    let ts_small = settling_time(&step_response(p, small, DT20K, 0.02), small, 1.0, DT20K);
    let ts_big = settling_time(&ys_big, big, 1.0, DT20K);
    eprintln!(
        "first peak: 10° {:.3} ms, 179° {:.3} ms, ratio {ratio:.2}; settling 1 LSB: {:.2} / {:.2} ms",
        t_small * 1e3,
        t_big * 1e3,
        ts_small * 1e3,
        ts_big * 1e3
    );
    assert!((2.5..3.5).contains(&ratio), "ratio {ratio}");
    // The same step in a linear loop (no sin, no saturation) would peak at the same time as
    // the small one: the slowdown is the nonlinearity's doing.
    assert!((t_small - 1.025e-3).abs() < 0.1e-3);
}

#[test]
fn printed_gain_step_has_58_percent_overshoot_and_fast_settling() {
    let p = Ad2s90Params {
        loop_gain: LoopGain::ThesisPrinted,
        ..Ad2s90Params::ideal()
    };
    let dt = 1e-6;
    let ys = step_response(p, 10.0, dt, 0.005);
    let (_, peak) = first_peak(&ys, dt);
    let os = peak / 10.0 - 1.0;
    let ts = settling_time(&ys, 10.0, 0.1, dt);
    eprintln!(
        "printed gain: overshoot {:.1} %, 1 % settling {:.2} ms",
        os * 100.0,
        ts * 1e3
    );
    assert!((os - 0.58).abs() < 0.03, "overshoot {os}");
    assert!(ts < 2e-3);
}

#[test]
fn zero_steady_state_error_at_constant_velocity() {
    let mut c = Ad2s90::locked_at(Ad2s90Params::ideal(), 0.0).unwrap();
    let rps = 20.0;
    let mut err = 0.0;
    for k in 1..=1200 {
        let t = f64::from(k) * DT20K;
        let th = core::f64::consts::TAU * rps * t;
        let out = c.step(th, DT20K).unwrap();
        err = th * LSB_PER_RAD - c.phi_lsb();
        if k == 1200 {
            assert!(
                (out.velocity_rps - rps).abs() < 1e-6,
                "velocity {}",
                out.velocity_rps
            );
        }
    }
    assert!(err.abs() < 1e-6, "velocity error {err} LSB");
}

#[test]
fn acceleration_error_is_accel_over_ka() {
    let mut c = Ad2s90::locked_at(Ad2s90Params::ideal(), 0.0).unwrap();
    let a_rps2 = 1000.0;
    let a_lsb = a_rps2 * LSB_PER_REV;
    let mut err = 0.0;
    for k in 1..=800 {
        let t = f64::from(k) * DT20K;
        let th_lsb = 0.5 * a_lsb * t * t;
        c.step(th_lsb / LSB_PER_RAD, DT20K).unwrap();
        err = th_lsb - c.phi_lsb();
    }
    let expected = a_lsb / LoopGain::DatasheetRevD.ka();
    eprintln!("acceleration error {err:.4} LSB, a/Ka = {expected:.4} LSB");
    assert!((err / expected - 1.0).abs() < 0.05);
    // Datasheet example: 100 rev/s² gives 0.14 LSB.
    assert!((100.0 * LSB_PER_REV / LoopGain::DatasheetRevD.ka() - 0.137).abs() < 0.005);
}

#[test]
fn integrator_offset_gives_a_constant_static_error() {
    let p = Ad2s90Params::default();
    let mut c = Ad2s90::locked_at(p, 1.0).unwrap();
    for _ in 0..400 {
        c.step(1.0, DT20K).unwrap();
    }
    let e = 1.0 * LSB_PER_RAD - c.phi_lsb();
    assert!(
        (e + p.integrator_offset_lsb).abs() < 1e-9,
        "static error {e}"
    );
}

/// Independent continuous-time reference: RK4 at 0.1 µs of the nonlinear loop
/// (`e = L sin(δ/L)`, lag `t2`, VCO rate clamp), written from the block diagram.
fn rk4_reference(ka: f64, step_lsb: f64, t_end: f64) -> Vec<(f64, f64)> {
    let (t1, t2) = (1e-3, 90e-6);
    let c = ka * (t1 - t2);
    let vmax = 375.0 * LSB_PER_REV;
    let f = |x: [f64; 3]| {
        let e = LSB_PER_RAD * ((step_lsb - x[2]) / LSB_PER_RAD).sin();
        let vdot = if (x[0] >= vmax && e > 0.0) || (x[0] <= -vmax && e < 0.0) {
            0.0
        } else {
            ka * e
        };
        [vdot, (e - x[1]) / t2, (x[0] + c * x[1]).clamp(-vmax, vmax)]
    };
    let h = 1e-7;
    let mut x = [0.0; 3];
    let mut out = Vec::new();
    let n = (t_end / h).round() as usize;
    for k in 1..=n {
        let k1 = f(x);
        let k2 = f([
            x[0] + 0.5 * h * k1[0],
            x[1] + 0.5 * h * k1[1],
            x[2] + 0.5 * h * k1[2],
        ]);
        let k3 = f([
            x[0] + 0.5 * h * k2[0],
            x[1] + 0.5 * h * k2[1],
            x[2] + 0.5 * h * k2[2],
        ]);
        let k4 = f([x[0] + h * k3[0], x[1] + h * k3[1], x[2] + h * k3[2]]);
        for i in 0..3 {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        if k % 500 == 0 {
            out.push((k as f64 * h, x[2]));
        }
    }
    out
}

#[test]
fn discretisation_matches_fine_continuous_reference() {
    let ka = LoopGain::DatasheetRevD.ka();
    for &deg in &[1.0, 10.0, 90.0, 179.0] {
        let s = deg / 360.0 * LSB_PER_REV;
        let reference = rk4_reference(ka, s, 0.008);
        let ys = step_response(Ad2s90Params::ideal(), s, DT20K, 0.008);
        let mut worst: f64 = 0.0;
        for (k, &(t, y_ref)) in reference.iter().enumerate() {
            let y = ys[k]; // both sampled every 50 µs
            assert!((t - (k + 1) as f64 * DT20K).abs() < 1e-9);
            worst = worst.max((y - y_ref).abs());
        }
        eprintln!("{deg}° step: max |φ − φ_ref| = {worst:.4} LSB");
        // Near-linear regime (1°: sin residual 5e-5 of the error): the exact discretisation
        // leaves only the residual's interpolation error. Large steps (sub-stepped, VCO
        // saturation switching): < 2e-4 of the step.
        let tol = if deg <= 1.0 { 1e-5 * s } else { 2e-4 * s };
        assert!(worst < tol, "{deg}°: {worst} LSB");
    }
}

#[test]
fn small_signal_result_is_independent_of_the_step_rate() {
    // Exact discretisation: a 0.5-LSB step (linear regime, sin residual < 1e-7 LSB) sampled at
    // 20 kHz, at 100 kHz and with irregular step lengths gives the same φ at common instants,
    // to rounding. A 2° step (sin residual ~5e-3 LSB, interpolated per step) agrees to 1e-5.
    for (s, tol) in [(0.5, 1e-9), (2.0 / 360.0 * LSB_PER_REV, 1e-5)] {
        let a = step_response(Ad2s90Params::ideal(), s, DT20K, 0.01);
        let b = step_response(Ad2s90Params::ideal(), s, 10e-6, 0.01);
        for (k, &y) in a.iter().enumerate() {
            let y_fine = b[5 * k + 4];
            assert!(
                (y - y_fine).abs() < tol * s,
                "step {s}: t = {} ms",
                (k + 1) as f64 * 0.05
            );
        }
        let mut c = Ad2s90::locked_at(Ad2s90Params::ideal(), 0.0).unwrap();
        for (k, &y) in a.iter().enumerate() {
            let split: [f64; 2] = if k % 2 == 0 {
                [20e-6, 30e-6]
            } else {
                [12.5e-6, 37.5e-6]
            };
            for dt in split {
                c.step(s / LSB_PER_RAD, dt).unwrap();
            }
            assert!(
                (c.phi_lsb() - y).abs() < tol * s,
                "step {s}: irregular steps, k = {k}"
            );
        }
    }
}

#[test]
fn printed_gain_frequency_response_equals_2_4_too() {
    // The discretisation is exact for any gain: the printed-gain loop at 200 kHz.
    let g = LoopGain::ThesisPrinted;
    let dt = 5e-6;
    for &f in &[100.0, 1000.0, 3000.0, 5000.0, 6855.0, 10_000.0] {
        let (m, p) = measured_response(g, f, dt, 2.0);
        let (m_ref, p_ref) = h24(g.ka(), 1e-3, 90e-6, f);
        let x = core::f64::consts::PI * f * dt;
        let foh_db = db((x.sin() / x).powi(2));
        assert!((db(m) - db(m_ref) - foh_db).abs() < 0.01, "{f} Hz");
        assert!(wrap_deg((p - p_ref).to_degrees()).abs() < 0.1, "{f} Hz");
    }
}
