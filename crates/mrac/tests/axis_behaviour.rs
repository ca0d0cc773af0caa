//! Axis-controller behaviour around contact: velocity reset, f(0) latching, bumpless impedance
//! change, latched vs re-armed contact, anti-windup bounds in the loop.

mod common;

use common::{Spring, run_ideal};
use mrac::{
    AxisConfig, AxisController, Bounds, ContactConfig, ContactLatch, ContactPolarity,
    Discretisation, FreeMotion, ImpedanceParams, MracConfig,
};

const ENV: Spring = Spring {
    k_e_n_per_mm: 64.0,
    x_e_mm: 30.0,
};

#[test]
fn free_motion_tracks_f0_and_contact_latches_it_with_zero_velocity() {
    for free in [FreeMotion::TrackReference, FreeMotion::Filter] {
        let mut cfg = AxisConfig::thesis_sec4();
        cfg.free_motion = free;
        let x0 = -80.0;
        let mut axis = AxisController::new(cfg, x0).unwrap();
        let dt = 1e-3;
        let mut x = x0;
        let mut before = axis.state();
        for n in 0..10_000u32 {
            let s = axis.step_tracking(ENV.force_n(x), x0 + 20.0 * f64::from(n) * dt, dt);
            x = s.xc_mm;
            if s.in_contact {
                // f(0) holds the position where contact happened (the previous XC)
                assert_eq!(s.f0_mm, before.xc_mm, "{free:?}");
                // the filter restarted from rest: one Euler step of velocity at most
                assert!(
                    s.xc_velocity_mm_s.abs() < 0.5,
                    "{free:?}: {}",
                    s.xc_velocity_mm_s
                );
                if free == FreeMotion::Filter {
                    assert!((before.xc_velocity_mm_s - 20.0).abs() < 1.0);
                }
                // the reference model starts from em = fR
                assert_eq!(s.em_n, 10.0);
                assert_eq!(s.e_dot_n_s, 0.0);
                break;
            }
            // free motion: q = 0, so xR is the free trajectory f(0) (kp(0) = kd(0) = 0)
            assert_eq!(s.q_n, 0.0);
            assert_eq!(s.x_ref_mm, s.x_desired_mm);
            if free == FreeMotion::TrackReference {
                assert_eq!(s.xc_mm, s.x_ref_mm);
            } else if n > 4000 {
                // with the filter running on a ramp: XC = XR + fR/k − b v/k (ramp lag); the
                // returned XC is the state one sample dt ahead of XR, hence + v dt
                let offset = 10.0 / 10.0 - 6.32 * 20.0 / 10.0 + 20.0 * dt;
                assert!(
                    (s.xc_mm - s.x_ref_mm - offset).abs() < 0.01,
                    "{}",
                    s.xc_mm - s.x_ref_mm
                );
            }
            before = s;
        }
        assert!(axis.in_contact());
    }
}

#[test]
fn impedance_change_in_contact_is_bumpless() {
    let mut cfg = AxisConfig::thesis_sec4();
    cfg.impedance_method = Discretisation::ExactZoh;
    let mut axis = AxisController::new(cfg, 28.0).unwrap();
    let r = run_ideal(&mut axis, ENV, 28.0, 20.0, 1e-3, 0.3, |_, _| {}); // mid-transient
    let s0 = r.last;
    axis.set_impedance(ImpedanceParams::new(1.0, 5.0, 3.0).unwrap()); // Fig. 5.2's second set
    let s1 = axis.step(ENV.force_n(s0.xc_mm), 1e-3);
    let jump = (s1.xc_mm - s0.xc_mm).abs();
    assert!(
        jump < 2.0 * s0.xc_velocity_mm_s.abs() * 1e-3 + 1e-6,
        "XC moved {jump} mm"
    );
    assert!((s1.xc_velocity_mm_s - s0.xc_velocity_mm_s).abs() < 0.1);
    // and it still converges with the new impedance
    let r = run_ideal(&mut axis, ENV, s1.xc_mm, 0.0, 1e-3, 20.0, |_, _| {});
    assert!((r.last.force_n - 10.0).abs() < 0.05);
}

#[test]
fn rearmed_contact_returns_to_free_motion_latched_does_not() {
    for latch in [ContactLatch::Latched, ContactLatch::Rearm] {
        let mut cfg = AxisConfig::thesis_sec4();
        cfg.contact = ContactConfig::new(1.0, 0.5, latch, ContactPolarity::Positive).unwrap();
        let mut axis = AxisController::new(cfg, 28.0).unwrap();
        let r = run_ideal(&mut axis, ENV, 28.0, 20.0, 1e-3, 5.0, |_, _| {});
        assert!(r.last.in_contact);
        // the surface disappears (force 0) while the desired trajectory retreats
        let s = axis.step_tracking(0.0, 20.0, 1e-3);
        match latch {
            ContactLatch::Latched => {
                assert!(s.in_contact);
                assert_ne!(s.xc_mm, 20.0);
            }
            ContactLatch::Rearm => {
                assert!(!s.in_contact);
                assert_eq!(s.xc_mm, 20.0);
                assert_eq!(axis.integrals().f_mm, 0.0);
                assert_eq!(s.em_n, s.e_n);
            }
        }
    }
}

#[test]
fn integrator_bounds_limit_the_adaptation_in_the_loop() {
    // the integral part of f may move at most 0.05 mm and kp, kd may not adapt by
    // integration at all: (3.7) needs f − f(0) ≈ 0.14 mm here, so fR cannot be reached
    let mut cfg = AxisConfig::thesis_sec4();
    cfg.mrac = MracConfig::THESIS_SEC4
        .to_builder()
        .integrator_bounds(
            Bounds::symmetric(0.05),
            Bounds::symmetric(0.0),
            Bounds::symmetric(0.0),
        )
        .build()
        .unwrap();
    let mut axis = AxisController::new(cfg, 28.0).unwrap();
    let r = run_ideal(&mut axis, ENV, 28.0, 20.0, 1e-3, 20.0, |_, _| {});
    assert!(axis.integrals().f_mm <= 0.05);
    assert!(
        (axis.integrals().f_mm - 0.05).abs() < 1e-12,
        "integral at its bound"
    );
    assert_eq!(axis.integrals().kp_mm_per_n, 0.0);
    assert!(r.last.force_n < 9.9, "force {} N", r.last.force_n);
}
