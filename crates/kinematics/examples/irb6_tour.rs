//! A tour of the IRb 6 model: the home pose, an IK round trip and one velocity step.
//!
//! Run from the repository root: `cargo run --release --example irb6_tour`.

use kinematics::{Irb6, KinematicsError, Pose, Solver, VelocityConfig};

const DEG: f64 = 180.0 / std::f64::consts::PI;

/// `-0.000` reads badly: print tiny values as zero.
fn clean(x: f64) -> f64 {
    if x.abs() < 5e-13 { 0.0 } else { x }
}

fn fmt_q_deg(q: &[f64; 5]) -> String {
    q.iter()
        .map(|x| format!("{:8.3}", clean(x * DEG)))
        .collect::<Vec<_>>()
        .join(" ")
}

fn print_pose(label: &str, p: &Pose) {
    println!(
        "{label}: position [{:9.3} {:9.3} {:9.3}] mm, RPY [psi_z {:8.3}  psi_y {:8.3}  psi_x {:8.3}] deg",
        clean(p.position_mm[0]),
        clean(p.position_mm[1]),
        clean(p.position_mm[2]),
        clean(p.rpy_rad[0] * DEG),
        clean(p.rpy_rad[1] * DEG),
        clean(p.rpy_rad[2] * DEG)
    );
}

fn main() -> Result<(), KinematicsError> {
    let robot = Irb6::DEFAULT;
    let dh = robot.dh();
    println!("ASEA IRb 6 kinematic model (R. Kamnik 1995, ch. 2; errata resolved)");
    println!(
        "DH lengths: d1 = {} mm, a2 = {} mm, a3 = {} mm, d5 = {} mm; tool offset {:?} mm\n",
        dh.d1_mm,
        dh.a2_mm,
        dh.a3_mm,
        dh.d5_mm,
        robot.tool_offset_mm()
    );

    // 1. Home pose (Fig. 2.9): motor angles 0 <=> joint angles 0.
    println!("1. Home pose (all motor angles 0 motor-deg)");
    let q_home = robot.motor_deg_to_joint_rad(&[0.0; 5])?;
    println!("   joint angles q      = [{}] deg", fmt_q_deg(&q_home));
    print_pose("   tool pose", &robot.fk(&q_home)?);
    println!(
        "   (pitch -90 deg is the RPY gimbal lock: convention psi_z = 0, psi_x carries the rest)\n"
    );

    // 2. IK round trip.
    println!("2. Inverse kinematics round trip");
    let q_goal = [30f64, 10.0, 15.0, -20.0, 45.0].map(|d| d / DEG);
    let target = robot.fk(&q_goal)?;
    print_pose("   target", &target);
    let sols = robot.ik(&target)?;
    println!("   {} branches (q in deg):", sols.len());
    for s in &sols {
        println!(
            "     {:<10} [{}]  {}",
            format!("{:?}/{:?}", s.branch.shoulder, s.branch.elbow),
            fmt_q_deg(&s.q_rad),
            if s.within_limits {
                "within limits"
            } else {
                "outside joint ranges"
            }
        );
    }
    let q_now = [25f64, 5.0, 10.0, -15.0, 40.0].map(|d| d / DEG);
    let chosen = robot.ik_nearest(&target, &q_now)?;
    println!(
        "   nearest to q_now = [{}] deg: {:?}/{:?}",
        fmt_q_deg(&q_now),
        chosen.branch.shoulder,
        chosen.branch.elbow
    );
    let back = robot.fk(&chosen.q_rad)?;
    let pos_err = (0..3)
        .map(|i| (back.position_mm[i] - target.position_mm[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    let q_err = (0..5)
        .map(|i| (chosen.q_rad[i] - q_goal[i]).abs())
        .fold(0.0, f64::max);
    println!("   FK(chosen) position error = {pos_err:.3e} mm, max |q - q_goal| = {q_err:.3e} rad");
    let m = robot.joint_rad_to_motor_deg(&chosen.q_rad)?;
    println!(
        "   motor angles M = [{}] motor-deg\n",
        m.iter()
            .map(|x| format!("{x:10.3}"))
            .collect::<Vec<_>>()
            .join(" ")
    );

    // 3. One velocity step.
    println!("3. Velocity step at q_goal (weighted (2.69) by Doolittle LU (2.70)-(2.71))");
    let cfg = VelocityConfig::DEFAULT;
    let du = [0.0, 20.0, -10.0, 0.0, 0.0, 0.0];
    let step = robot.resolve_velocity(&q_goal, &du, &cfg)?;
    println!(
        "   du = [v {:?} mm/s, omega {:?} rad/s]",
        &du[..3],
        &du[3..]
    );
    println!(
        "   dq = [{}] deg/s",
        step.dq_rad_s
            .iter()
            .map(|x| format!("{:8.4}", x * DEG))
            .collect::<Vec<_>>()
            .join(" ")
    );
    println!(
        "   motor rates = [{}] motor-deg/s",
        step.motor_rates_deg_s
            .iter()
            .map(|x| format!("{x:10.3}"))
            .collect::<Vec<_>>()
            .join(" ")
    );
    println!(
        "   det(Jw^T Jw) = {:.4e} mm^10, manipulability mu = {:.4} (damped below {}), solver: {}",
        step.det_jtj,
        step.manipulability,
        cfg.manipulability_threshold(),
        match step.solver {
            Solver::Lu => "LU".to_string(),
            Solver::DampedLeastSquares { damping_mm } =>
                format!("damped LS, lambda = {damping_mm:.2} mm"),
        }
    );
    let j = robot.jacobian(&q_goal)?;
    let achieved = j * nalgebra::SVector::<f64, 5>::from(step.dq_rad_s);
    let achieved_str: Vec<String> = achieved
        .iter()
        .map(|x| format!("{:8.4}", clean(*x)))
        .collect();
    println!("   J dq = [{}] (mm/s, rad/s)", achieved_str.join(" "));
    if (0..6).any(|i| (achieved[i] - du[i]).abs() > 1e-6) {
        println!(
            "   (a 5-DOF arm cannot translate this way with its orientation frozen: dq is the\n    \
             weighted least-squares answer, 1 rad/s of rotation error weighing as {} mm/s)",
            cfg.rotation_length_mm()
        );
    }
    Ok(())
}
