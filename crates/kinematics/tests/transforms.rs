//! Motor ↔ joint transforms (2.5)–(2.19), (2.58)–(2.62), motor rates (2.72)–(2.76), the
//! thesis's printed constants, and the errata of these equations.
#![allow(clippy::needless_range_loop)] // index loops read like the equations

mod common;
use common::*;
use kinematics::{Irb6, KinematicsError, LinkageConstants, LinkagePrimaryDimensions};
use proptest::prelude::*;

fn printed() -> Irb6 {
    Irb6::DEFAULT
        .with_linkage(LinkageConstants::thesis_printed())
        .unwrap()
}

#[test]
fn motor_zero_is_joint_zero_with_recomputed_constants() {
    let r = Irb6::DEFAULT;
    let q = r.motor_deg_to_joint_rad(&[0.0; 5]).unwrap();
    for x in q {
        assert!(x.abs() < 1e-14, "{q:?}");
    }
    let m = r.joint_rad_to_motor_deg(&[0.0; 5]).unwrap();
    for x in m {
        assert!(x.abs() < 1e-11, "{m:?}");
    }
}

#[test]
fn printed_constant_set_is_off_zero_by_the_documented_amount() {
    // Erratum (2.10): 79519.52 instead of a2'^2 + d2'^2 = 79523.53 (and l20 rounded) moves the
    // zero by a few thousandths of a degree.
    let q = printed().motor_to_joint_deg(&[0.0; 5]).unwrap();
    assert!((q[1] - 0.003882).abs() < 1e-5, "q2 = {} deg", q[1]);
    assert!(
        (q[2] + q[1] - (-0.001480)).abs() < 1e-5,
        "q2+q3 = {} deg",
        q[2] + q[1]
    );
    assert!(
        q[1].abs() > 1e-3,
        "printed set must not map M = 0 to q = 0 exactly"
    );
}

#[test]
fn recomputed_literals_equal_the_derivation_from_primary_dimensions() {
    let d = LinkageConstants::from_dimensions(&LinkagePrimaryDimensions::THESIS).unwrap();
    let r = LinkageConstants::recomputed();
    for (a, b) in [(d.joint2, r.joint2), (d.joint3, r.joint3)] {
        assert!((a.sum_sq_mm2() - b.sum_sq_mm2()).abs() < 1e-9);
        assert!((a.two_ad_mm2() - b.two_ad_mm2()).abs() < 1e-9);
        assert!((a.psi0_deg() - b.psi0_deg()).abs() < 1e-12);
        assert!((a.l0_mm() - b.l0_mm()).abs() < 1e-11);
    }
    // The caches inside the literals: an Irb6 built at run time gives the same transforms.
    let rebuilt = Irb6::DEFAULT.with_linkage(d).unwrap();
    let q = [0.1, 0.2, -0.1, 0.3, 0.4];
    let m1 = Irb6::DEFAULT.joint_rad_to_motor_deg(&q).unwrap();
    let m2 = rebuilt.joint_rad_to_motor_deg(&q).unwrap();
    let v1 = Irb6::DEFAULT.motor_rates_deg_s(&q, &[1.0; 5]).unwrap();
    let v2 = rebuilt.motor_rates_deg_s(&q, &[1.0; 5]).unwrap();
    for i in 0..5 {
        assert!((m1[i] - m2[i]).abs() < 1e-9);
        assert!((v1[i] - v2[i]).abs() < 1e-9);
    }
}

#[test]
fn thesis_printed_constants_are_reproduced() {
    // (2.6)/(2.7)/(2.11)/(2.12), each compared at the precision it is printed with
    // (the thesis truncates some: d2' = 141.568 is printed 141.56, 2a'd' = 69054.026 as 69054.02).
    let p = LinkagePrimaryDimensions::THESIS;
    let a2p = (p.b2_mm.powi(2) + p.c2_mm.powi(2)).sqrt();
    let d2p = (p.e2_mm.powi(2) + p.f2_mm.powi(2)).sqrt();
    let omega2 = (p.e2_mm / p.f2_mm).atan() * DEG;
    let phi2 = (p.b2_mm / p.c2_mm).atan() * DEG;
    assert!((a2p - 243.89).abs() < 0.005, "a2' = {a2p}");
    assert!((d2p - 141.56).abs() < 0.01, "d2' = {d2p}");
    assert!((omega2 - 73.59).abs() < 0.005, "Omega2 = {omega2}");
    assert!((phi2 - 39.46).abs() < 0.005, "phi2 = {phi2}");
    let lk = LinkageConstants::recomputed();
    assert!((lk.joint2.psi0_deg() - 66.95).abs() < 0.005, "psi20");
    assert!(
        (lk.joint2.l0_mm() - 229.1).abs() < 0.01,
        "l20 = {}",
        lk.joint2.l0_mm()
    );
    assert!(
        (lk.joint2.two_ad_mm2() - 69054.02).abs() < 0.01,
        "2 a2' d2'"
    );
    assert!((lk.joint3.psi0_deg() - 50.54).abs() < 0.005, "psi30");
    assert!(
        (lk.joint3.l0_mm() - 188.78).abs() < 0.005,
        "l30 = {}",
        lk.joint3.l0_mm()
    );
    assert!(
        (lk.joint3.two_ad_mm2() - 69020.61).abs() < 0.005,
        "2 a3' d3'"
    );
    // Erratum (2.10): the printed 79519.52 is not a2'^2 + d2'^2 = 79523.53.
    assert!((lk.joint2.sum_sq_mm2() - 79523.53).abs() < 1e-9);
    assert!((lk.joint2.sum_sq_mm2() - 79519.52).abs() > 4.0);
}

#[test]
fn joint_1_4_5_are_the_printed_linear_maps() {
    let r = Irb6::DEFAULT;
    // (2.5), (2.17), (2.19) with M2 = M3 = 0 (q2 = q3 = 0).
    let q = r
        .motor_to_joint_deg(&[158.0, 0.0, 0.0, -128.0, 76.0])
        .unwrap();
    assert!((q[0] + 1.0).abs() < 1e-12);
    assert!((q[3] - 1.0).abs() < 1e-12);
    assert!((q[4] - (1.0 + 1.6842)).abs() < 1e-12);
}

#[test]
fn screw_travel_of_five_mm_per_motor_rev() {
    // (2.8): l2 = M2/72 + l20, one motor revolution = 5 mm of screw.
    let r = Irb6::DEFAULT;
    let lk = r.linkage().joint2;
    let q = r
        .motor_deg_to_joint_rad(&[0.0, 360.0, 0.0, 0.0, 0.0])
        .unwrap();
    let psi = q[1] + lk.psi0_deg() * RAD;
    let l = (lk.sum_sq_mm2() - lk.two_ad_mm2() * psi.cos()).sqrt();
    assert!((l - lk.l0_mm() - 5.0).abs() < 1e-10);
}

proptest! {
    #[test]
    fn joint_motor_joint_round_trip(q in q_in_limits()) {
        prop_assume!(q_linkage_ok(&q));
        for robot in [Irb6::DEFAULT, printed()] {
            let q_deg = q.map(|x| x * DEG);
            let m = robot.joint_to_motor_deg(&q_deg).unwrap();
            let back = robot.motor_to_joint_deg(&m).unwrap();
            for i in 0..5 {
                prop_assert!((back[i] - q_deg[i]).abs() <= 1e-9, "q{} {} vs {}", i + 1, back[i], q_deg[i]);
            }
        }
    }

    #[test]
    fn motor_joint_motor_round_trip(q in q_in_limits()) {
        prop_assume!(q_linkage_ok(&q));
        let robot = Irb6::DEFAULT;
        let m = robot.joint_rad_to_motor_deg(&q).unwrap();
        let q2 = robot.motor_deg_to_joint_rad(&m).unwrap();
        let m2 = robot.joint_rad_to_motor_deg(&q2).unwrap();
        for i in 0..5 {
            prop_assert!((m2[i] - m[i]).abs() <= 1e-9, "M{} {} vs {}", i + 1, m2[i], m[i]);
        }
    }

    #[test]
    fn motor_rates_equal_finite_differences_of_joint_to_motor(q in q_in_limits(),
            dq in proptest::array::uniform5(-1.0..1.0f64)) {
        prop_assume!(q_linkage_ok(&q));
        let robot = Irb6::DEFAULT;
        let rates = robot.motor_rates_deg_s(&q, &dq).unwrap();
        let h = 1e-6;
        let qp: [f64; 5] = std::array::from_fn(|i| q[i] + h * dq[i]);
        let qm: [f64; 5] = std::array::from_fn(|i| q[i] - h * dq[i]);
        let mp = robot.joint_rad_to_motor_deg(&qp).unwrap();
        let mm = robot.joint_rad_to_motor_deg(&qm).unwrap();
        for i in 0..5 {
            let fd = (mp[i] - mm[i]) / (2.0 * h);
            prop_assert!((fd - rates[i]).abs() <= 1e-5 * (1.0 + fd.abs()), "dM{}: {} vs fd {}", i + 1, rates[i], fd);
        }
    }
}

/// (2.59) as printed: `72 (√(−69054.02 cos(q2 + 66.95°) + 80377.94) − 229.1)`.
fn m2_printed_2_59(q2_deg: f64) -> f64 {
    72.0 * ((-69054.02 * ((q2_deg + 66.95) * RAD).cos() + 80377.94).sqrt() - 229.1)
}
/// (2.60) as printed: `72 (√(−69054.02 cos(q3 + q2 + 50.54°) + 79504.58) − 188.68)`.
fn m3_printed_2_60(q23_deg: f64) -> f64 {
    72.0 * ((-69054.02 * ((q23_deg + 50.54) * RAD).cos() + 79504.58).sqrt() - 188.68)
}

#[test]
fn erratum_2_59_printed_constant_fails_the_round_trip() {
    let r = printed();
    // Printed (2.59) at q2 = 0 should give M2 = 0 (l2 = l20 = 229.1); it gives > 100 motor-deg.
    assert!(
        m2_printed_2_59(0.0).abs() > 100.0,
        "{}",
        m2_printed_2_59(0.0)
    );
    // Round trip (2.10) ∘ (2.59) printed misses q2 by far more than 1e-9 deg, the corrected one not.
    for q2 in [-30.0, 0.0, 25.0] {
        let q = [0.0, q2, -q2, 0.0, 0.0];
        let wrong = r
            .motor_to_joint_deg(&[0.0, m2_printed_2_59(q2), 0.0, 0.0, 0.0])
            .unwrap();
        assert!(
            (wrong[1] - q2).abs() > 0.1,
            "printed (2.59) round trip error {}",
            wrong[1] - q2
        );
        let m = r.joint_to_motor_deg(&q).unwrap();
        let good = r.motor_to_joint_deg(&m).unwrap();
        assert!((good[1] - q2).abs() < 1e-9);
        // With 79519.52 in place of 80377.94 the printed form *is* the corrected one.
        let fixed = 72.0 * ((-69054.02 * ((q2 + 66.95) * RAD).cos() + 79519.52).sqrt() - 229.1);
        assert!((fixed - m[1]).abs() < 1e-9);
    }
}

#[test]
fn erratum_2_60_joint_2_constants_fail_the_round_trip() {
    let r = printed();
    for q23 in [-20.0, 0.0, 30.0] {
        let q = [0.0, 0.0, q23, 0.0, 0.0];
        let m = r.joint_to_motor_deg(&q).unwrap();
        let wrong = r
            .motor_to_joint_deg(&[0.0, 0.0, m3_printed_2_60(q23), 0.0, 0.0])
            .unwrap();
        // ≥ 1e-3° off: six orders of magnitude above the 1e-9° round-trip tolerance.
        assert!(
            (wrong[2] - q23).abs() > 1e-3,
            "printed (2.60) error {}",
            wrong[2] - q23
        );
        let fixed = 72.0 * ((-69020.61 * ((q23 + 50.54) * RAD).cos() + 79504.58).sqrt() - 188.78);
        assert!((fixed - m[2]).abs() < 1e-9);
    }
}

#[test]
fn erratum_2_9_q2_squared_numerator_is_out_of_domain() {
    // (2.9) as printed uses q2² (with q2 = 0 at home) where l2² belongs: the acos argument
    // (0 − 79523.53)/(−69054.03) = 1.15 is outside [−1, 1], so it cannot be the transform.
    let lk = LinkageConstants::recomputed().joint2;
    let printed_arg = (0.0f64.powi(2) - lk.sum_sq_mm2()) / -lk.two_ad_mm2();
    assert!(printed_arg > 1.0);
    assert!(printed_arg.acos().is_nan());
    let l2 = lk.l0_mm();
    let corrected = ((l2 * l2 - lk.sum_sq_mm2()) / -lk.two_ad_mm2()).acos() * DEG;
    assert!((corrected - lk.psi0_deg()).abs() < 1e-9);
}

#[test]
fn erratum_2_72_to_2_76_unit_mixing_fails_finite_differences() {
    let r = Irb6::DEFAULT;
    let q = [0.2, 0.1, 0.15, -0.3, 0.4];
    let dq = [0.1, 0.2, -0.1, 0.05, 0.3];
    let rates = r.motor_rates_deg_s(&q, &dq).unwrap();
    // (2.72) read literally with dq in rad/s gives −158·dq1: off by 180/π.
    let literal_2_72 = -158.0 * dq[0];
    assert!((rates[0] - literal_2_72 * DEG).abs() < 1e-9);
    assert!((rates[0] - literal_2_72).abs() > 50.0 * literal_2_72.abs());
    // (2.73) as printed (2.48e6, 80377.94, 69054) vs the corrected derivative of joint 2.
    let psi2 = q[1] + 66.95 * RAD;
    let printed_2_73 = 2.48e6 * psi2.sin() * dq[1] / (80377.94 - 69054.0 * psi2.cos()).sqrt();
    // 80377.94 inside the root: ≈ 0.7 % off (FD agreement of the corrected form is 1e-9).
    assert!(
        (printed_2_73 - rates[1]).abs() > 3e-3 * rates[1].abs(),
        "{printed_2_73} vs {}",
        rates[1]
    );
    // Same form with the corrected constant is right to the rounding of 2.48e6 (= 72·69054/2).
    let fixed_2_73 =
        72.0 * 69054.02 / 2.0 * psi2.sin() * dq[1] / (79519.52 - 69054.02 * psi2.cos()).sqrt();
    let rp = printed().motor_rates_deg_s(&q, &dq).unwrap();
    assert!((fixed_2_73 - rp[1]).abs() < 1e-9 * rp[1].abs());
    // (2.74) as printed (69054, 66.95° inside the root) vs corrected (69020.61, 50.54°).
    let q23 = q[1] + q[2];
    let printed_2_74 = 2.48e6 * (q23 + 50.54 * RAD).sin() * (dq[1] + dq[2])
        / (79504.58 - 69054.0 * (q23 + 66.95 * RAD).cos()).sqrt();
    assert!(
        (printed_2_74 - rp[2]).abs() > 0.05 * rp[2].abs(),
        "{printed_2_74} vs {}",
        rp[2]
    );
    let fixed_2_74 = 72.0 * 69020.61 / 2.0 * (q23 + 50.54 * RAD).sin() * (dq[1] + dq[2])
        / (79504.58 - 69020.61 * (q23 + 50.54 * RAD).cos()).sqrt();
    assert!((fixed_2_74 - rp[2]).abs() < 1e-9 * rp[2].abs());
}

#[test]
fn out_of_domain_inputs_are_typed_errors() {
    let r = Irb6::DEFAULT;
    // A screw stroke the linkage cannot reach (l2 > a' + d').
    let e = r
        .motor_deg_to_joint_rad(&[0.0, 72.0 * 300.0, 0.0, 0.0, 0.0])
        .unwrap_err();
    assert!(
        matches!(e, KinematicsError::ScrewOutOfReach { joint: 2, .. }),
        "{e}"
    );
    let e = r
        .motor_deg_to_joint_rad(&[0.0, 0.0, -72.0 * 150.0, 0.0, 0.0])
        .unwrap_err();
    assert!(
        matches!(e, KinematicsError::ScrewOutOfReach { joint: 3, .. }),
        "{e}"
    );
    // Linkage dead point: q2 + q3 + ψ30 < 0.
    let e = r
        .joint_to_motor_deg(&[0.0, -40.0, -25.0, 0.0, 0.0])
        .unwrap_err();
    assert!(
        matches!(e, KinematicsError::LinkageDeadPoint { joint: 3, .. }),
        "{e}"
    );
    let e = r
        .joint_to_motor_deg(&[0.0, -70.0, 30.0, 0.0, 0.0])
        .unwrap_err();
    assert!(
        matches!(e, KinematicsError::LinkageDeadPoint { joint: 2, .. }),
        "{e}"
    );
    // Non-finite.
    let e = r
        .motor_to_joint_deg(&[0.0, f64::NAN, 0.0, 0.0, 0.0])
        .unwrap_err();
    assert!(
        matches!(e, KinematicsError::NonFinite { input: "m_deg", index: 1, value } if value.is_nan())
    );
    assert!(
        r.joint_rad_to_motor_deg(&[f64::INFINITY, 0.0, 0.0, 0.0, 0.0])
            .is_err()
    );
    assert!(
        r.motor_rates_deg_s(&[0.0; 5], &[0.0, 0.0, f64::NAN, 0.0, 0.0])
            .is_err()
    );
    // Messages name the value and unit.
    let msg = r
        .motor_deg_to_joint_rad(&[0.0, 72.0 * 300.0, 0.0, 0.0, 0.0])
        .unwrap_err()
        .to_string();
    assert!(msg.contains("mm") && msg.contains("joint 2"), "{msg}");
}

#[test]
fn placeholder_ranges_contain_a_linkage_dead_point_and_limits_catch_it() {
    // New finding: J2 −40° with J3 −25° is inside the docs/reference/hardware.md placeholder box, but puts
    // joint 3's linkage past its dead point (q2 + q3 = −65° < −ψ30 = −50.54°).
    let r = Irb6::DEFAULT;
    let q = [0.0, -40.0 * RAD, -25.0 * RAD, 0.0, 0.0];
    let e = r.check_joint_limits(&q).unwrap_err();
    assert!(matches!(
        e,
        KinematicsError::LinkageDeadPoint { joint: 3, .. }
    ));
    assert!(
        r.check_joint_limits(&[0.0, -20.0 * RAD, -25.0 * RAD, 0.0, 0.0])
            .is_ok()
    );
    let e = r
        .check_joint_limits(&[3.0, 0.0, 0.0, 0.0, 0.0])
        .unwrap_err();
    assert!(matches!(e, KinematicsError::JointLimit { joint: 1, .. }));
}

#[test]
fn thesis_printed_set_is_literally_2_10_and_2_16() {
    // (2.10): q2 = acos[((M2/72 + 229.1)² − 79519.52)/(−69054.02)] − 66.95°
    // (2.16): q3 = acos[((M3/72 + 188.78)² − 79504.58)/(−69020.61)] − 50.54° − q2
    let r = printed();
    for (m2, m3) in [
        (0.0, 0.0),
        (500.0, -300.0),
        (-1200.0, 2500.0),
        (3000.0, 700.0),
    ] {
        let q = r.motor_to_joint_deg(&[0.0, m2, m3, 0.0, 0.0]).unwrap();
        let q2 = ((((m2 / 72.0 + 229.1f64).powi(2) - 79519.52) / -69054.02).acos()) * DEG - 66.95;
        let q3 =
            ((((m3 / 72.0 + 188.78f64).powi(2) - 79504.58) / -69020.61).acos()) * DEG - 50.54 - q2;
        assert!((q[1] - q2).abs() < 1e-10, "{} vs {q2}", q[1]);
        assert!((q[2] - q3).abs() < 1e-10, "{} vs {q3}", q[2]);
    }
}
