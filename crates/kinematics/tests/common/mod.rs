//! Shared helpers for the integration tests.
#![allow(dead_code)]

use kinematics::Irb6;
use kinematics::nalgebra::{Matrix3, Matrix4};
use proptest::prelude::*;

pub const DEG: f64 = 180.0 / std::f64::consts::PI;
pub const RAD: f64 = std::f64::consts::PI / 180.0;

/// Joint angles uniformly inside the placeholder ranges, rad.
pub fn q_in_limits() -> impl Strategy<Value = [f64; 5]> {
    let l = Irb6::DEFAULT.limits();
    (
        l.min_rad[0]..=l.max_rad[0],
        l.min_rad[1]..=l.max_rad[1],
        l.min_rad[2]..=l.max_rad[2],
        l.min_rad[3]..=l.max_rad[3],
        l.min_rad[4]..=l.max_rad[4],
    )
        .prop_map(|(a, b, c, d, e)| [a, b, c, d, e])
}

/// Joint angles anywhere in (−π, π) (IK/FK are defined beyond the joint ranges).
pub fn q_any() -> impl Strategy<Value = [f64; 5]> {
    let r = -3.1..3.1f64;
    (r.clone(), r.clone(), r.clone(), r.clone(), r).prop_map(|(a, b, c, d, e)| [a, b, c, d, e])
}

/// Joint angles inside the ranges where both screw linkages are away from their dead points
/// (ψ in [5°, 175°]), so the motor transforms are well conditioned.
pub fn q_linkage_ok(q: &[f64; 5]) -> bool {
    let lk = Irb6::DEFAULT.linkage();
    let psi2 = q[1] * DEG + lk.joint2.psi0_deg();
    let psi3 = (q[1] + q[2]) * DEG + lk.joint3.psi0_deg();
    (5.0..=175.0).contains(&psi2) && (5.0..=175.0).contains(&psi3)
}

/// Wrapped angle difference in (−π, π].
pub fn ang_diff(a: f64, b: f64) -> f64 {
    let mut d = (a - b) % (2.0 * std::f64::consts::PI);
    if d > std::f64::consts::PI {
        d -= 2.0 * std::f64::consts::PI;
    }
    if d <= -std::f64::consts::PI {
        d += 2.0 * std::f64::consts::PI;
    }
    d
}

pub fn max_ang_diff(a: &[f64; 5], b: &[f64; 5]) -> f64 {
    (0..5)
        .map(|i| ang_diff(a[i], b[i]).abs())
        .fold(0.0, f64::max)
}

pub fn max_abs_diff3(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    (a - b).abs().max()
}

/// DH transform (2.21): Rot(z,θ) Trans(0,0,d) Trans(a,0,0) Rot(x,α).
pub fn dh(theta: f64, d: f64, a: f64, alpha: f64) -> Matrix4<f64> {
    let (st, ct) = theta.sin_cos();
    let (sa, ca) = alpha.sin_cos();
    Matrix4::new(
        ct,
        -st * ca,
        st * sa,
        a * ct,
        st,
        ct * ca,
        -ct * sa,
        a * st,
        0.0,
        sa,
        ca,
        d,
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

/// `T5 = A1…A5` by multiplying the DH matrices of Table 2.1 with the corrections (2.20).
pub fn t5_by_dh_product(robot: &Irb6, q: &[f64; 5]) -> Matrix4<f64> {
    use std::f64::consts::FRAC_PI_2;
    let d = robot.dh();
    dh(q[0], d.d1_mm, 0.0, -FRAC_PI_2)
        * dh(q[1] - FRAC_PI_2, 0.0, d.a2_mm, 0.0)
        * dh(q[2] + FRAC_PI_2, 0.0, d.a3_mm, 0.0)
        * dh(q[3] - FRAC_PI_2, 0.0, 0.0, -FRAC_PI_2)
        * dh(q[4], d.d5_mm, 0.0, 0.0)
}
