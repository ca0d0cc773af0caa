//! A counting (per-thread) global allocator proves the control cycle allocates nothing: axis and Cartesian
//! steps (both discretisations, contact transition, faults; both lateral laws), the filters, the
//! PID and the filter design itself.

use mrac::{
    AxisConfig, AxisController, Butterworth, CartesianContact, CartesianForceController,
    Discretisation, PidForceController, PidGains,
};
use testkit::alloc::count;

#[global_allocator]
static GLOBAL: testkit::alloc::Counting = testkit::alloc::Counting;

#[test]
fn control_cycle_allocates_nothing() {
    for method in [Discretisation::Euler, Discretisation::ExactZoh] {
        let mut cfg = AxisConfig::thesis_sec5_1();
        cfg.impedance_method = method;
        cfg.reference_method = method;
        let mut axis = AxisController::new(cfg, 185.0).unwrap();
        // the cartesian axes run with σ-modification (the leaky integrator path)
        let mut leaky = AxisConfig::thesis_sec5_2();
        leaky.mrac = leaky
            .mrac
            .to_builder()
            .leakage(mrac::Leakage::gains_only(0.01))
            .build()
            .unwrap();
        let mut cart =
            CartesianForceController::new([leaky; 3], [0.0, 0.0, 185.0], CartesianContact::CommonZ)
                .unwrap();
        let along = mrac::LateralLaw::PathImpedance {
            impedance: mrac::ImpedanceParams::THESIS,
            method,
        };
        let mut path = CartesianForceController::with_lateral_law(
            [leaky; 3],
            [0.0, 0.0, 185.0],
            CartesianContact::CommonZ,
            along,
        )
        .unwrap();
        let mut pid = PidForceController::new(PidGains::new(0.01, 0.1, 0.0, 5.0, 0.01).unwrap());
        let ((), n) = count(|| {
            let dt = 1.0 / 204.0;
            let mut x = 185.0;
            for k in 0..3000u32 {
                let t = f64::from(k) * dt;
                if k == 1500 {
                    axis.set_reference_force_n(5.0).unwrap();
                }
                let f = if x > 187.0 { 64.0 * (x - 187.0) } else { 0.0 };
                x = axis.step_tracking(f, 185.0 + 20.0 * t, dt).xc_mm;
                let s = cart.step([0.1, -0.1, f], dt);
                std::hint::black_box(s);
                let xd = [0.0, 0.0, 185.0 + 20.0 * t];
                let s = path.step_along_path([0.1, -0.1, f], xd, dt, |h| {
                    (k > 2000).then(|| [h[0], h[1] + 0.01 * f64::from(k - 2000)])
                });
                std::hint::black_box(s);
                std::hint::black_box(pid.step(10.0, f, dt).ok());
            }
            // fault paths
            std::hint::black_box(axis.step(f64::NAN, dt));
            std::hint::black_box(axis.step(1.0, -1.0));
            std::hint::black_box(cart.step([f64::NAN, 0.0, 0.0], dt));
            std::hint::black_box(path.step([f64::NAN, 0.0, 0.0], dt));
            let mut bw = Butterworth::lowpass(8, 40.0, 1000.0).unwrap();
            std::hint::black_box(bw.step(1.0));
        });
        assert!(axis.in_contact());
        assert!(path.hold_xy_mm().is_some());
        assert_eq!(n, 0, "{method:?}: {n} allocations in the cycle");
    }
}

#[test]
fn impact_compensated_cycle_allocates_nothing() {
    let model = mrac::ImpactModel {
        b: [0.05, 0.02, 0.0],
        a: [-1.6, 0.7],
    };
    let mut cfg = AxisConfig::thesis_sec5_1();
    cfg.impact =
        mrac::ImpactCompensation::On(mrac::ImpactConfig::new(model, 0.3, 0.1, 1.0).unwrap());
    let mut axis = AxisController::new(cfg, 185.0).unwrap();
    let ((), n) = count(|| {
        let dt = 1.0 / 204.0;
        let mut x = 185.0;
        for k in 0..2000u32 {
            let f = if x > 187.0 { 64.0 * (x - 187.0) } else { 0.0 };
            x = axis
                .step_tracking(f, 185.0 + 20.0 * f64::from(k) * dt, dt)
                .xc_mm;
            std::hint::black_box(axis.impact_prediction_n());
        }
        std::hint::black_box(axis.step(f64::NAN, dt));
    });
    assert!(axis.in_contact());
    assert_eq!(n, 0, "{n} allocations in the impact-compensated cycle");
}
