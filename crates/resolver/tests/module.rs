//! The composed module: path selection, VEL (tacho) scale, envelope-path frequency response.

mod common;

use common::{fit_sine, h24};
use core::f64::consts::TAU;
use resolver::{
    Ad2s90, Ad2s90Params, Envelope, LSB_PER_RAD, LoopGain, ModuleParams, ResolverModule,
    ResolverParams,
};

const DT: f64 = 50e-6;

#[test]
fn auto_path_uses_the_ideal_fast_path_for_an_ideal_resolver() {
    let mut m = ResolverModule::new(ModuleParams::default(), 0.2).unwrap();
    let mut c = Ad2s90::locked_at(Ad2s90Params::default(), 0.2).unwrap();
    for k in 1..=2000u32 {
        let th = 0.2 + 3.0 * (f64::from(k) * DT).powi(2);
        let a = m.step(th, DT).unwrap();
        let b = c.step(th, DT).unwrap();
        assert_eq!(a.converter, b);
    }
    // A non-ideal resolver switches to the envelope path: the mismatch shows up.
    let p = ModuleParams {
        resolver: ResolverParams {
            amplitude_mismatch: 0.05,
            ..ResolverParams::default()
        },
        ..ModuleParams::default()
    };
    let mut m = ResolverModule::new(p, 0.7).unwrap();
    for _ in 0..400 {
        m.step(0.7, DT).unwrap();
    }
    let expected = (1.05 * 0.7f64.sin()).atan2(0.7f64.cos());
    assert!((m.converter().phi_rad() - expected).abs() < 1e-4);
}

#[test]
fn vel_output_scale_is_4096_over_k2_volts_per_rps() {
    let mut c = Ad2s90::locked_at(Ad2s90Params::default(), 0.0).unwrap();
    let mut out = c.step(0.0, DT).unwrap();
    for k in 1..=2000u32 {
        out = c.step(TAU * 30.0 * f64::from(k) * DT, DT).unwrap();
    }
    // Rev D: K2 = 614 400 LSB/(V·s) → 4096/614400 V per rev/s = 6.67 mV per rev/s.
    assert!((c.vel_scale_v_per_rps() - 1.0 / 150.0).abs() < 1e-15);
    assert!((out.velocity_rps - 30.0).abs() < 1e-6);
    assert!((out.vel_v - 0.2).abs() < 1e-8, "VEL {} V", out.vel_v);
    // The VCO limit: 375 rev/s ↔ 2.5 V.
    assert!((375.0 * c.vel_scale_v_per_rps() - 2.5).abs() < 1e-12);
}

#[test]
fn envelope_path_frequency_response_equals_2_4() {
    for &f in &[50.0, 300.0, 770.0, 1500.0] {
        let mut c = Ad2s90::locked_at(Ad2s90Params::ideal(), 0.0).unwrap();
        let w = TAU * f;
        let amp = 2.0; // LSB
        let n = ((0.03 + 10.0 / f) / DT) as usize;
        let (mut ts, mut ys) = (Vec::new(), Vec::new());
        for k in 1..=n {
            let t = k as f64 * DT;
            let th = amp * (w * t).sin() / LSB_PER_RAD;
            c.step_envelope(
                Envelope {
                    sin_v: 2.4 * th.sin(),
                    cos_v: 2.4 * th.cos(),
                },
                DT,
            )
            .unwrap();
            if t > 0.03 {
                ts.push(t);
                ys.push(c.phi_lsb());
            }
        }
        let (a, p) = fit_sine(&ts, &ys, w);
        let (m_ref, p_ref) = h24(LoopGain::DatasheetRevD.ka(), 1e-3, 90e-6, f);
        assert!(
            (20.0 * (a / amp / m_ref).log10()).abs() < 0.5,
            "{f} Hz gain"
        );
        assert!((p - p_ref).to_degrees().abs() < 5.0, "{f} Hz phase");
    }
}

#[test]
fn module_reports_tracking_error_and_serial_angle() {
    let mut m = ResolverModule::new(ModuleParams::default(), 1.0).unwrap();
    let out = m.step(1.0 + 0.01, DT).unwrap();
    assert!((out.tracking_error_rad - (1.01 - out.converter.phi_rad)).abs() < 1e-15);
    assert!(out.servo_enabled && out.trip.is_none());
    assert_eq!(
        out.converter.angle_12bit,
        ((out.converter.phi_rad * LSB_PER_RAD).floor() as i64).rem_euclid(4096) as u16
    );
}
