//! Angle accuracy with ideal and non-ideal resolver signals (envelope and carrier paths),
//! against analytic predictions.

use core::f64::consts::{PI, TAU};
use resolver::{
    Ad2s90, Ad2s90Params, CarrierSample, Envelope, Harmonic, LSB_PER_RAD, LoopGain, ModuleParams,
    Resolver, ResolverModule, ResolverParams, SignalPath,
};

const DT: f64 = 50e-6;
const ARCMIN: f64 = PI / (180.0 * 60.0);

fn wrap(x: f64) -> f64 {
    x - TAU * (x / TAU).round()
}

#[test]
fn ideal_signals_error_within_10_arcmin() {
    // Envelope path with an ideal resolver, default converter (with its integrator offset),
    // the 12-bit output angle compared with the shaft angle, static and moving.
    let params = ModuleParams {
        path: SignalPath::Envelope,
        ..ModuleParams::default()
    };
    for &rps in &[0.0, 0.37, 5.0, 50.0, -50.0] {
        let mut m = ResolverModule::new(params, 0.3).unwrap();
        let mut worst: f64 = 0.0;
        for k in 1..=40_000u32 {
            let t = f64::from(k) * DT;
            let th = 0.3 + TAU * rps * t + if rps == 0.0 { 1e-3 * t } else { 0.0 };
            let out = m.step(th, DT).unwrap();
            if k > 400 {
                let ang = f64::from(out.converter.angle_12bit) / LSB_PER_RAD;
                worst = worst.max(wrap(th - ang).abs());
            }
        }
        eprintln!("{rps} rev/s: worst |θ − angle| = {:.2}′", worst / ARCMIN);
        assert!(worst < 10.0 * ARCMIN, "{rps} rev/s: {}′", worst / ARCMIN);
        // The quantisation alone makes up to one LSB (5.27′): the bound is not trivial.
        assert!(worst > 4.0 * ARCMIN);
    }
}

/// Settles a converter (ideal, zero offset) on the envelope of `res` at each angle, returns
/// the worst difference between φ and `predicted(θ)`.
fn static_sweep(res_params: ResolverParams, predicted: impl Fn(f64) -> f64) -> (f64, f64) {
    let mut res = Resolver::new(res_params).unwrap();
    let mut worst_pred: f64 = 0.0;
    let mut worst_true: f64 = 0.0;
    for i in 0..73 {
        let th = -PI + TAU * f64::from(i) / 72.0 + 0.01;
        let mut c = Ad2s90::locked_at(Ad2s90Params::ideal(), th).unwrap();
        for _ in 0..300 {
            c.step_envelope(res.envelope(th).unwrap(), DT).unwrap();
        }
        worst_pred = worst_pred.max(wrap(c.phi_rad() - predicted(th)).abs());
        worst_true = worst_true.max(wrap(c.phi_rad() - th).abs());
    }
    (worst_pred, worst_true)
}

#[test]
fn amplitude_mismatch_error_matches_analytic_prediction() {
    let eps = 0.02;
    let p = ResolverParams {
        amplitude_mismatch: eps,
        ..ResolverParams::default()
    };
    // A tracking converter nulls (1+ε) sinθ cosφ − cosθ sinφ: φ = atan2((1+ε) sinθ, cosθ).
    let (dev, err) = static_sweep(p, |th| ((1.0 + eps) * th.sin()).atan2(th.cos()));
    eprintln!(
        "mismatch 2 %: |φ − prediction| ≤ {:.2e} rad, |φ − θ| ≤ {:.2}′",
        dev,
        err / ARCMIN
    );
    assert!(dev < 1e-6, "deviation from prediction {dev}");
    // Peak error ≈ ε/2 rad (first order) = 34′: well outside the ideal ±10′.
    assert!(
        (err / (eps / 2.0) - 1.0).abs() < 0.02,
        "peak error {}′",
        err / ARCMIN
    );
}

#[test]
fn quadrature_error_and_harmonic_match_analytic_predictions() {
    let g = 0.01;
    let p = ResolverParams {
        quadrature_error_rad: g,
        ..ResolverParams::default()
    };
    let (dev, _) = static_sweep(p, |th| th.sin().atan2((th + g).cos()));
    assert!(dev < 1e-6, "quadrature: {dev}");
    let h = Harmonic {
        order: 3,
        amplitude: 0.005,
        phase_rad: 0.4,
    };
    let p = ResolverParams {
        harmonic: h,
        ..ResolverParams::default()
    };
    let pred = |th: f64| {
        let s = th.sin() + h.amplitude * (3.0 * th + h.phase_rad).sin();
        let c = th.cos() + h.amplitude * (3.0 * th + h.phase_rad).cos();
        s.atan2(c)
    };
    let (dev, err) = static_sweep(p, pred);
    assert!(dev < 1e-6, "harmonic: {dev}");
    // First order: error amplitude = harmonic amplitude (rad).
    assert!(
        (err / h.amplitude - 1.0).abs() < 0.02,
        "harmonic peak {err}"
    );
}

#[test]
fn phase_shift_scales_loop_gain_by_its_cosine() {
    // The synchronous demodulator keeps cos(α) of a phase-shifted signal: Ka → Ka cos α,
    // visible as a larger acceleration error a / (Ka cos α).
    let alpha: f64 = 0.8;
    let p = ResolverParams {
        phase_shift_rad: alpha,
        ..ResolverParams::default()
    };
    let mut res = Resolver::new(p).unwrap();
    let mut c = Ad2s90::locked_at(Ad2s90Params::ideal(), 0.0).unwrap();
    let a = 500.0 * 4096.0; // LSB/s²
    let mut err = 0.0;
    for k in 1..=800u32 {
        let t = f64::from(k) * DT;
        let th = 0.5 * a * t * t / LSB_PER_RAD;
        c.step_envelope(res.envelope(th).unwrap(), DT).unwrap();
        err = th * LSB_PER_RAD - c.phi_lsb();
    }
    let expected = a / (LoopGain::DatasheetRevD.ka() * alpha.cos());
    assert!((err / expected - 1.0).abs() < 0.05, "{err} vs {expected}");
}

#[test]
fn noise_is_deterministic_and_filtered_by_the_loop() {
    let p = ResolverParams {
        noise_rms_v: 0.01,
        noise_seed: 7,
        ..ResolverParams::default()
    };
    let run = |p: ResolverParams| {
        let mut res = Resolver::new(p).unwrap();
        let mut c = Ad2s90::locked_at(Ad2s90Params::ideal(), 1.0).unwrap();
        let mut sq = 0.0;
        let mut last = 0.0;
        for k in 0..20_000 {
            c.step_envelope(res.envelope(1.0).unwrap(), DT).unwrap();
            if k >= 2000 {
                let e = c.phi_lsb() - LSB_PER_RAD;
                sq += e * e;
            }
            last = c.phi_lsb();
        }
        ((sq / 18_000.0f64).sqrt(), last)
    };
    let (rms1, last1) = run(p);
    let (_, last2) = run(p);
    let (_, last3) = run(ResolverParams { noise_seed: 8, ..p });
    assert_eq!(last1.to_bits(), last2.to_bits(), "same seed, same result");
    assert_ne!(last1.to_bits(), last3.to_bits());
    // Input noise per channel 10 mV on 2.4 V ≈ 2.7 LSB rms of angle noise at 10 kHz
    // bandwidth; the ≈ 1 kHz loop passes only a fraction of it.
    let input_rms_lsb = 0.01 / 2.4 * LSB_PER_RAD;
    eprintln!("angle noise {rms1:.3} LSB rms (input {input_rms_lsb:.3})");
    assert!(
        rms1 > 0.05 * input_rms_lsb && rms1 < 0.6 * input_rms_lsb,
        "{rms1}"
    );
}

#[test]
fn carrier_path_agrees_with_envelope_path() {
    // 64 samples per carrier period.
    let dt = 1.0 / (3200.0 * 64.0);
    let step_rad = 10f64.to_radians();
    let mut res = Resolver::ideal();
    let mut cc = Ad2s90::locked_at(Ad2s90Params::ideal(), 0.0).unwrap();
    let mut ce = Ad2s90::locked_at(Ad2s90Params::ideal(), 0.0).unwrap();
    let env = Envelope {
        sin_v: 2.4 * step_rad.sin(),
        cos_v: 2.4 * step_rad.cos(),
    };
    let n = (0.012 / dt) as usize;
    let (mut pk_c, mut pk_e) = (0.0f64, 0.0f64);
    let mut worst: f64 = 0.0;
    for k in 0..n {
        let s: CarrierSample = res.carrier(step_rad, dt).unwrap();
        cc.step_carrier(s, dt).unwrap();
        ce.step_envelope(env, dt).unwrap();
        pk_c = pk_c.max(cc.phi_rad());
        pk_e = pk_e.max(ce.phi_rad());
        if k > n / 2 {
            worst = worst.max((cc.phi_rad() - step_rad).abs());
        }
    }
    eprintln!(
        "overshoot carrier {:.2} %, envelope {:.2} %; settled carrier error {:.3}′",
        (pk_c / step_rad - 1.0) * 100.0,
        (pk_e / step_rad - 1.0) * 100.0,
        worst / ARCMIN
    );
    assert!((pk_c / pk_e - 1.0).abs() < 0.01);
    assert!(
        worst < 1.0 * ARCMIN,
        "carrier ripple/error {}′",
        worst / ARCMIN
    );
}

#[test]
fn carrier_path_tracks_a_moving_shaft_within_10_arcmin() {
    let dt = 1.0 / (3200.0 * 32.0);
    let params = ModuleParams {
        converter: Ad2s90Params::default(),
        ..ModuleParams::default()
    };
    let mut m = ResolverModule::new(params, 0.0).unwrap();
    let mut worst: f64 = 0.0;
    for k in 1..=(0.1 / dt) as u32 {
        let th = TAU * 20.0 * f64::from(k) * dt;
        let out = m.step_carrier(th, dt).unwrap();
        if f64::from(k) * dt > 0.02 {
            let ang = f64::from(out.converter.angle_12bit) / LSB_PER_RAD;
            worst = worst.max(wrap(th - ang).abs());
        }
    }
    assert!(worst < 10.0 * ARCMIN, "{}′", worst / ARCMIN);
}

#[test]
fn ideal_and_envelope_paths_agree() {
    let mut a = Ad2s90::locked_at(Ad2s90Params::default(), 0.0).unwrap();
    let mut b = a;
    for k in 1..=4000u32 {
        let t = f64::from(k) * DT;
        let th = 3.0 * (TAU * 13.0 * t).sin() + 40.0 * t * t;
        a.step(th, DT).unwrap();
        b.step_envelope(
            Envelope {
                sin_v: 2.4 * th.sin(),
                cos_v: 2.4 * th.cos(),
            },
            DT,
        )
        .unwrap();
        assert!((a.phi_lsb() - b.phi_lsb()).abs() < 1e-3, "step {k}");
    }
}

#[test]
fn envelope_fast_path_trig_cache_does_not_drift() {
    // 10 s at 20 kHz (200 000 steps, 300 revolutions with speed changes): the envelope path
    // with its rotated sin/cos cache stays on the ideal-angle path's trajectory.
    let mut a = Ad2s90::locked_at(Ad2s90Params::default(), 0.0).unwrap();
    let mut b = a;
    let mut worst: f64 = 0.0;
    for k in 1..=200_000u32 {
        let t = f64::from(k) * DT;
        let th = TAU * (30.0 * t + 2.0 * (TAU * 0.5 * t).sin());
        a.step(th, DT).unwrap();
        let env = Envelope {
            sin_v: 2.4 * th.sin(),
            cos_v: 2.4 * th.cos(),
        };
        b.step_envelope(env, DT).unwrap();
        worst = worst.max((a.phi_lsb() - b.phi_lsb()).abs());
    }
    eprintln!("envelope vs angle path over 10 s: {worst:.2e} LSB");
    assert!(worst < 1e-6, "{worst}");
    assert_eq!(a.counter(), b.counter());
}

#[test]
fn carrier_path_phase_shift_scales_loop_gain_and_keeps_accuracy() {
    // On the carrier the phase-shifted (quadrature) part of the signal demodulates to pure
    // 2ω ripple; the in-phase part cos α sets the gain: acceleration error a/(Ka cos α).
    let alpha: f64 = 0.6;
    let p = ResolverParams {
        phase_shift_rad: alpha,
        ..ResolverParams::default()
    };
    let dt = 1.0 / (3200.0 * 64.0);
    let mut res = Resolver::new(p).unwrap();
    let mut c = Ad2s90::locked_at(Ad2s90Params::ideal(), 0.0).unwrap();
    let a = 500.0 * 4096.0; // LSB/s²
    let n = (0.04 / dt) as usize;
    let mut err_sum = 0.0;
    let mut count = 0.0;
    for k in 1..=n {
        let t = k as f64 * dt;
        let th = 0.5 * a * t * t / LSB_PER_RAD;
        c.step_carrier(res.carrier(th, dt).unwrap(), dt).unwrap();
        if t > 0.03 {
            // Average over whole carrier periods removes the ripple.
            err_sum += th * LSB_PER_RAD - c.phi_lsb();
            count += 1.0;
        }
    }
    let err = err_sum / count;
    let expected = a / (LoopGain::DatasheetRevD.ka() * alpha.cos());
    eprintln!("carrier, α = {alpha}: acceleration error {err:.4} LSB, expected {expected:.4}");
    assert!((err / expected - 1.0).abs() < 0.05, "{err} vs {expected}");
}
