//! Forward kinematics (2.28)–(2.32), analytic IK (2.33)–(2.57), reachability and the errata
//! of those equations.
#![allow(clippy::needless_range_loop)] // index loops read like the equations

mod common;
use common::*;
use kinematics::nalgebra::{Matrix3, Vector3};
use kinematics::{
    Branch, Elbow, Frame, Irb6, KinematicsError, Pose, Shoulder, rotation_to_rpy, rpy_to_rotation,
};
use proptest::prelude::*;
use std::f64::consts::{FRAC_PI_2, PI};

#[test]
fn home_pose_is_fig_2_9() {
    let r = Irb6::DEFAULT;
    let p = r.fk(&[0.0; 5]).unwrap();
    assert_eq!(p.position_mm, [765.0, 0.0, 1150.0]); // exact: a3 + d5 forward, d1 + a2 up
    // Gimbal lock convention: ψz = 0, ψy = −90°, ψx = 180°.
    assert_eq!(p.rpy_rad[0], 0.0);
    assert!((p.rpy_rad[1] + FRAC_PI_2).abs() < 1e-15);
    assert!((p.rpy_rad[2] - PI).abs() < 1e-15);
    let f = r.fk_frame(&[0.0; 5]).unwrap();
    // approach a = +x (tool horizontal forward), n = +z, o = −y.
    let expect = Matrix3::new(0.0, 0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0, 0.0);
    assert!(max_abs_diff3(&f.rotation, &expect) < 1e-15);
    assert!(max_abs_diff3(&rpy_to_rotation(&p.rpy_rad), &expect) < 1e-15);
}

#[test]
fn tool_offset_moves_the_tool_point_in_the_flange_frame() {
    let r = Irb6::DEFAULT
        .with_tool_offset_mm([0.0, 0.0, 100.0])
        .unwrap();
    let p = r.fk(&[0.0; 5]).unwrap();
    assert!((p.position_mm[0] - 865.0).abs() < 1e-12);
    let r = Irb6::DEFAULT.with_tool_offset_mm([10.0, 0.0, 0.0]).unwrap();
    let p = r.fk(&[0.0; 5]).unwrap();
    assert!((p.position_mm[2] - 1160.0).abs() < 1e-12); // n = +z at home
}

proptest! {
    #[test]
    fn closed_form_t5_equals_the_dh_product(q in q_any()) {
        // (2.28) vs A1…A5 of (2.21)–(2.26) with the corrections (2.20); also pins the
        // correct A5 (the printed one has a duplicated row).
        let r = Irb6::DEFAULT;
        let t = r.fk_matrix(&q).unwrap();
        let d = t5_by_dh_product(&r, &q);
        prop_assert!((t - d).abs().max() < 1e-9, "{t} vs {d}");
    }

    #[test]
    fn rpy_round_trips(rpy in (-3.1..3.1f64, -1.55..1.55f64, -3.1..3.1f64)) {
        let rpy = [rpy.0, rpy.1, rpy.2];
        let r = rpy_to_rotation(&rpy);
        let back = rotation_to_rpy(&r);
        for i in 0..3 {
            prop_assert!(ang_diff(back[i], rpy[i]).abs() < 1e-9);
        }
        // Orthonormal, det +1.
        prop_assert!((r.transpose() * r - Matrix3::identity()).abs().max() < 1e-14);
        prop_assert!((r.determinant() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn rotation_rpy_rotation_round_trips_at_gimbal_lock(psi_z in -3.1..3.1f64, psi_x in -3.1..3.1f64,
            sign in prop::bool::ANY, eps in 0.0..1e-13f64) {
        let pitch = if sign { FRAC_PI_2 - eps } else { -FRAC_PI_2 + eps };
        let r = rpy_to_rotation(&[psi_z, pitch, psi_x]);
        let rpy = rotation_to_rpy(&r);
        prop_assert_eq!(rpy[0], 0.0); // convention: ψz = 0
        prop_assert!(max_abs_diff3(&rpy_to_rotation(&rpy), &r) < 1e-9);
    }

    #[test]
    fn ik_of_fk_recovers_q_on_its_branch(q in q_in_limits()) {
        let r = Irb6::DEFAULT;
        // The placeholder box reaches (barely) the shoulder singularity, wrist over the base axis.
        prop_assume!((450.0 * q[1].sin() + 670.0 * (q[1] + q[2]).cos()).abs() > 1e-3);
        let pose = r.fk(&q).unwrap();
        let sols = r.ik(&pose).unwrap();
        prop_assert_eq!(sols.len(), 4);
        let s = sols.branch(r.branch_of(&q)).unwrap();
        prop_assert!(max_ang_diff(&s.q_rad, &q) <= 1e-9, "{:?} vs {:?}", s.q_rad, q);
        prop_assert_eq!(s.within_limits, r.within_limits(&q));
        // ik_nearest picks it.
        if r.within_limits(&q) {
            let n = r.ik_nearest(&pose, &q).unwrap();
            prop_assert!(max_ang_diff(&n.q_rad, &q) <= 1e-9);
        }
    }

    #[test]
    fn ik_of_fk_recovers_q_anywhere_away_from_singularities(q in q_any()) {
        // Outside the ranges too, with a tool offset: every branch label is consistent.
        let r = Irb6::DEFAULT.with_tool_offset_mm([12.0, -7.0, 60.0]).unwrap();
        let c3 = (q[2] + FRAC_PI_2).sin().abs();
        let wrist_r = 450.0 * q[1].sin() + 670.0 * (q[1] + q[2]).cos();
        prop_assume!(c3 > 1e-3 && wrist_r.abs() > 1.0);
        let pose = r.fk(&q).unwrap();
        let sols = r.ik(&pose).unwrap();
        let s = sols.branch(r.branch_of(&q)).unwrap();
        prop_assert!(max_ang_diff(&s.q_rad, &q) <= 1e-9, "{:?} vs {:?}", s.q_rad, q);
    }

    #[test]
    fn fk_of_every_ik_branch_recovers_the_pose(q in q_any()) {
        let r = Irb6::DEFAULT;
        let c3 = (q[2] + FRAC_PI_2).sin().abs();
        prop_assume!(c3 > 1e-4);
        let f = r.fk_frame(&q).unwrap();
        let sols = r.ik_frame(&f).unwrap();
        for s in &sols {
            let g = r.fk_frame(&s.q_rad).unwrap();
            prop_assert!((g.position_mm - f.position_mm).abs().max() <= 1e-9);
            prop_assert!(max_abs_diff3(&g.rotation, &f.rotation) <= 1e-9);
            prop_assert_eq!(r.branch_of(&s.q_rad), s.branch);
        }
    }
}

#[test]
fn ik_branches_are_distinct_and_labelled() {
    let r = Irb6::DEFAULT;
    let q = [0.3, 0.2, 0.3, -0.2, 0.1];
    let sols = r.ik(&r.fk(&q).unwrap()).unwrap();
    let labels: Vec<Branch> = sols.iter().map(|s| s.branch).collect();
    assert_eq!(labels, Branch::ALL.to_vec());
    assert_eq!(r.branch_of(&q), Branch::HOME);
    assert_eq!(
        r.branch_of(&[0.0; 5]),
        Branch {
            shoulder: Shoulder::Front,
            elbow: Elbow::Up
        }
    );
    // Only the home-side branch lies in the placeholder ranges here.
    assert_eq!(sols.iter().filter(|s| s.within_limits).count(), 1);
    let b = r.ik_branch(&r.fk(&q).unwrap(), Branch::HOME).unwrap();
    assert!(max_ang_diff(&b, &q) < 1e-12);
    let e = r
        .ik_branch(
            &r.fk(&q).unwrap(),
            Branch {
                shoulder: Shoulder::Back,
                elbow: Elbow::Up,
            },
        )
        .unwrap_err();
    assert!(matches!(e, KinematicsError::JointLimit { .. }), "{e}");
}

#[test]
fn ik_nearest_prefers_the_closest_branch_within_limits() {
    // Wide limits so that both elbows are admissible; the reference decides.
    let mut p = Irb6::DEFAULT.params();
    p.limits.min_rad = [-PI; 5];
    p.limits.max_rad = [PI; 5];
    p.linkage = kinematics::LinkageConstants::recomputed();
    let r = Irb6::new(p).unwrap();
    let q = [0.3, 0.2, -0.5, 0.4, 0.1];
    let pose = r.fk(&q).unwrap();
    let all = r.ik(&pose).unwrap();
    for s in all.iter() {
        if !s.within_limits {
            continue;
        }
        let n = r.ik_nearest(&pose, &s.q_rad).unwrap();
        assert_eq!(n.branch, s.branch);
    }
}

#[test]
fn unreachable_position_is_out_of_workspace() {
    let r = Irb6::DEFAULT;
    let pose = Pose {
        position_mm: [2000.0, 0.0, 1000.0],
        rpy_rad: [0.0, -FRAC_PI_2, PI],
    };
    let e = r.ik(&pose).unwrap_err();
    match e {
        KinematicsError::OutOfWorkspace {
            wrist_distance_mm,
            min_mm,
            max_mm,
        } => {
            assert!(wrist_distance_mm > max_mm);
            assert_eq!((min_mm, max_mm), (220.0, 1120.0));
        }
        other => panic!("{other}"),
    }
    // Too close to the shoulder (|a2 − a3| = 220 mm).
    let pose = Pose {
        position_mm: [95.0 + 100.0, 0.0, 700.0],
        rpy_rad: [0.0, -FRAC_PI_2, PI],
    };
    assert!(matches!(
        r.ik(&pose),
        Err(KinematicsError::OutOfWorkspace { .. })
    ));
}

#[test]
fn orientation_outside_the_arm_plane_is_not_achievable() {
    let r = Irb6::DEFAULT;
    // Position straight ahead (arm plane = xz), approach vector pointing along +y.
    let rot = Matrix3::from_columns(&[
        Vector3::new(0.0, 0.0, 1.0),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.0, 1.0, 0.0),
    ]);
    let f = Frame {
        rotation: rot,
        position_mm: Vector3::new(700.0, 0.0, 900.0),
    };
    let e = r.ik_frame(&f).unwrap_err();
    assert!(
        matches!(e, KinematicsError::OrientationNotAchievable { .. }),
        "{e}"
    );
    // A tiny tilt out of the plane beyond the tolerance is refused; within it is accepted.
    let home = r.fk_frame(&[0.0; 5]).unwrap();
    for (tilt, ok) in [(1e-3, false), (1e-8, true)] {
        let rz = kinematics::nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), tilt);
        let f = Frame {
            rotation: rz.matrix() * home.rotation,
            position_mm: home.position_mm,
        };
        assert_eq!(r.ik_frame(&f).is_ok(), ok, "tilt {tilt}");
    }
}

#[test]
fn tool_point_on_base_axis_with_vertical_approach_is_refused() {
    let r = Irb6::DEFAULT;
    // Vertical approach (a = −z) above the base axis.
    let rot = Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0);
    let f = Frame {
        rotation: rot,
        position_mm: Vector3::new(0.0, 0.0, 1200.0),
    };
    let e = r.ik_frame(&f).unwrap_err();
    assert!(matches!(e, KinematicsError::OnBaseAxis { .. }), "{e}");
    // Same point with a horizontal approach: q1 follows from the wrist, solvable.
    let rot = Matrix3::new(0.0, 0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0, 0.0);
    let f = Frame {
        rotation: rot,
        position_mm: Vector3::new(0.0, 0.0, 1200.0),
    };
    if let Ok(s) = r.ik_frame(&f) {
        for s in &s {
            let g = r.fk_frame(&s.q_rad).unwrap();
            assert!((g.position_mm - f.position_mm).abs().max() < 1e-9);
        }
    } else {
        panic!("horizontal approach at the base axis must be solvable or out of workspace");
    }
    // Slightly off the axis with vertical approach: solvable.
    let rot = Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0);
    let f = Frame {
        rotation: rot,
        position_mm: Vector3::new(1e-3, 0.0, 900.0),
    };
    assert!(r.ik_frame(&f).is_ok());
}

#[test]
fn bad_ik_inputs_are_typed_errors() {
    let r = Irb6::DEFAULT;
    let bad = Pose {
        position_mm: [f64::NAN, 0.0, 0.0],
        rpy_rad: [0.0; 3],
    };
    assert!(matches!(r.ik(&bad), Err(KinematicsError::NonFinite { .. })));
    let f = Frame {
        rotation: Matrix3::identity() * 2.0,
        position_mm: Vector3::new(700.0, 0.0, 900.0),
    };
    assert!(matches!(
        r.ik_frame(&f),
        Err(KinematicsError::NotARotation { .. })
    ));
    assert!(matches!(
        r.fk(&[0.0, f64::INFINITY, 0.0, 0.0, 0.0]),
        Err(KinematicsError::NonFinite { index: 1, .. })
    ));
    let home = r.fk(&[0.0; 5]).unwrap();
    assert!(r.ik_nearest(&home, &[f64::NAN; 5]).is_err());
}

#[test]
fn isometry_and_homogeneous_forms_agree() {
    let r = Irb6::DEFAULT;
    let q = [0.4, -0.2, 0.3, 0.5, -1.0];
    let f = r.fk_frame(&q).unwrap();
    let iso = f.to_isometry();
    let back = Frame::from_isometry(&iso);
    assert!(max_abs_diff3(&back.rotation, &f.rotation) < 1e-12);
    assert!(
        (iso.to_homogeneous() - r.fk_matrix(&q).unwrap())
            .abs()
            .max()
            < 1e-9
    );
}

// ---- errata of the IK derivation: the printed versions fail the round trip ----

#[test]
fn erratum_2_35_r32_with_ax_gives_the_wrong_q5() {
    let r = Irb6::DEFAULT;
    let q = [0.5, 0.2, 0.1, -0.3, 0.7];
    let f = r.fk_frame(&q).unwrap();
    let (n, o, a) = (
        f.rotation.column(0),
        f.rotation.column(1),
        f.rotation.column(2),
    );
    let (s1, c1) = q[0].sin_cos();
    // (2.40)/(2.42) use r31 and r32 = oy c1 − ox s1.
    let good = -(n.y * c1 - n.x * s1).atan2(-(o.y * c1 - o.x * s1));
    let printed_r32 = o.y * c1 - a.x * s1;
    let wrong = -(n.y * c1 - n.x * s1).atan2(-printed_r32);
    assert!((good - q[4]).abs() < 1e-12);
    assert!(
        (wrong - q[4]).abs() > 1e-2,
        "printed r32 gives q5 = {wrong}"
    );
}

#[test]
fn erratum_2_36_d23_is_cos_q234_and_d24_has_the_d5_term() {
    let r = Irb6::DEFAULT;
    let q = [0.5, 0.2, 0.1, -0.9, 0.7]; // θ234 away from ±90° so that d5 cos θ234 ≠ 0
    let t = t5_by_dh_product(&r, &q);
    let a1 = dh(q[0], 700.0, 0.0, -FRAC_PI_2);
    let rhs = a1.try_inverse().unwrap() * t; // = A2 A3 A4 A5 (2.33)
    let th2 = q[1] - FRAC_PI_2;
    let th23 = q[1] + q[2];
    let th234 = q[1] + q[2] + q[3] - FRAC_PI_2;
    assert!((rhs[(1, 2)] - th234.cos()).abs() < 1e-12); // true d23
    let d24 = 450.0 * th2.sin() + 670.0 * th23.sin() + 95.0 * th234.cos();
    assert!((rhs[(1, 3)] - d24).abs() < 1e-9); // true d24
    let printed_d23 = th234.cos() + 450.0 * th2.sin() + 670.0 * th23.sin();
    assert!((rhs[(1, 2)] - printed_d23).abs() > 1.0);
    assert!(
        (rhs[(1, 3)] - printed_d23).abs() > 10.0,
        "printed form lacks the d5 term"
    );
    // r34 (missing in the print) = py c1 − px s1 = d34 = 0.
    assert!(rhs[(2, 3)].abs() < 1e-9);
}

#[test]
fn erratum_2_48_and_2_53_printed_versions_fail_the_round_trip() {
    let (a2, a3) = (450.0f64, 670.0f64);
    let (th2, th3) = (-1.2f64, 1.7f64); // DH angles
    let b1 = a2 * th2.cos() + a3 * (th2 + th3).cos();
    let b2 = a2 * th2.sin() + a3 * (th2 + th3).sin();
    let bsq = b1 * b1 + b2 * b2;
    // Corrected (2.48): b² = a2² + a3² + 2 a2 a3 cos θ3 → (2.51) recovers θ3.
    let good = ((bsq - a2 * a2 - a3 * a3) / (2.0 * a2 * a3)).acos();
    assert!((good - th3).abs() < 1e-12);
    // Printed (2.48) sign: cos θ3 = −(…)/(2 a2 a3) gives π − θ3.
    let wrong = (-(bsq - a2 * a2 - a3 * a3) / (2.0 * a2 * a3)).acos();
    assert!((wrong - th3).abs() > 0.1);
    // Printed (2.53) b2 = (a2 sin θ3) cos θ2 + (a2 + a3 cos θ3) sin θ2 is not b2.
    let b2_printed = a2 * th3.sin() * th2.cos() + (a2 + a3 * th3.cos()) * th2.sin();
    let b2_fixed = a3 * th3.sin() * th2.cos() + (a2 + a3 * th3.cos()) * th2.sin();
    assert!((b2_fixed - b2).abs() < 1e-9);
    assert!((b2_printed - b2).abs() > 1.0);
}

#[test]
fn ik_of_the_home_pose_at_gimbal_lock_returns_zero() {
    // The home pose is exactly at the RPY singularity; IK from its printed-convention RPY
    // must still give q = 0 on the home branch.
    let r = Irb6::DEFAULT;
    let home = r.fk(&[0.0; 5]).unwrap();
    let s = r.ik_nearest(&home, &[0.0; 5]).unwrap();
    assert_eq!(s.branch, Branch::HOME);
    assert!(max_ang_diff(&s.q_rad, &[0.0; 5]) < 1e-12, "{:?}", s.q_rad);
    // And from a user-typed pose: (765, 0, 1150) mm, RPY (0°, −90°, 180°).
    let typed = Pose {
        position_mm: [765.0, 0.0, 1150.0],
        rpy_rad: [0.0, -FRAC_PI_2, PI],
    };
    let s = r.ik_nearest(&typed, &[0.1; 5]).unwrap();
    assert!(max_ang_diff(&s.q_rad, &[0.0; 5]) < 1e-9, "{:?}", s.q_rad);
}

#[test]
fn fk_and_jacobian_in_one_pass_equal_the_separate_calls() {
    for r in [
        Irb6::DEFAULT,
        Irb6::DEFAULT.with_tool_offset_mm([3.0, 4.0, 5.0]).unwrap(),
    ] {
        let q = [0.4, -0.2, 0.3, 0.5, -1.0];
        let (f, j) = r.fk_and_jacobian(&q).unwrap();
        assert_eq!(f, r.fk_frame(&q).unwrap());
        assert!((j - r.jacobian(&q).unwrap()).abs().max() < 1e-12);
    }
}
