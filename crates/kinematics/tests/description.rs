//! Validation of the robot description.

use kinematics::{
    DescriptionError, DhLengths, Irb6, JointLimits, LinkageConstants, RobotParams, ScrewLinkage,
};

#[test]
fn default_is_valid_and_equals_new_of_its_params() {
    assert_eq!(Irb6::new(RobotParams::DEFAULT).unwrap(), Irb6::DEFAULT);
    assert_eq!(Irb6::default(), Irb6::DEFAULT);
    assert_eq!(
        Irb6::DEFAULT.dh(),
        DhLengths {
            d1_mm: 700.0,
            a2_mm: 450.0,
            a3_mm: 670.0,
            d5_mm: 95.0
        }
    );
    assert!(
        Irb6::DEFAULT
            .with_linkage(LinkageConstants::thesis_printed())
            .is_ok()
    );
    assert!((Irb6::DEFAULT.reach_mm() - 1215.0).abs() < 1e-12);
}

#[test]
fn each_bad_field_is_named() {
    let mut p = RobotParams::DEFAULT;
    p.dh.a2_mm = f64::NAN;
    assert!(matches!(
        Irb6::new(p),
        Err(DescriptionError::NonFinite {
            field: "dh.a2_mm",
            ..
        })
    ));
    let mut p = RobotParams::DEFAULT;
    p.dh.a3_mm = 0.0;
    assert!(matches!(
        Irb6::new(p),
        Err(DescriptionError::NotPositive {
            field: "dh.a3_mm",
            ..
        })
    ));
    let mut p = RobotParams::DEFAULT;
    p.dh.d5_mm = -1.0;
    assert!(matches!(
        Irb6::new(p),
        Err(DescriptionError::NotPositive {
            field: "dh.d5_mm",
            ..
        })
    ));
    let mut p = RobotParams::DEFAULT;
    p.gears.k2_motor_deg_per_mm = 0.0;
    assert!(matches!(
        Irb6::new(p),
        Err(DescriptionError::NotPositive {
            field: "gears.k2_motor_deg_per_mm",
            ..
        })
    ));
    let mut p = RobotParams::DEFAULT;
    p.gears.k5b_wrist_coupling = f64::INFINITY;
    assert!(Irb6::new(p).is_err());
    let mut p = RobotParams::DEFAULT;
    p.limits = JointLimits {
        min_rad: [0.1; 5],
        max_rad: [0.0; 5],
    };
    assert!(matches!(
        Irb6::new(p),
        Err(DescriptionError::EmptyJointRange { joint: 1, .. })
    ));
    let mut p = RobotParams::DEFAULT;
    p.limits.max_rad[3] = f64::NAN;
    assert!(matches!(
        Irb6::new(p),
        Err(DescriptionError::NonFinite {
            field: "limits.max_rad[3]",
            ..
        })
    ));
    assert!(
        Irb6::DEFAULT
            .with_tool_offset_mm([0.0, f64::NAN, 0.0])
            .is_err()
    );
    let msg = {
        let mut p = RobotParams::DEFAULT;
        p.dh.a3_mm = -5.0;
        Irb6::new(p).unwrap_err().to_string()
    };
    assert!(msg.contains("dh.a3_mm") && msg.contains("-5"), "{msg}");
}

#[test]
fn screw_linkage_validation() {
    assert!(ScrewLinkage::new(79523.53, 69054.03, 66.95, 229.1).is_ok());
    assert!(matches!(
        ScrewLinkage::new(79523.53, 90000.0, 66.95, 229.1),
        Err(DescriptionError::OutOfRange {
            field: "linkage.two_ad_mm2",
            ..
        })
    ));
    assert!(matches!(
        ScrewLinkage::new(79523.53, 69054.03, 180.0, 229.1),
        Err(DescriptionError::OutOfRange {
            field: "linkage.psi0_deg",
            ..
        })
    ));
    // l0 beyond a' + d'.
    assert!(matches!(
        ScrewLinkage::new(79523.53, 69054.03, 66.95, 400.0),
        Err(DescriptionError::OutOfRange {
            field: "linkage.l0_mm",
            ..
        })
    ));
    assert!(ScrewLinkage::from_sides(-1.0, 100.0, 50.0).is_err());
    let l =
        ScrewLinkage::from_sides(243.88909364709198, 141.5684993210001, 66.95272113134627).unwrap();
    assert!((l.l0_mm() - 229.10593619546393).abs() < 1e-10);
}

#[test]
fn every_error_message_names_its_value_and_unit() {
    use kinematics::KinematicsError as K;
    let cases: [(K, &[&str]); 12] = [
        (
            K::NonFinite {
                input: "q_rad",
                index: 2,
                value: f64::NAN,
            },
            &["q_rad[2]", "NaN"],
        ),
        (
            K::ScrewOutOfReach {
                joint: 2,
                length_mm: 500.0,
                min_mm: 100.0,
                max_mm: 380.0,
            },
            &["joint 2", "500", "mm"],
        ),
        (
            K::LinkageDeadPoint {
                joint: 3,
                psi_deg: -14.5,
            },
            &["joint 3", "-14.5", "deg"],
        ),
        (
            K::JointLimit {
                joint: 1,
                value_rad: 3.0,
                min_rad: -2.9,
                max_rad: 2.9,
            },
            &["joint 1", "3.0", "rad"],
        ),
        (
            K::OutOfWorkspace {
                wrist_distance_mm: 1500.0,
                min_mm: 220.0,
                max_mm: 1120.0,
            },
            &["1500", "mm"],
        ),
        (
            K::OrientationNotAchievable {
                out_of_plane: 0.5,
                tolerance: 1e-6,
            },
            &["5.000e-1", "plane"],
        ),
        (K::OnBaseAxis { radius_mm: 0.0 }, &["base axis", "mm"]),
        (K::NotARotation { deviation: 1.0 }, &["orthonormal"]),
        (
            K::ZeroPivot {
                index: 3,
                value: 0.0,
            },
            &["u[3][3]"],
        ),
        (
            K::OutOfStroke {
                x_mm: 700.0,
                max_abs_mm: 670.0,
            },
            &["700", "mm"],
        ),
        (K::NoSolutionWithinLimits, &["joint ranges"]),
        (K::NumericalFailure, &["overflow"]),
    ];
    for (e, needles) in cases {
        let msg = e.to_string();
        for n in needles {
            assert!(msg.contains(n), "`{msg}` lacks `{n}`");
        }
        let _: &dyn core::error::Error = &e;
    }
    let d = DescriptionError::OutOfRange {
        field: "linkage.psi0_deg",
        value: 190.0,
        min: 0.0,
        max: 180.0,
    };
    assert!(d.to_string().contains("linkage.psi0_deg") && d.to_string().contains("190"));
}
