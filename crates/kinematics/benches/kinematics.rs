//! Criterion benchmarks of the IRb 6 kinematics: FK, FK + J, IK, the full velocity step, and the
//! nalgebra SVD pseudo-inverse path on the same weighted problem (the comparison the issue asks
//! for). Measure with `cargo bench -p kinematics -- --warm-up-time 1 --measurement-time 3`.
#![allow(clippy::needless_range_loop)] // index loops read like the equations

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use kinematics::nalgebra::SVector;
use kinematics::{Irb6, VelocityConfig};

const Q: [f64; 5] = [0.52, 0.17, 0.26, -0.35, 0.79];
const DU: [f64; 6] = [0.0, 20.0, -10.0, 0.0, 0.0, 0.0];

/// The same step as `resolve_velocity`, but solved with nalgebra's SVD pseudo-inverse of the
/// weighted 6×5 Jacobian.
fn svd_step(robot: &Irb6, q: &[f64; 5], du: &[f64; 6], l: f64) -> [f64; 5] {
    let mut jw = robot.jacobian(q).unwrap();
    for r in 3..6 {
        for c in 0..5 {
            jw[(r, c)] *= l;
        }
    }
    let wdu = SVector::<f64, 6>::from_fn(|i, _| if i < 3 { du[i] } else { l * du[i] });
    let dq = jw.svd(true, true).pseudo_inverse(1e-12).unwrap() * wdu;
    let dq: [f64; 5] = std::array::from_fn(|i| dq[i]);
    robot.motor_rates_deg_s(q, &dq).unwrap()
}

/// Same step with nalgebra's LU on the normal equations (reference only).
fn nalgebra_lu_step(robot: &Irb6, q: &[f64; 5], du: &[f64; 6], l: f64) -> [f64; 5] {
    let mut jw = robot.jacobian(q).unwrap();
    for r in 3..6 {
        for c in 0..5 {
            jw[(r, c)] *= l;
        }
    }
    let wdu = SVector::<f64, 6>::from_fn(|i, _| if i < 3 { du[i] } else { l * du[i] });
    let dq = (jw.transpose() * jw)
        .lu()
        .solve(&(jw.transpose() * wdu))
        .unwrap();
    let dq: [f64; 5] = std::array::from_fn(|i| dq[i]);
    robot.motor_rates_deg_s(q, &dq).unwrap()
}

fn benches(c: &mut Criterion) {
    let robot = Irb6::DEFAULT;
    let cfg = VelocityConfig::DEFAULT;
    let pose = robot.fk(&Q).unwrap();
    // Sanity: both paths solve the same problem.
    let ours = robot.resolve_velocity(&Q, &DU, &cfg).unwrap();
    let svd = svd_step(&robot, &Q, &DU, cfg.rotation_length_mm());
    for i in 0..5 {
        assert!((ours.motor_rates_deg_s[i] - svd[i]).abs() < 1e-6 * (1.0 + svd[i].abs()));
    }

    c.bench_function("fk_pose", |b| b.iter(|| robot.fk(black_box(&Q)).unwrap()));
    c.bench_function("fk_plus_jacobian", |b| {
        b.iter(|| robot.fk_and_jacobian(black_box(&Q)).unwrap())
    });
    // The comparison, in one group: target ≤ 150 ns median for `lu_doolittle` and
    // ≥ 5× faster than `nalgebra_svd` on the same weighted problem.
    let mut g = c.benchmark_group("velocity_step");
    g.bench_function("lu_doolittle", |b| {
        b.iter(|| {
            robot
                .resolve_velocity(black_box(&Q), black_box(&DU), &cfg)
                .unwrap()
        })
    });
    g.bench_function("nalgebra_svd", |b| {
        b.iter(|| {
            svd_step(
                &robot,
                black_box(&Q),
                black_box(&DU),
                cfg.rotation_length_mm(),
            )
        })
    });
    g.bench_function("nalgebra_lu", |b| {
        b.iter(|| {
            nalgebra_lu_step(
                &robot,
                black_box(&Q),
                black_box(&DU),
                cfg.rotation_length_mm(),
            )
        })
    });
    g.finish();
    c.bench_function("ik_all_branches", |b| {
        b.iter(|| robot.ik(black_box(&pose)).unwrap())
    });
}

criterion_group!(kinematics_benches, benches);
criterion_main!(kinematics_benches);
