//! Loss of track: beyond the maximum tracking rate (VCO saturation), on signal loss, and
//! never in normal operation; the latched protective comparator.

use core::f64::consts::TAU;
use proptest::prelude::*;
use resolver::{
    Ad2s90Params, ComparatorParams, LossOfTrackComparator, ModuleParams, ResolverModule,
    ResolverParams, SignalPath, TripCause,
};

const DT: f64 = 50e-6;

/// Ramps the shaft at `accel` rev/s² up to `v_final` rev/s and holds it for `hold_s`; returns
/// (first trip time, the cause, peak converter velocity).
fn overspeed_run(
    cmp: ComparatorParams,
    v_final: f64,
    hold_s: f64,
) -> (Option<f64>, Option<TripCause>, f64) {
    let params = ModuleParams {
        comparator: cmp,
        ..ModuleParams::default()
    };
    let mut m = ResolverModule::new(params, 0.0).unwrap();
    let accel = 4000.0;
    let (mut th, mut v, mut t) = (0.0, 0.0f64, 0.0);
    let mut trip_t = None;
    let mut vpeak: f64 = 0.0;
    let t_end = v_final / accel + hold_s;
    while t < t_end {
        t += DT;
        v = (v + accel * DT).min(v_final);
        th += TAU * v * DT;
        let out = m.step(th, DT).unwrap();
        vpeak = vpeak.max(out.converter.velocity_rps);
        if !out.servo_enabled && trip_t.is_none() {
            trip_t = Some(t);
        }
    }
    (trip_t, m.comparator().trip_cause(), vpeak)
}

#[test]
fn maximum_tracking_rate_375_rps_emerges_from_vco_saturation() {
    let error_only = ComparatorParams {
        velocity_threshold_rps: None,
        ..ComparatorParams::default()
    };
    // Below the limit: tracks (acceleration error only), no trip.
    let (trip, _, vpeak) = overspeed_run(error_only, 370.0, 0.1);
    assert!(trip.is_none(), "tripped at 370 rev/s");
    assert!(vpeak > 369.0 && vpeak < 375.0, "{vpeak}");
    // Beyond it: the VCO saturates at 375 rev/s, the error grows without bound → trip.
    let (trip, cause, vpeak) = overspeed_run(error_only, 380.0, 0.1);
    assert!(trip.is_some(), "no trip at 380 rev/s");
    assert_eq!(cause, Some(TripCause::TrackingError));
    assert!((vpeak - 375.0).abs() < 1e-9, "VCO rate limit {vpeak}");
}

#[test]
fn velocity_comparator_trips_on_the_vco_voltage() {
    // The thesis's circuit: a threshold on the VCO/VEL signal. Set just under the VCO limit it
    // detects the saturated VCO of an overspeed; at the default 100 rev/s it trips on speed.
    let vel_only = ComparatorParams {
        velocity_threshold_rps: Some(374.0),
        error_threshold_rad: None,
    };
    assert!(overspeed_run(vel_only, 370.0, 0.05).0.is_none());
    let (trip, cause, _) = overspeed_run(vel_only, 400.0, 0.05);
    assert!(trip.is_some());
    assert_eq!(cause, Some(TripCause::Velocity));
    let (trip, cause, _) = overspeed_run(ComparatorParams::default(), 150.0, 0.01);
    assert!(trip.is_some());
    assert_eq!(cause, Some(TripCause::Velocity));
}

#[test]
fn signal_loss_trips_at_rest_and_in_motion_and_stays_latched() {
    for &rps in &[0.0, 20.0] {
        let params = ModuleParams::default();
        let mut m = ResolverModule::new(params, 0.7).unwrap();
        let mut th = 0.7;
        for _ in 0..400 {
            th += TAU * rps * DT;
            assert!(m.step(th, DT).unwrap().servo_enabled);
        }
        m.resolver_mut().set_signal_loss(true);
        let mut trip_t = None;
        for k in 1..=20_000u32 {
            // In motion, the motor keeps turning after the cable broke.
            th += TAU * rps * DT;
            let out = m.step(th, DT).unwrap();
            if !out.servo_enabled {
                trip_t = Some(f64::from(k) * DT);
                break;
            }
        }
        let t = trip_t.expect("signal loss must trip");
        eprintln!("{rps} rev/s: signal loss tripped after {:.1} ms", t * 1e3);
        assert!(t < 0.2, "trip after {t} s");
        assert_eq!(m.comparator().trip_cause(), Some(TripCause::TrackingError));
        // Restore the signal: the converter re-acquires, but the servo stays off (latched).
        m.resolver_mut().set_signal_loss(false);
        for _ in 0..2000 {
            th += TAU * rps * DT;
            assert!(!m.step(th, DT).unwrap().servo_enabled);
        }
        // After reset the (re-locked) module enables the servo again.
        m.reset_comparator();
        assert!(m.step(th + TAU * rps * DT, DT).unwrap().servo_enabled);
    }
}

#[test]
fn signal_loss_without_integrator_offset_trips_only_when_moving() {
    // Documents the mechanism: at rest with no offset nothing drives the VCO, the frozen
    // angle stays right and no comparator can notice.
    let params = ModuleParams {
        converter: Ad2s90Params::ideal(),
        ..ModuleParams::default()
    };
    let mut m = ResolverModule::new(params, 0.7).unwrap();
    m.resolver_mut().set_signal_loss(true);
    for _ in 0..20_000 {
        assert!(m.step(0.7, DT).unwrap().servo_enabled);
    }
}

#[test]
fn comparator_latches_and_fails_safe() {
    let mut c = LossOfTrackComparator::new(ComparatorParams::default()).unwrap();
    assert!(c.update(50.0, 0.01));
    assert!(!c.update(0.0, 0.2)); // 11.5° > 10°
    assert_eq!(c.trip_cause(), Some(TripCause::TrackingError));
    assert!(!c.update(0.0, 0.0), "latched");
    c.reset();
    assert!(c.update(0.0, 0.0));
    assert!(!c.update(f64::NAN, 0.0));
    assert_eq!(c.trip_cause(), Some(TripCause::InvalidSignal));
    assert!(
        LossOfTrackComparator::new(ComparatorParams {
            velocity_threshold_rps: Some(-1.0),
            ..ComparatorParams::default()
        })
        .is_err()
    );
}

/// A randomised "normal" motion: piecewise-constant accelerations within ±`a_max`, speed
/// clamped to ±50 rev/s (the motors' no-load speed), slightly non-ideal resolver with noise.
fn normal_motion(seed_accels: &[f64], seg_s: f64, a_max: f64, res: ResolverParams) -> (bool, f64) {
    let params = ModuleParams {
        resolver: res,
        path: SignalPath::Auto,
        ..ModuleParams::default()
    };
    let mut m = ResolverModule::new(params, 0.0).unwrap();
    let (mut th, mut v) = (0.0f64, 0.0f64);
    let mut worst: f64 = 0.0;
    let steps_per_seg = (seg_s / DT) as usize;
    for &u in seed_accels {
        let a = u * a_max;
        for _ in 0..steps_per_seg {
            v = (v + a * DT).clamp(-50.0, 50.0);
            th += TAU * v * DT;
            let out = m.step(th, DT).unwrap();
            worst = worst.max(out.tracking_error_rad.abs());
            if !out.servo_enabled {
                return (false, worst);
            }
        }
    }
    (true, worst)
}

#[test]
fn never_trips_in_a_long_randomised_normal_motion() {
    // 20 s of motion from a fixed pseudo-random sequence, 1 % mismatch, 5 mV noise.
    let mut g = resolver::SplitMix64::new(2026);
    let accels: Vec<f64> = (0..400).map(|_| 2.0 * g.next_open01() - 1.0).collect();
    let res = ResolverParams {
        amplitude_mismatch: 0.01,
        noise_rms_v: 0.005,
        ..ResolverParams::default()
    };
    let (ok, worst) = normal_motion(&accels, 0.05, 3000.0, res);
    eprintln!(
        "20 s randomised motion: worst tracking error {:.2}°",
        worst.to_degrees()
    );
    assert!(ok);
}

proptest! {
    #[test]
    fn never_trips_in_randomised_normal_motion(
        accels in proptest::collection::vec(-1.0f64..1.0, 4..12),
        a_max in 100.0f64..3000.0,
        mismatch in -0.02f64..0.02,
        seed in any::<u64>(),
    ) {
        let res = ResolverParams {
            amplitude_mismatch: mismatch,
            noise_rms_v: 0.003,
            noise_seed: seed,
            ..ResolverParams::default()
        };
        let (ok, worst) = normal_motion(&accels, 0.02, a_max, res);
        prop_assert!(ok, "tripped; worst error {} rad", worst);
    }
}
