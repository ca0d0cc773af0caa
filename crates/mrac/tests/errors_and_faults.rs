//! Typed configuration errors naming the offending parameter, and run-time faults: a
//! non-finite force or time step sets the fault flag, integrates nothing and holds the last
//! safe output. No NaN ever reaches `XC`.

mod common;

use common::{Spring, run_ideal};
use mrac::{
    AxisConfig, AxisController, Bounds, Butterworth, CartesianContact, CartesianForceController,
    ConfigError, ContactConfig, ContactLatch, ContactPolarity, Fault, Iir, ImpedanceParams,
    MracConfig, MracGains, Param, PidGains,
};
use proptest::prelude::*;

fn with_gain(set: impl Fn(&mut MracGains)) -> Result<MracConfig, ConfigError> {
    let mut g = MracGains::THESIS_SEC4;
    set(&mut g);
    MracConfig::builder().gains(g).build()
}

#[test]
fn every_gain_is_checked_for_positivity_by_name() {
    type Setter = fn(&mut MracGains, f64);
    let cases: [(Param, Setter); 8] = [
        (Param::A1, |g, v| g.a1 = v),
        (Param::A2, |g, v| g.a2 = v),
        (Param::B1, |g, v| g.b1 = v),
        (Param::B2, |g, v| g.b2 = v),
        (Param::C1, |g, v| g.c1 = v),
        (Param::C2, |g, v| g.c2 = v),
        (Param::Wp, |g, v| g.wp = v),
        (Param::Wd, |g, v| g.wd = v),
    ];
    for (param, set) in cases {
        for bad in [0.0, -1.0] {
            let r = with_gain(|g| set(g, bad));
            assert_eq!(r, Err(ConfigError::NotPositive { param, value: bad }));
            let msg = r.unwrap_err().to_string();
            assert!(msg.contains(param.name()) && msg.contains("> 0"), "{msg}");
        }
        let r = with_gain(|g| set(g, f64::NAN));
        assert!(matches!(r, Err(ConfigError::NonFinite { param: p, .. }) if p == param));
    }
}

#[test]
fn lyapunov_condition_3_31_is_enforced() {
    // wp/wd = 2.5 1/s; 2ζω = 2.4 1/s with ζ = 1, ω = 1.2 rad/s
    let r = MracConfig::builder().reference_model(1.0, 1.2).build();
    assert_eq!(
        r,
        Err(ConfigError::LyapunovCondition {
            wp_over_wd: 2.5,
            two_zeta_omega: 2.4
        })
    );
    assert!(r.unwrap_err().to_string().contains("(3.31)"));
    // equality is not enough (strict inequality)
    assert!(
        MracConfig::builder()
            .reference_model(1.0, 1.25)
            .build()
            .is_err()
    );
    assert!(matches!(
        MracConfig::builder().reference_model(-1.0, 20.0).build(),
        Err(ConfigError::NotPositive {
            param: Param::Zeta,
            ..
        })
    ));
    assert!(matches!(
        MracConfig::builder().reference_model(1.0, 0.0).build(),
        Err(ConfigError::NotPositive {
            param: Param::Omega,
            ..
        })
    ));
    assert!(matches!(
        MracConfig::builder()
            .initial_gains(f64::INFINITY, 0.0)
            .build(),
        Err(ConfigError::NonFinite {
            param: Param::Kp0,
            ..
        })
    ));
}

#[test]
fn integrator_bounds_are_validated() {
    let bad = Bounds {
        low: 1.0,
        high: 2.0,
    }; // excludes 0
    let r = MracConfig::builder()
        .integrator_bounds(Bounds::UNBOUNDED, bad, Bounds::UNBOUNDED)
        .build();
    assert_eq!(
        r,
        Err(ConfigError::InvalidBounds {
            param: Param::KpIntegralBounds,
            low: 1.0,
            high: 2.0
        })
    );
    let nan = Bounds {
        low: f64::NAN,
        high: 1.0,
    };
    assert!(matches!(
        MracConfig::builder()
            .integrator_bounds(nan, Bounds::UNBOUNDED, Bounds::UNBOUNDED)
            .build(),
        Err(ConfigError::InvalidBounds {
            param: Param::FIntegralBounds,
            ..
        })
    ));
}

#[test]
fn other_configurations_name_their_parameter() {
    assert!(matches!(
        ImpedanceParams::new(1.0, 6.32, 0.0),
        Err(ConfigError::NotPositive {
            param: Param::Stiffness,
            ..
        })
    ));
    assert!(matches!(
        ContactConfig::new(
            f64::NAN,
            0.0,
            ContactLatch::Latched,
            ContactPolarity::Positive
        ),
        Err(ConfigError::NonFinite {
            param: Param::ContactOnThreshold,
            ..
        })
    ));
    assert!(matches!(
        Butterworth::lowpass(9, 5.0, 120.0),
        Err(ConfigError::FilterOrder { order: 9, max: 8 })
    ));
    assert!(matches!(
        Butterworth::lowpass(3, 5.0, f64::NAN),
        Err(ConfigError::NonFinite {
            param: Param::SampleRate,
            ..
        })
    ));
    assert!(matches!(
        Iir::from_coefficients(&[1.0, f64::NAN], &[1.0, 0.5]),
        Err(ConfigError::NonFinite {
            param: Param::FilterCoefficients,
            ..
        })
    ));
    assert!(matches!(
        PidGains::new(0.1, 0.1, 0.1, 0.0, 0.0),
        Err(ConfigError::NotPositive {
            param: Param::PidOutputLimit,
            ..
        })
    ));
    let mut cfg = AxisConfig::thesis_sec4();
    cfg.reference_force_n = f64::NAN;
    assert!(matches!(
        AxisController::new(cfg, 0.0),
        Err(ConfigError::NonFinite {
            param: Param::ReferenceForce,
            ..
        })
    ));
    let e = ConfigError::CutoffAboveNyquist {
        cutoff_hz: 70.0,
        sample_rate_hz: 120.0,
    };
    assert!(e.to_string().contains("70 Hz") && e.to_string().contains("(0, 60) Hz"));
    let _: &dyn core::error::Error = &e;
}

fn in_contact_axis() -> (AxisController, f64) {
    let mut axis = AxisController::new(AxisConfig::thesis_sec5_1(), 185.0).unwrap();
    let env = Spring {
        k_e_n_per_mm: 20.0,
        x_e_mm: 187.0,
    };
    let r = run_ideal(&mut axis, env, 185.0, 20.0, 1.0 / 204.0, 5.0, |_, _| {});
    assert!(r.last.in_contact);
    (axis, env.force_n(r.last.xc_mm))
}

#[test]
fn nan_force_or_bad_dt_sets_the_fault_and_holds_the_output() {
    for (force, dt, fault) in [
        (f64::NAN, 1.0 / 204.0, Fault::NonFiniteForce),
        (f64::INFINITY, 1.0 / 204.0, Fault::NonFiniteForce),
        (10.0, f64::NAN, Fault::NonFiniteDt),
        (10.0, 0.0, Fault::NonPositiveDt),
        (10.0, -1e-3, Fault::NonPositiveDt),
        (1e308, 1.0 / 204.0, Fault::NonFiniteState),
    ] {
        let (mut axis, f_ok) = in_contact_axis();
        let before = axis.state();
        let integrals = axis.integrals();
        let s = axis.step(force, dt);
        assert!(s.rejected, "{fault:?}");
        assert!(s.faults.contains(fault) && axis.faults().contains(fault));
        assert_eq!(s.xc_mm, before.xc_mm, "last safe output held");
        assert_eq!(axis.integrals(), integrals, "nothing integrated");
        // next valid sample proceeds from the untouched state; the flag stays latched
        let mut twin = in_contact_axis().0;
        let a = axis.step(f_ok, 1.0 / 204.0);
        let b = twin.step(f_ok, 1.0 / 204.0);
        assert_eq!(a.xc_mm, b.xc_mm, "{fault:?}: the bad sample left no trace");
        assert!(!a.rejected && a.faults.contains(fault));
        axis.clear_faults();
        assert!(!axis.faults().any());
    }
}

#[test]
fn non_finite_setpoints_are_rejected() {
    let (mut axis, _) = in_contact_axis();
    assert_eq!(
        axis.set_reference_force_n(f64::NAN),
        Err(Fault::NonFiniteSetpoint)
    );
    assert_eq!(axis.config().reference_force_n, 10.0);
    let s = axis.step_tracking(5.0, f64::NAN, 1e-3);
    assert!(s.rejected && s.faults.contains(Fault::NonFiniteSetpoint));
}

#[test]
fn cartesian_rejects_the_whole_vector_on_one_bad_component() {
    let cfg = AxisConfig::thesis_sec5_2();
    let mut c = CartesianForceController::new([cfg; 3], [0.0, 0.0, 0.0], CartesianContact::PerAxis)
        .unwrap();
    for _ in 0..10 {
        c.step([1.0, 2.0, 3.0], 1.0 / 120.0);
    }
    let before = c.state();
    let s = c.step([1.0, f64::NAN, 3.0], 1.0 / 120.0);
    for i in 0..3 {
        assert!(s.axes[i].rejected);
        assert!(s.axes[i].faults.contains(Fault::NonFiniteForce));
        assert_eq!(s.axes[i].xc_mm, before.axes[i].xc_mm);
    }
    assert!(s.faults().contains(Fault::NonFiniteForce));
}

proptest! {
    #![proptest_config(ProptestConfig { failure_persistence: None, ..ProptestConfig::with_cases(64) })]

    /// Any sequence of arbitrary f64 forces and time steps (NaN, ±∞, huge, negative) never
    /// produces a non-finite XC or panics.
    #[test]
    fn xc_is_always_finite(samples in proptest::collection::vec((any::<f64>(), any::<f64>()), 1..200)) {
        let mut axis = AxisController::new(AxisConfig::thesis_sec5_1(), 0.0).unwrap();
        for (f, dt) in samples {
            let s = axis.step(f, dt);
            prop_assert!(s.xc_mm.is_finite() && s.x_ref_mm.is_finite());
        }
    }
}

#[test]
fn cartesian_rejects_a_non_finite_desired_position() {
    let cfg = AxisConfig::thesis_sec5_2();
    let mut c = CartesianForceController::new([cfg; 3], [1.0, 2.0, 3.0], CartesianContact::CommonZ)
        .unwrap();
    let s = c.step_tracking([0.0; 3], [0.0, f64::INFINITY, 0.0], 1.0 / 120.0);
    for a in s.axes {
        assert!(a.rejected && a.faults.contains(Fault::NonFiniteSetpoint));
    }
    assert_eq!(s.xc_mm(), [1.0, 2.0, 3.0]);
}
