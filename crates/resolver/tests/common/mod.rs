//! Shared helpers of the integration tests.
#![allow(dead_code, clippy::needless_range_loop)]

use resolver::{Ad2s90, Ad2s90Params, LSB_PER_RAD, LoopGain};

/// Closed-loop response (2.4) at `f_hz`: `(1 + s t1) / (1 + s t1 + s²/Ka + s³ t2/Ka)`,
/// returned as (magnitude, phase in rad).
pub fn h24(ka: f64, t1: f64, t2: f64, f_hz: f64) -> (f64, f64) {
    let w = core::f64::consts::TAU * f_hz;
    let (nr, ni) = (1.0, w * t1);
    let (dr, di) = (1.0 - w * w / ka, w * t1 - w * w * w * t2 / ka);
    let den = dr * dr + di * di;
    let (hr, hi) = ((nr * dr + ni * di) / den, (ni * dr - nr * di) / den);
    (hr.hypot(hi), hi.atan2(hr))
}

/// Least-squares fit of `y ≈ a sin(wt) + b cos(wt) + c`; returns (amplitude, phase) with
/// `y ≈ amp·sin(wt + phase)`.
pub fn fit_sine(ts: &[f64], ys: &[f64], w: f64) -> (f64, f64) {
    let mut m = [[0.0f64; 3]; 3];
    let mut v = [0.0f64; 3];
    for (&t, &y) in ts.iter().zip(ys) {
        let basis = [(w * t).sin(), (w * t).cos(), 1.0];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] += basis[i] * basis[j];
            }
            v[i] += basis[i] * y;
        }
    }
    // Gaussian elimination (3×3, well conditioned over whole periods).
    for col in 0..3 {
        let p = m[col][col];
        for row in col + 1..3 {
            let f = m[row][col] / p;
            for k in col..3 {
                m[row][k] -= f * m[col][k];
            }
            v[row] -= f * v[col];
        }
    }
    let mut x = [0.0f64; 3];
    for i in (0..3).rev() {
        let mut s = v[i];
        for k in i + 1..3 {
            s -= m[i][k] * x[k];
        }
        x[i] = s / m[i][i];
    }
    (x[0].hypot(x[1]), x[1].atan2(x[0]))
}

/// Simulated small-signal response (gain, phase rad) of the converter at `f_hz` with step
/// `dt` on the ideal-angle path, amplitude `amp_lsb`.
pub fn measured_response(gain: LoopGain, f_hz: f64, dt: f64, amp_lsb: f64) -> (f64, f64) {
    let params = Ad2s90Params {
        loop_gain: gain,
        ..Ad2s90Params::ideal()
    };
    let mut c = Ad2s90::locked_at(params, 0.0).unwrap();
    let w = core::f64::consts::TAU * f_hz;
    let settle = 0.03;
    let periods = (0.01 * f_hz).ceil().max(3.0);
    let t_end = settle + periods / f_hz;
    let n = (t_end / dt).round() as usize;
    let (mut ts, mut ys) = (Vec::new(), Vec::new());
    for k in 1..=n {
        let t = k as f64 * dt;
        let th = amp_lsb * (w * t).sin();
        c.step(th / LSB_PER_RAD, dt).unwrap();
        if t > t_end - periods / f_hz + 0.5 * dt {
            ts.push(t);
            ys.push(c.phi_lsb());
        }
    }
    let (a, p) = fit_sine(&ts, &ys, w);
    (a / amp_lsb, p)
}

/// Step response of the converter on the ideal path: returns the φ samples (LSB) after a
/// step of `step_lsb` at t = 0 from rest, for `t_end` seconds.
pub fn step_response(params: Ad2s90Params, step_lsb: f64, dt: f64, t_end: f64) -> Vec<f64> {
    let mut c = Ad2s90::locked_at(params, 0.0).unwrap();
    let n = (t_end / dt).round() as usize;
    // A step: the input jumps at the start of the first step (first-order hold from the
    // step value), so prime the held input with one zero-length-equivalent call.
    c.step(step_lsb / LSB_PER_RAD, dt).unwrap();
    let mut out = vec![c.phi_lsb()];
    for _ in 1..n {
        c.step(step_lsb / LSB_PER_RAD, dt).unwrap();
        out.push(c.phi_lsb());
    }
    out
}

/// Time (s) of the first local maximum of `ys` sampled every `dt`.
pub fn first_peak(ys: &[f64], dt: f64) -> (f64, f64) {
    for k in 1..ys.len() - 1 {
        if ys[k] >= ys[k - 1] && ys[k] > ys[k + 1] {
            return ((k + 1) as f64 * dt, ys[k]);
        }
    }
    (f64::NAN, f64::NAN)
}

/// Settling time (s): last time `|y − target| > band`.
pub fn settling_time(ys: &[f64], target: f64, band: f64, dt: f64) -> f64 {
    let last = ys.iter().rposition(|y| (y - target).abs() > band);
    last.map_or(0.0, |k| (k + 2) as f64 * dt)
}
