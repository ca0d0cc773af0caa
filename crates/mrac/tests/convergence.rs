//! Closed-loop proof of the adaptive law with an ideal position loop (`X = XC`) and an in-test
//! spring surface of unknown stiffness and position: `f → xE + fR/kE` (3.7), `e → 0`, and the
//! printed sign of (3.38) backs away from the surface.

mod common;

use common::{Spring, run_ideal};
use mrac::{
    AxisConfig, AxisController, Butterworth, Discretisation, FLawSign, Iir, MracConfig,
    ReferenceChange,
};
use proptest::prelude::*;

fn config(method: Discretisation, sign: FLawSign) -> AxisConfig {
    let mut cfg = AxisConfig::thesis_sec4();
    cfg.impedance_method = method;
    cfg.reference_method = method;
    cfg.mrac = MracConfig::THESIS_SEC4
        .to_builder()
        .f_sign(sign)
        .build()
        .unwrap();
    cfg
}

/// Settling time used for kE in [1, 200] N/mm with the §4 gains. The slowest case is the
/// softest surface: the f-loop's rate is about a1·wp·kE ≈ 0.55 kE 1/s, so kE = 1 needs the most.
fn t_end_s(k_e: f64) -> f64 {
    if k_e < 5.0 { 60.0 } else { 25.0 }
}

fn check_converged(k_e: f64, x_e: f64, method: Discretisation, dt: f64) -> f64 {
    let env = Spring {
        k_e_n_per_mm: k_e,
        x_e_mm: x_e,
    };
    let mut axis = AxisController::new(config(method, FLawSign::Derived), x_e - 2.0).unwrap();
    let r = run_ideal(&mut axis, env, x_e - 2.0, 20.0, dt, t_end_s(k_e), |_, _| {});
    let s = r.last;
    let target = x_e + 10.0 / k_e; // (3.7)
    assert!(s.in_contact, "kE={k_e} xE={x_e}: never in contact");
    assert!(
        (s.f_mm - target).abs() < 0.01,
        "kE={k_e} xE={x_e}: f = {} mm, (3.7) = {target} mm",
        s.f_mm
    );
    assert!(s.e_n.abs() < 0.05, "kE={k_e} xE={x_e}: e = {} N", s.e_n);
    assert!(s.em_n.abs() < 1e-6, "reference model has decayed");
    r.rms_e_minus_em_n
}

proptest! {
    #![proptest_config(ProptestConfig { failure_persistence: None, ..ProptestConfig::with_cases(24) })]

    /// (3.7) for unknown kE ∈ [1, 200] N/mm, xE ∈ [0, 200] mm, exact ZOH at 1 kHz.
    #[test]
    fn f_converges_to_xe_plus_fr_over_ke(k_e in 1.0f64..200.0, x_e in 0.0f64..200.0) {
        check_converged(k_e, x_e, Discretisation::ExactZoh, 1e-3);
    }

    /// The same with the thesis's explicit Euler at 1 kHz.
    #[test]
    fn f_converges_with_thesis_euler(k_e in 1.0f64..200.0, x_e in 0.0f64..200.0) {
        check_converged(k_e, x_e, Discretisation::Euler, 1e-3);
    }
}

/// The ends of the ranges, and the contact force following `fR − em` (RMS of `e − em` reported).
#[test]
fn corners_of_the_range_and_rms_of_e_minus_em() {
    for &k_e in &[1.0, 64.0, 200.0] {
        for &x_e in &[0.0, 200.0] {
            let rms = check_converged(k_e, x_e, Discretisation::ExactZoh, 1e-3);
            println!(
                "kE = {k_e:6.1} N/mm, xE = {x_e:5.1} mm: RMS(e - em) over contact = {rms:.4} N"
            );
            // the force follows the prescribed course fR - em to within a fraction of fR
            assert!(rms < 3.0, "RMS(e - em) = {rms} N");
        }
    }
}

/// §5.1 rate (4.9 ms, 204 Hz) with the thesis's Euler and the §4 numbers (kE = 64, xE = 30).
#[test]
fn converges_at_the_thesis_sample_rate() {
    let rms = check_converged(64.0, 30.0, Discretisation::Euler, 1.0 / 204.0);
    println!("204 Hz Euler, kE = 64: RMS(e - em) = {rms:.4} N");
}

/// The printed sign `f = f(0) − a1∫q − a2 q` makes the robot back away: after contact the
/// position retreats out of the surface and the force never reaches fR.
#[test]
fn printed_sign_backs_away_from_the_surface() {
    for &k_e in &[1.0, 64.0, 200.0] {
        let env = Spring {
            k_e_n_per_mm: k_e,
            x_e_mm: 30.0,
        };
        let mut axis =
            AxisController::new(config(Discretisation::ExactZoh, FLawSign::AsPrinted), 28.0)
                .unwrap();
        let r = run_ideal(&mut axis, env, 28.0, 20.0, 1e-3, 20.0, |_, _| {});
        assert!(r.lost_contact, "kE={k_e}: printed sign should lose contact");
        assert!(
            r.min_x_after_contact_mm < 30.0,
            "kE={k_e}: it backs out of the surface"
        );
        assert!(
            r.last.f_mm < 30.0,
            "kE={k_e}: f = {} mm moves away",
            r.last.f_mm
        );
        assert!(
            r.last.force_n < 1.0,
            "kE={k_e}: force {} N never held",
            r.last.force_n
        );
        // and the derived sign, same run, holds fR
        let mut good =
            AxisController::new(config(Discretisation::ExactZoh, FLawSign::Derived), 28.0).unwrap();
        let g = run_ideal(&mut good, env, 28.0, 20.0, 1e-3, 20.0, |_, _| {});
        assert!(!g.lost_contact && (g.last.force_n - 10.0).abs() < 0.05);
    }
}

/// Fig. 5.4: once in stable contact, Fr steps 10 → 5 → 12 N and is tracked (both reactions
/// of the reference model to the change).
#[test]
fn reference_force_steps_are_tracked() {
    for change in [ReferenceChange::Shift, ReferenceChange::Step] {
        let mut cfg = config(Discretisation::Euler, FLawSign::Derived);
        cfg.reference_change = change;
        let mut axis = AxisController::new(cfg, 185.0).unwrap();
        let env = Spring {
            k_e_n_per_mm: 64.0,
            x_e_mm: 187.0,
        };
        let mut checks = Vec::new();
        let dt = 1.0 / 204.0;
        let mut x = 185.0;
        for n in 0..(45.0 / dt) as u32 {
            let t = f64::from(n) * dt;
            if (t - 15.0).abs() < dt / 2.0 {
                axis.set_reference_force_n(5.0).unwrap();
            }
            if (t - 30.0).abs() < dt / 2.0 {
                axis.set_reference_force_n(12.0).unwrap();
            }
            let s = axis.step_tracking(env.force_n(x), 185.0 + 40.0 * t, dt);
            x = s.xc_mm;
            for &(tc, fr) in &[(14.9, 10.0), (29.9, 5.0), (44.9, 12.0)] {
                if (t - tc).abs() < dt / 2.0 {
                    checks.push((fr, s.force_n, s.f_mm));
                }
            }
        }
        assert_eq!(checks.len(), 3);
        for (fr, f, fpos) in checks {
            assert!(
                (f - fr).abs() < 0.05,
                "{change:?}: force {f} N vs fR {fr} N"
            );
            assert!(
                (fpos - (187.0 + fr / 64.0)).abs() < 0.01,
                "{change:?}: f = {fpos}"
            );
        }
    }
}

/// With the 5 Hz Butterworth in the loop (designed filter, unity DC) at the thesis's 204 Hz
/// and 120 Hz, the ideal loop still converges to (3.7) on surfaces up to 20 N/mm.
#[test]
fn converges_with_the_5_hz_filter_in_the_loop() {
    for fs in [204.0, 120.0] {
        for k_e in [1.0, 5.0, 20.0] {
            let mut cfg = config(Discretisation::Euler, FLawSign::Derived);
            cfg.force_filter = Butterworth::lowpass(3, 5.0, fs).unwrap();
            let mut axis = AxisController::new(cfg, 98.0).unwrap();
            let env = Spring {
                k_e_n_per_mm: k_e,
                x_e_mm: 100.0,
            };
            let r = run_ideal(&mut axis, env, 98.0, 20.0, 1.0 / fs, 60.0, |_, _| {});
            let force = env.force_n(r.last.xc_mm);
            assert!((force - 10.0).abs() < 0.05, "fs={fs} kE={k_e}: {force} N");
            assert!((r.last.f_mm - (100.0 + 10.0 / k_e)).abs() < 0.01);
        }
    }
}

/// Pinned finding (SPEC, "Contact stiffness"): a 64 N/mm surface behind an *ideal* position
/// loop with the 5 Hz force filter at 120 Hz or 204 Hz is not stable — the force bounces off
/// the surface with hundreds of N. The plant must add the robot's series compliance.
#[test]
fn stiff_surface_with_the_5_hz_filter_and_an_ideal_loop_is_unstable() {
    for fs in [204.0, 120.0] {
        let mut cfg = config(Discretisation::Euler, FLawSign::Derived);
        cfg.force_filter = Butterworth::lowpass(3, 5.0, fs).unwrap();
        let mut axis = AxisController::new(cfg, 98.0).unwrap();
        let env = Spring {
            k_e_n_per_mm: 64.0,
            x_e_mm: 100.0,
        };
        let mut peak: f64 = 0.0;
        let mut x = 98.0;
        for n in 0..(20.0 * fs) as u32 {
            let f = env.force_n(x);
            peak = peak.max(f);
            x = axis
                .step_tracking(f, 98.0 + 20.0 * f64::from(n) / fs, 1.0 / fs)
                .xc_mm;
        }
        assert!(peak > 100.0, "fs={fs}: peak {peak} N");
    }
}

/// The printed (5.1) run verbatim has DC gain 1.0323: the loop regulates the *filtered* force
/// to fR, so the true contact force settles 3.1 % low, at fR/1.0323.
#[test]
fn printed_5_1_filter_leaves_a_3_percent_force_error() {
    let mut cfg = config(Discretisation::Euler, FLawSign::Derived);
    cfg.force_filter = Iir::thesis_5_1();
    let mut axis = AxisController::new(cfg, 98.0).unwrap();
    let env = Spring {
        k_e_n_per_mm: 5.0,
        x_e_mm: 100.0,
    };
    let r = run_ideal(&mut axis, env, 98.0, 20.0, 1.0 / 204.0, 60.0, |_, _| {});
    let force = env.force_n(r.last.xc_mm);
    let dc = 0.0032 / 0.0031;
    assert!(
        (r.last.force_n - 10.0).abs() < 0.01,
        "filtered force regulated to fR"
    );
    assert!((force - 10.0 / dc).abs() < 0.01, "true force {force} N");
}

/// (4.5) prints the contact condition `Xm < Xe` with `Fc = Ke (Xm − Xe)`: a force that is
/// *negative* while in contact, which contradicts (3.2)/(3.3) and §4's `Fr = +10 N`. With that
/// literal environment and fR = +10 N no positive force can ever be produced (the wrong version
/// fails); the law itself only needs `F = +kE (X − XE)` along the axis, so a surface on the −x
/// side works with a negative reference (as §5.2's `Fz = −40 N`).
#[test]
fn contact_side_is_set_by_the_sign_of_the_reference() {
    let x_e = 30.0;
    let k_e = 64.0;
    // literal (4.5): contact for X < XE, F = kE (X − XE) ≤ 0
    let literal_4_5 = |x: f64| if x < x_e { k_e * (x - x_e) } else { 0.0 };
    let run = |f_r: f64, start: f64, speed: f64| {
        let mut cfg = config(Discretisation::ExactZoh, FLawSign::Derived);
        cfg.reference_force_n = f_r;
        let mut axis = AxisController::new(cfg, start).unwrap();
        let dt = 1e-3;
        let mut x = start;
        let mut max_force: f64 = f64::NEG_INFINITY;
        for n in 0..30_000u32 {
            let f = literal_4_5(x);
            max_force = max_force.max(f);
            x = axis
                .step_tracking(f, start + speed * dt * f64::from(n), dt)
                .xc_mm;
        }
        (axis.state(), max_force)
    };
    // approaching from above (decreasing X) with fR = +10 N as §4: never a positive force
    let (s, max_force) = run(10.0, 35.0, -20.0);
    assert!(max_force <= 0.0 && (s.force_n - 10.0).abs() > 5.0);
    // the same surface with fR = −10 N: converges to (3.7) xE + fR/kE, below the surface
    let (s, _) = run(-10.0, 35.0, -20.0);
    assert!((s.force_n + 10.0).abs() < 0.05, "{}", s.force_n);
    assert!((s.f_mm - (x_e - 10.0 / k_e)).abs() < 0.01);
}

/// Fig. 4.9: the adaptive loop follows a slow (ζ = 1.5, ω = 5 rad/s) and a fast (ζ = 1.5,
/// ω = 100 rad/s) reference model: both end at fR, and the force stays within a small RMS of
/// the prescribed course `fR − em` (reported).
#[test]
fn follows_fast_and_slow_reference_models() {
    for w in [5.0, 100.0] {
        let mut cfg = config(Discretisation::ExactZoh, FLawSign::Derived);
        cfg.mrac = cfg
            .mrac
            .to_builder()
            .reference_model(1.5, w)
            .build()
            .unwrap();
        let mut axis = AxisController::new(cfg, 28.0).unwrap();
        let env = Spring {
            k_e_n_per_mm: 64.0,
            x_e_mm: 30.0,
        };
        let r = run_ideal(&mut axis, env, 28.0, 20.0, 1e-3, 20.0, |_, _| {});
        println!(
            "ζ = 1.5, ω = {w} rad/s: RMS(e − em) = {:.4} N",
            r.rms_e_minus_em_n
        );
        assert!((r.last.force_n - 10.0).abs() < 0.05);
        assert!(
            r.rms_e_minus_em_n < 0.5,
            "RMS(e − em) = {} N",
            r.rms_e_minus_em_n
        );
    }
}
