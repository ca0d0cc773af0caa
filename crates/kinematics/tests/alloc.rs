//! A counting global allocator proves that FK, IK, the Jacobian, the velocity step and the
//! transforms allocate nothing.

use kinematics::one_dof::OneDof;
use kinematics::{Irb6, VelocityConfig};
use testkit::alloc::count;

#[global_allocator]
static GLOBAL: testkit::alloc::Counting = testkit::alloc::Counting;

#[test]
fn hot_paths_allocate_nothing() {
    let robot = Irb6::DEFAULT
        .with_tool_offset_mm([5.0, -3.0, 40.0])
        .unwrap();
    let cfg = VelocityConfig::DEFAULT;
    let q = [0.3, 0.1, 0.2, -0.4, 0.5];
    let du = [1.0, -2.0, 3.0, 0.01, 0.0, -0.02];
    let one = OneDof::default();
    let (ok, n) = count(|| {
        let mut ok = true;
        for k in 0..100 {
            let qk = q.map(|x| x + k as f64 * 1e-3);
            let pose = robot.fk(&qk).unwrap();
            let frame = robot.fk_frame(&qk).unwrap();
            let j = robot.jacobian(&qk).unwrap();
            let sols = robot.ik(&pose).unwrap();
            let near = robot.ik_nearest(&pose, &qk).unwrap();
            let step = robot.resolve_velocity(&qk, &du, &cfg).unwrap();
            // Singular configuration exercises the damped path.
            let sing = robot
                .resolve_joint_velocity(
                    &[0.0, 0.2, -std::f64::consts::FRAC_PI_2, 0.1, 0.0],
                    &du,
                    &cfg,
                )
                .unwrap();
            let m = robot.joint_rad_to_motor_deg(&qk).unwrap();
            let back = robot.motor_deg_to_joint_rad(&m).unwrap();
            let rates = robot.motor_rates_deg_s(&qk, &step.dq_rad_s).unwrap();
            let x = one
                .motor_rad_to_x_mm(one.x_mm_to_motor_rad(30.0).unwrap())
                .unwrap();
            // Error paths allocate nothing either.
            let e1 = robot.fk(&[f64::NAN; 5]).is_err();
            let e2 = robot
                .ik(&kinematics::Pose {
                    position_mm: [5000.0, 0.0, 0.0],
                    rpy_rad: [0.0; 3],
                })
                .is_err();
            ok &= sols.len() == 4
                && j[(5, 0)] == 1.0
                && frame.position_mm.x.is_finite()
                && near.within_limits
                && sing.dq_rad_s.iter().all(|v| v.is_finite())
                && back[0].is_finite()
                && rates[0].is_finite()
                && x.is_finite()
                && e1
                && e2;
        }
        ok
    });
    assert!(ok);
    assert_eq!(n, 0, "hot paths allocated {n} times");
}

#[test]
fn the_counter_counts() {
    let (v, n) = count(|| vec![1u8; 64]);
    assert_eq!(v.len(), 64);
    assert!(n >= 1, "the counting allocator must see a Vec allocation");
}
