//! Error handling: bad inputs and parameters give typed errors, never panics or NaN, and leave
//! the state unchanged.

use resolver::{
    Ad2s90, Ad2s90Params, CarrierSample, Envelope, LoopGain, ModuleParams, Resolver, ResolverError,
    ResolverModule, ResolverParams,
};

#[test]
fn non_finite_and_out_of_range_inputs_are_rejected_without_state_change() {
    let mut c = Ad2s90::locked_at(Ad2s90Params::default(), 0.3).unwrap();
    c.step(0.31, 50e-6).unwrap();
    let before = c;
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert!(matches!(
            c.step(bad, 50e-6),
            Err(ResolverError::NonFiniteInput { name: "theta_rad" })
        ));
        let e = Envelope {
            sin_v: bad,
            cos_v: 1.0,
        };
        assert!(matches!(
            c.step_envelope(e, 50e-6),
            Err(ResolverError::NonFiniteInput { name: "sin_v" })
        ));
        let s = CarrierSample {
            sin_v: 0.0,
            cos_v: 0.0,
            ref_v: bad,
        };
        assert!(matches!(
            c.step_carrier(s, 50e-6),
            Err(ResolverError::NonFiniteInput { name: "ref_v" })
        ));
        assert!(matches!(
            c.step(0.3, bad),
            Err(ResolverError::InvalidStep { .. })
        ));
    }
    assert!(matches!(
        c.step(2e12, 50e-6),
        Err(ResolverError::InputOutOfRange { .. })
    ));
    let e = Envelope {
        sin_v: 0.0,
        cos_v: 5000.0,
    };
    assert!(matches!(
        c.step_envelope(e, 50e-6),
        Err(ResolverError::InputOutOfRange { .. })
    ));
    for dt in [0.0, -1e-6, 1e-10, 51e-6, 1.0] {
        assert!(
            matches!(c.step(0.3, dt), Err(ResolverError::InvalidStep { .. })),
            "{dt}"
        );
    }
    assert_eq!(c, before);
}

#[test]
fn bad_parameters_are_rejected() {
    let bad = |p: Ad2s90Params| Ad2s90::new(p).unwrap_err();
    let d = Ad2s90Params::default();
    assert!(matches!(
        bad(Ad2s90Params {
            loop_gain: LoopGain::Custom { k1: -1.0, k2: 1.0 },
            ..d
        }),
        ResolverError::InvalidParameter {
            name: "loop_gain.k1",
            ..
        }
    ));
    assert!(matches!(
        bad(Ad2s90Params { t2_s: 2e-3, ..d }),
        ResolverError::InvalidParameter { name: "t2_s", .. }
    ));
    assert!(matches!(
        bad(Ad2s90Params {
            max_tracking_rps: f64::NAN,
            ..d
        }),
        ResolverError::InvalidParameter {
            name: "max_tracking_rps",
            ..
        }
    ));
    let r = ResolverParams::default();
    assert!(
        Resolver::new(ResolverParams {
            noise_rms_v: -1.0,
            ..r
        })
        .is_err()
    );
    assert!(
        Resolver::new(ResolverParams {
            excitation_hz: 0.0,
            ..r
        })
        .is_err()
    );
    assert!(ResolverModule::new(ModuleParams::default(), f64::NAN).is_err());
    assert!(Ad2s90::locked_at(d, f64::INFINITY).is_err());
}

#[test]
fn error_messages_name_the_value() {
    let e = ResolverError::InvalidStep { dt_s: 1e-3 };
    let s = e.to_string();
    assert!(s.contains("0.001") && s.contains("20 kHz"), "{s}");
    let e = ResolverError::InputOutOfRange {
        name: "theta_rad",
        value: 3e12,
        limit: 1e12,
    };
    assert!(e.to_string().contains("theta_rad"));
    let _: &dyn core::error::Error = &e;
}

#[test]
fn extreme_but_valid_inputs_never_produce_nan() {
    let mut c = Ad2s90::locked_at(Ad2s90Params::default(), 0.0).unwrap();
    // Wild jumps of the input (many turns per step) and large voltages.
    let mut g = resolver::SplitMix64::new(1);
    for k in 0..20_000 {
        let th = (g.next_open01() - 0.5) * 1e6;
        let dt = if k % 2 == 0 {
            50e-6
        } else {
            1e-9 + g.next_open01() * 49e-6
        };
        let out = c.step(th, dt).unwrap();
        assert!(
            out.phi_rad.is_finite() && out.vel_v.is_finite() && out.velocity_rps.abs() <= 375.0
        );
        let e = Envelope {
            sin_v: (g.next_open01() - 0.5) * 1999.0,
            cos_v: 999.0,
        };
        let out = c.step_envelope(e, 50e-6).unwrap();
        assert!(out.phi_rad.is_finite() && out.vel_v.is_finite());
    }
}

use proptest::prelude::*;

proptest! {
    #[test]
    fn any_input_sequence_keeps_outputs_finite_and_bounded(
        ops in proptest::collection::vec(
            (0u8..3, -1e4f64..1e4, -50.0f64..50.0, -50.0f64..50.0, 1e-9f64..50e-6),
            1..200,
        ),
        gain in 0u8..2,
    ) {
        let p = Ad2s90Params {
            loop_gain: if gain == 0 { LoopGain::DatasheetRevD } else { LoopGain::ThesisPrinted },
            ..Ad2s90Params::default()
        };
        let mut c = Ad2s90::new(p).unwrap();
        let mut sum = 0i64;
        let start = c.counter();
        for (kind, th, s, co, dt) in ops {
            let out = match kind {
                0 => c.step(th, dt),
                1 => c.step_envelope(Envelope { sin_v: s, cos_v: co }, dt),
                _ => c.step_carrier(CarrierSample { sin_v: s, cos_v: co, ref_v: th * 1e-2 }, dt),
            }
            .unwrap();
            prop_assert!(out.phi_rad.is_finite() && out.vel_v.is_finite() && out.error_lsb.is_finite());
            prop_assert!(out.velocity_rps.abs() <= 375.0);
            sum += i64::from(out.counts_delta);
            prop_assert_eq!(out.counter, start + sum);
            prop_assert_eq!(c.last_edges().len() as i64, i64::from(out.counts_delta).abs());
        }
    }
}
