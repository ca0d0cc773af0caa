//! The geometric Jacobian (2.63)–(2.67), the LU velocity step (2.69)–(2.71), the singularity
//! measure and its closed form, the damped fallback and the weighting erratum of (2.69).
#![allow(clippy::needless_range_loop)] // index loops read like the equations

mod common;
use common::*;
use kinematics::nalgebra::{Matrix3, Matrix5, Matrix6x5, SVector, Vector3};
use kinematics::{Irb6, KinematicsError, Lu5, Solver, VelocityConfig};
use proptest::prelude::*;
use std::f64::consts::FRAC_PI_2;

type V5 = SVector<f64, 5>;
type V6 = SVector<f64, 6>;

/// Central finite differences of FK: linear rows from the position, angular rows from
/// `vee(dR/dq · Rᵀ)`.
fn fd_jacobian(r: &Irb6, q: &[f64; 5]) -> Matrix6x5<f64> {
    let h = 1e-6;
    let mut j = Matrix6x5::zeros();
    let f0 = r.fk_frame(q).unwrap();
    for i in 0..5 {
        let mut qp = *q;
        let mut qm = *q;
        qp[i] += h;
        qm[i] -= h;
        let fp = r.fk_frame(&qp).unwrap();
        let fm = r.fk_frame(&qm).unwrap();
        let dp = (fp.position_mm - fm.position_mm) / (2.0 * h);
        let w: Matrix3<f64> = (fp.rotation - fm.rotation) / (2.0 * h) * f0.rotation.transpose();
        let omega = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
        for k in 0..3 {
            j[(k, i)] = dp[k];
            j[(k + 3, i)] = omega[k];
        }
    }
    j
}

fn weighted(j: &Matrix6x5<f64>, l: f64) -> Matrix6x5<f64> {
    let mut w = *j;
    for r in 3..6 {
        for c in 0..5 {
            w[(r, c)] *= l;
        }
    }
    w
}

fn wdu(du: &[f64; 6], l: f64) -> V6 {
    V6::from_fn(|i, _| if i < 3 { du[i] } else { l * du[i] })
}

proptest! {
    #[test]
    fn jacobian_equals_finite_differences_of_fk(q in q_any()) {
        for r in [Irb6::DEFAULT, Irb6::DEFAULT.with_tool_offset_mm([15.0, -25.0, 80.0]).unwrap()] {
            let j = r.jacobian(&q).unwrap();
            let fd = fd_jacobian(&r, &q);
            for row in 0..6 {
                let tol = if row < 3 { 1e-4 } else { 1e-7 };
                for c in 0..5 {
                    prop_assert!((j[(row, c)] - fd[(row, c)]).abs() < tol,
                        "J[{row}][{c}] = {} vs fd {}", j[(row, c)], fd[(row, c)]);
                }
            }
        }
    }

    #[test]
    fn j_dq_equals_du_for_du_in_the_range_of_j(q in q_in_limits(),
            dq0 in proptest::array::uniform5(-0.5..0.5f64)) {
        prop_assume!(q_linkage_ok(&q));
        let r = Irb6::DEFAULT;
        let j = r.jacobian(&q).unwrap();
        let du_v = j * V5::from(dq0);
        let du: [f64; 6] = std::array::from_fn(|i| du_v[i]);
        for cfg in [VelocityConfig::DEFAULT, VelocityConfig::THESIS_UNWEIGHTED] {
            let step = r.resolve_velocity(&q, &du, &cfg).unwrap();
            prop_assert_eq!(step.solver, Solver::Lu);
            for i in 0..5 {
                prop_assert!((step.dq_rad_s[i] - dq0[i]).abs() < 1e-9,
                    "dq{} = {} vs {}", i + 1, step.dq_rad_s[i], dq0[i]);
            }
            let back = j * V5::from(step.dq_rad_s);
            prop_assert!((back - du_v).abs().max() < 1e-8);
            // Motor rates are those of the joint rates.
            let m = r.motor_rates_deg_s(&q, &step.dq_rad_s).unwrap();
            prop_assert_eq!(m, step.motor_rates_deg_s);
        }
    }

    #[test]
    fn lu_step_equals_nalgebra_lu_cholesky_and_svd(q in q_in_limits(),
            du in proptest::array::uniform6(-100.0..100.0f64)) {
        prop_assume!(q_linkage_ok(&q));
        let r = Irb6::DEFAULT;
        for cfg in [VelocityConfig::DEFAULT, VelocityConfig::THESIS_UNWEIGHTED] {
            let l = cfg.rotation_length_mm();
            let step = r.resolve_velocity(&q, &du, &cfg).unwrap();
            prop_assert_eq!(step.solver, Solver::Lu);
            let jw = weighted(&r.jacobian(&q).unwrap(), l);
            let a: Matrix5<f64> = jw.transpose() * jw;
            let b: V5 = jw.transpose() * wdu(&du, l);
            let x_lu = a.lu().solve(&b).unwrap();
            let x_ch = a.cholesky().unwrap().solve(&b);
            let x_svd = jw.svd(true, true).pseudo_inverse(1e-12).unwrap() * wdu(&du, l);
            let svd_ok = l != 1.0; // see nalgebra_svd_misses_the_unweighted_least_squares_answer
            let ours = V5::from(step.dq_rad_s);
            let scale = 1.0 + x_lu.norm();
            // The unweighted problem is ill-conditioned (≈1e6): allow for it.
            let tol = if l == 1.0 { 1e-7 } else { 1e-10 };
            prop_assert!((ours - x_lu).norm() <= tol * scale, "LU {ours} vs {x_lu}");
            prop_assert!((ours - x_ch).norm() <= tol * scale, "Cholesky {x_ch}");
            if svd_ok {
                prop_assert!((ours - x_svd).norm() <= tol * scale, "SVD {x_svd}");
            }
            // det from the pivots equals nalgebra's determinant and the closed form.
            let det_ref = a.determinant();
            prop_assert!((step.det_jtj - det_ref).abs() <= 1e-8 * det_ref.abs());
            let closed = r.jtj_determinant_closed_form(&q, l).unwrap();
            prop_assert!((step.det_jtj - closed).abs() <= 1e-8 * closed.abs(),
                "det {} vs closed form {}", step.det_jtj, closed);
        }
    }

    #[test]
    fn det_closed_form_holds_with_a_tool_offset_along_the_approach_axis(q in q_any()) {
        let r = Irb6::DEFAULT.with_tool_offset_mm([0.0, 0.0, 120.0]).unwrap();
        let l = 300.0;
        let jw = weighted(&r.jacobian(&q).unwrap(), l);
        let a: Matrix5<f64> = jw.transpose() * jw;
        let rows: [[f64; 5]; 5] = std::array::from_fn(|i| std::array::from_fn(|k| a[(i, k)]));
        let closed = r.jtj_determinant_closed_form(&q, l).unwrap();
        let det = a.determinant();
        prop_assert!((det - closed).abs() <= 1e-7 * (closed.abs() + 1e-6 * (2.0 * 1335.0f64 * l).powi(5)));
        if let Ok(lu) = Lu5::decompose(rows) {
            prop_assert!((lu.determinant() - det).abs() <= 1e-7 * (det.abs() + 1e20));
        }
    }

    #[test]
    fn lu_inverse_equals_nalgebra_inverse(q in q_in_limits()) {
        let r = Irb6::DEFAULT;
        let jw = weighted(&r.jacobian(&q).unwrap(), 500.0);
        let a: Matrix5<f64> = jw.transpose() * jw;
        let rows: [[f64; 5]; 5] = std::array::from_fn(|i| std::array::from_fn(|k| a[(i, k)]));
        let inv = Lu5::decompose(rows).unwrap().inverse();
        let reference = a.try_inverse().unwrap();
        let scale = reference.abs().max();
        for i in 0..5 {
            for k in 0..5 {
                prop_assert!((inv[i][k] - reference[(i, k)]).abs() <= 1e-9 * scale);
            }
        }
    }
}

#[test]
fn erratum_2_67_printed_j24_fails_finite_differences() {
    let r = Irb6::DEFAULT;
    let q = [0.6, 0.2, 0.1, -0.5, 0.3];
    let fd = fd_jacobian(&r, &q);
    let j = r.jacobian(&q).unwrap();
    let (s1, _) = q[0].sin_cos();
    let th23 = q[1] + q[2];
    let th234 = q[1] + q[2] + q[3] - FRAC_PI_2;
    let corrected = -95.0 * s1 * th234.cos();
    let printed = -95.0 * th234.cos() + 670.0 * th23.sin();
    assert!((j[(1, 3)] - corrected).abs() < 1e-12);
    assert!((fd[(1, 3)] - corrected).abs() < 1e-4);
    assert!(
        (fd[(1, 3)] - printed).abs() > 10.0,
        "printed j24 = {printed}, fd = {}",
        fd[(1, 3)]
    );
    // Rows 4–6 are the joint axes in base coordinates (geometric Jacobian, not RPY rates).
    assert!((j[(5, 0)] - 1.0).abs() < 1e-15);
    assert!((j[(3, 1)] + s1).abs() < 1e-15);
}

#[test]
fn erratum_2_69_unweighted_solution_depends_on_the_length_unit() {
    // A du outside the range of the 5-DOF J: the least-squares answer of the unweighted (2.69)
    // changes when positions are expressed in m instead of mm; the weighted one with the same
    // physical L does not. Unweighted JᵀJ is also badly conditioned.
    let r = Irb6::DEFAULT;
    let q = [0.2, 0.1, 0.3, -0.4, 0.2];
    let du = [10.0, -5.0, 3.0, 0.02, -0.01, 0.03];
    let j = r.jacobian(&q).unwrap();
    let solve = |jj: &Matrix6x5<f64>, d: V6| -> V5 {
        let a: Matrix5<f64> = jj.transpose() * jj;
        a.lu().solve(&(jj.transpose() * d)).unwrap()
    };
    let mut j_m = j;
    for c in 0..5 {
        for k in 0..3 {
            j_m[(k, c)] *= 1e-3;
        }
    }
    let du_mm = V6::from_column_slice(&du);
    let du_m = V6::from_fn(|i, _| if i < 3 { du[i] * 1e-3 } else { du[i] });
    let x_mm = solve(&j, du_mm);
    let x_m = solve(&j_m, du_m);
    assert!(
        (x_mm - x_m).norm() > 1e-3 * x_mm.norm(),
        "unweighted LS must depend on units"
    );
    // Weighted: L = 500 mm = 0.5 m gives the same physical answer in either unit.
    let w_mm = solve(&weighted(&j, 500.0), wdu(&du, 500.0));
    let w_m = solve(
        &weighted(&j_m, 0.5),
        V6::from_fn(|i, _| if i < 3 { du_m[i] } else { 0.5 * du[i] }),
    );
    assert!((w_mm - w_m).norm() < 1e-9 * w_mm.norm());
    // And our step is that weighted answer.
    let step = r
        .resolve_velocity(&q, &du, &VelocityConfig::DEFAULT)
        .unwrap();
    assert!((V5::from(step.dq_rad_s) - w_mm).norm() < 1e-9 * w_mm.norm());
    // Conditioning: unweighted ≈ 1e6 or worse, weighted far better.
    let cond = |m: &Matrix6x5<f64>| {
        let s = (m.transpose() * m).symmetric_eigenvalues();
        s.max() / s.min()
    };
    assert!(cond(&j) > 1e5, "unweighted cond {}", cond(&j));
    assert!(
        cond(&weighted(&j, 500.0)) < 1e3,
        "weighted cond {}",
        cond(&weighted(&j, 500.0))
    );
}

#[test]
fn elbow_singularities_are_detected_and_damped_without_nan() {
    let r = Irb6::DEFAULT;
    let cfg = VelocityConfig::DEFAULT;
    for q3 in [-FRAC_PI_2, FRAC_PI_2] {
        // Thesis q3 = ∓90°: stretched / folded elbow.
        let q = [0.1, 0.2, q3, 0.3, 0.0];
        let du = [5.0, 1.0, -3.0, 0.0, 0.0, 0.0];
        let step = r.resolve_joint_velocity(&q, &du, &cfg).unwrap();
        assert!(step.manipulability < 1e-6, "mu = {}", step.manipulability);
        assert!(
            matches!(step.solver, Solver::DampedLeastSquares { damping_mm } if damping_mm > 0.0)
        );
        assert!(step.dq_rad_s.iter().all(|x| x.is_finite()));
        assert!(
            step.dq_rad_s.iter().all(|x| x.abs() < 1.0),
            "bounded: {:?}",
            step.dq_rad_s
        );
        let closed = r.jtj_determinant_closed_form(&q, 500.0).unwrap();
        assert!(closed < 1e-20 * r.jtj_determinant_closed_form(&[0.0; 5], 500.0).unwrap());
    }
}

#[test]
fn tool_on_base_axis_with_vertical_approach_is_singular() {
    let r = Irb6::DEFAULT;
    // θ234 = 0 (vertical approach) and a2 cos θ2 + a3 cos θ23 = 0 (wrist and tool on the axis).
    let q2 = 20f64.to_radians();
    let th2 = q2 - FRAC_PI_2;
    let th23 = (-(450.0 * th2.cos()) / 670.0).acos();
    let q3 = th23 - q2;
    let q4 = FRAC_PI_2 - q2 - q3;
    let q = [0.3, q2, q3, q4, 0.2];
    let p = r.fk(&q).unwrap();
    assert!(p.position_mm[0].hypot(p.position_mm[1]) < 1e-9);
    let step = r
        .resolve_joint_velocity(
            &q,
            &[1.0, 2.0, 3.0, 0.0, 0.0, 0.1],
            &VelocityConfig::DEFAULT,
        )
        .unwrap();
    assert!(step.manipulability < 1e-9, "mu = {}", step.manipulability);
    assert!(matches!(step.solver, Solver::DampedLeastSquares { .. }));
    assert!(step.dq_rad_s.iter().all(|x| x.is_finite()));
    // IK refuses that pose as on the base axis.
    assert!(matches!(r.ik(&p), Err(KinematicsError::OnBaseAxis { .. })));
}

#[test]
fn regular_configurations_near_singularities_are_not_mistaken() {
    let r = Irb6::DEFAULT;
    let cfg = VelocityConfig::DEFAULT;
    for q in [
        [0.0, 0.0, -FRAC_PI_2 + 5f64.to_radians(), 0.0, 0.0],
        [0.1, 0.2, FRAC_PI_2 - 3f64.to_radians(), 0.3, 0.0],
        [0.0; 5],
        [0.5, -0.3, 0.6, -0.2, 1.0],
    ] {
        let step = r
            .resolve_joint_velocity(&q, &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0], &cfg)
            .unwrap();
        assert_eq!(
            step.solver,
            Solver::Lu,
            "q = {q:?}, mu = {}",
            step.manipulability
        );
        assert!(step.manipulability > cfg.manipulability_threshold());
    }
    // Home: μ = sqrt((765² + L²) / (1215² + L²)).
    let mu = r.manipulability(&[0.0; 5], &cfg).unwrap();
    let expect = ((765f64.powi(2) + 500f64.powi(2)) / (1215f64.powi(2) + 500f64.powi(2))).sqrt();
    assert!((mu - expect).abs() < 1e-12, "{mu} vs {expect}");
}

#[test]
fn damping_is_continuous_at_the_threshold() {
    // Walk q3 towards −90° and check that dq changes smoothly when the solver switches.
    let r = Irb6::DEFAULT;
    let cfg = VelocityConfig::DEFAULT;
    let du = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
    let mut prev: Option<(Solver, [f64; 5])> = None;
    let mut switched = false;
    let mut k = 0;
    while k < 4000 {
        let q3 = -FRAC_PI_2 + 0.01 - k as f64 * 2.5e-6;
        let s = r
            .resolve_joint_velocity(&[0.0, 0.3, q3, 0.0, 0.0], &du, &cfg)
            .unwrap();
        if let Some((ps, pdq)) = prev {
            if ps == Solver::Lu && s.solver != Solver::Lu {
                switched = true;
                let jump = (0..5)
                    .map(|i| (s.dq_rad_s[i] - pdq[i]).abs())
                    .fold(0.0, f64::max);
                let size = pdq.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                assert!(jump < 1e-2 * size, "jump {jump} at q3 = {q3}");
            }
        }
        prev = Some((s.solver, s.dq_rad_s));
        k += 1;
    }
    assert!(switched, "the walk must cross the threshold");
}

#[test]
fn velocity_inputs_are_validated() {
    let r = Irb6::DEFAULT;
    let cfg = VelocityConfig::DEFAULT;
    assert!(matches!(
        r.resolve_velocity(&[0.0; 5], &[f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0], &cfg),
        Err(KinematicsError::NonFinite {
            input: "du",
            index: 0,
            ..
        })
    ));
    assert!(
        r.resolve_velocity(&[f64::INFINITY; 5], &[0.0; 6], &cfg)
            .is_err()
    );
    // Huge but finite: either a finite answer or a typed error, never NaN.
    match r.resolve_velocity(&[0.0; 5], &[1e300, 1e300, 0.0, 0.0, 0.0, 0.0], &cfg) {
        Ok(s) => assert!(s.dq_rad_s.iter().all(|x| x.is_finite())),
        Err(e) => assert_eq!(e, KinematicsError::NumericalFailure),
    }
    assert!(VelocityConfig::new(0.0, 1e-3, 50.0).is_err());
    assert!(VelocityConfig::new(500.0, 1.5, 50.0).is_err());
    assert!(VelocityConfig::new(500.0, 1e-3, f64::NAN).is_err());
    assert_eq!(
        VelocityConfig::new(500.0, 1e-3, 50.0).unwrap(),
        VelocityConfig::DEFAULT
    );
    assert!(matches!(
        Lu5::decompose([[0.0; 5]; 5]),
        Err(KinematicsError::ZeroPivot { index: 0, .. })
    ));
}

#[test]
fn nalgebra_svd_misses_the_unweighted_least_squares_answer_numpy_agrees_with_lu() {
    // Found while testing: on the badly scaled unweighted (2.69) problem nalgebra 0.35's SVD
    // pseudo-inverse is off by ~1e-3 rad/s, while our LU step agrees with numpy's pinv/lstsq
    // (fixture: tools/svd_fixture.py) to 1e-12. The weighted problem has no such issue.
    let r = Irb6::DEFAULT;
    let q = [
        -2.2338652849461123,
        -0.30239150753648764,
        0.06460756691535664,
        0.25648959604039084,
        0.0,
    ];
    let du = [0.0, 0.0, -57.120837128591795, 0.0, 0.0, 0.0];
    let numpy = [
        4.44702266e-17,
        -0.029962032705879,
        0.111518896466937,
        -0.081556863761058,
        -5e-15,
    ];
    let ours = r
        .resolve_velocity(&q, &du, &VelocityConfig::THESIS_UNWEIGHTED)
        .unwrap();
    for i in 0..5 {
        assert!((ours.dq_rad_s[i] - numpy[i]).abs() < 1e-11, "dq{}", i + 1);
    }
    let j = r.jacobian(&q).unwrap();
    let svd = j.svd(true, true).pseudo_inverse(1e-12).unwrap() * V6::from_column_slice(&du);
    let err = (0..5)
        .map(|i| (svd[i] - numpy[i]).abs())
        .fold(0.0, f64::max);
    // Pinned so that a fixed nalgebra shows up here (then tighten the main comparison).
    assert!(
        err > 1e-6,
        "nalgebra SVD now accurate ({err:e}): compare unweighted SVD too"
    );
    let weighted = r
        .resolve_velocity(&q, &du, &VelocityConfig::DEFAULT)
        .unwrap();
    let jw = weighted_jacobian(&j, 500.0);
    let svd_w = jw.svd(true, true).pseudo_inverse(1e-12).unwrap() * wdu(&du, 500.0);
    for i in 0..5 {
        assert!((svd_w[i] - weighted.dq_rad_s[i]).abs() < 1e-12);
    }
}

fn weighted_jacobian(j: &Matrix6x5<f64>, l: f64) -> Matrix6x5<f64> {
    weighted(j, l)
}
