//! The 1-DOF chain (4.1)–(4.4): printed vs corrected, and consistency with the full model.
#![allow(clippy::needless_range_loop)] // index loops read like the equations

use kinematics::one_dof::{OneDof, printed};
use kinematics::{Irb6, KinematicsError};
use proptest::prelude::*;

#[test]
fn printed_chain_maps_zero_to_about_649_mm() {
    // Errata (4.2)–(4.4): 273.3 instead of 237.3, the 1.545 rad offset, and (4.3) not
    // subtracting any offset: (4.3)∘(4.2) sends X = 0 to ≈ 649 mm.
    let x = printed::motor_rad_to_x_mm(printed::x_mm_to_motor_rad(0.0).unwrap()).unwrap();
    assert!((x - 649.0).abs() < 1.0, "{x}");
}

#[test]
fn printed_constants_are_chapter_2_constants_in_motor_radians() {
    let od = OneDof::default();
    let k = od.motor_rad_per_mm(); // 72π/180
    assert!((k - 72.0 * std::f64::consts::PI / 180.0).abs() < 1e-15);
    // 0.79 is 1/k truncated.
    assert!((1.0 / k - 0.7958).abs() < 1e-4 && (1.0 / k - printed::MM_PER_MOTOR_RAD_4_3) < 0.01);
    // 108994.3 ≈ 69020.61·k², 125550.1 ≈ 79504.58·k² (to the thesis's rounding of k).
    assert!((printed::K_4_2 / (69020.61 * k * k) - 1.0).abs() < 2e-5);
    assert!((printed::C_4_2 / (79504.58 * k * k) - 1.0).abs() < 2e-5);
    // 237.3 = 188.78·k; the printed 273.3 has transposed digits.
    assert!((188.78 * k - 237.3).abs() < 0.1);
    assert!((188.78 * k - printed::L0_4_2).abs() > 30.0);
    // The offset consistent with (4.1)/(4.4) is ψ30 = 50.54° = 0.882 rad, not 1.545.
    assert!((50.54f64.to_radians() - 0.882).abs() < 1e-3);
}

#[test]
fn corrected_chain_maps_zero_to_zero() {
    let od = OneDof::default();
    assert!(od.x_mm_to_motor_rad(0.0).unwrap().abs() < 1e-12);
    assert!(od.motor_rad_to_x_mm(0.0).unwrap().abs() < 1e-9);
    // Printed (4.2) with 237.3 and ψ30 gives the corrected numbers to the printed precision.
    for x in [-100.0, 0.0, 30.0, 187.0] {
        let q = (x / 670.0f64).asin();
        let fixed =
            (-printed::K_4_2 * (q + 0.8820953564981588).cos() + printed::C_4_2).sqrt() - 237.3;
        let ours = od.x_mm_to_motor_rad(x).unwrap();
        assert!((fixed - ours).abs() < 0.1, "x = {x}: {fixed} vs {ours}");
    }
}

#[test]
fn x_is_the_downward_tool_displacement_of_the_full_model() {
    let r = Irb6::DEFAULT;
    let od = OneDof::new(&r);
    let z0 = r.fk(&[0.0; 5]).unwrap().position_mm[2];
    for x in [-150.0, -20.0, 30.0, 187.0, 300.0] {
        let q3 = od.x_mm_to_q_rad(x).unwrap();
        // q2 = 0, wrist pitch held absolute: q4 = −q3.
        let q = [0.0, 0.0, q3, -q3, 0.0];
        let p = r.fk(&q).unwrap();
        assert!((z0 - p.position_mm[2] - x).abs() < 1e-9, "x = {x}");
        // Motor angle equals the full model's M3, in motor radians.
        let m = r.joint_rad_to_motor_deg(&q).unwrap();
        let m_rad = od.x_mm_to_motor_rad(x).unwrap();
        assert!((m[2].to_radians() - m_rad).abs() < 1e-9);
        assert!(m[3].abs() < 1e-9, "M4 stays 0 with the wrist held");
    }
}

proptest! {
    #[test]
    fn corrected_chain_round_trips(x in -400.0..400.0f64) {
        let od = OneDof::default();
        let m = od.x_mm_to_motor_rad(x).unwrap();
        let back = od.motor_rad_to_x_mm(m).unwrap();
        prop_assert!((back - x).abs() < 1e-9);
    }

    #[test]
    fn printed_chain_does_not_round_trip(x in -100.0..300.0f64) {
        let back = printed::motor_rad_to_x_mm(printed::x_mm_to_motor_rad(x).unwrap());
        // An Err (out of the acos domain) is a failure of the printed chain too.
        if let Ok(b) = back {
            prop_assert!((b - x).abs() > 1.0, "printed chain round-tripped {x}");
        }
    }
}

#[test]
fn one_dof_errors_are_typed() {
    let od = OneDof::default();
    assert!(matches!(
        od.x_mm_to_q_rad(700.0),
        Err(KinematicsError::OutOfStroke { .. })
    ));
    assert!(matches!(
        od.motor_rad_to_q_rad(1e6),
        Err(KinematicsError::ScrewOutOfReach { .. })
    ));
    assert!(matches!(
        od.q_rad_to_motor_rad(-1.2),
        Err(KinematicsError::LinkageDeadPoint { .. })
    ));
    assert!(od.x_mm_to_motor_rad(f64::NAN).is_err());
    assert!(printed::x_mm_to_q_rad(-671.0).is_err());
    assert!(printed::motor_rad_to_q_rad(f64::INFINITY).is_err());
}
