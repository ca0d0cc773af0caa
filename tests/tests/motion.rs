//! Point-to-point and Cartesian path tracking, closed loop through the emulated bus.

use firmware::{Command, FirmwareConfig, Mode, Path, flags};
use kinematics::Pose;
use testkit::Plant;

fn run_until_idle(fw: &mut firmware::Firmware, plant: &mut Plant, max: usize) -> (usize, f64) {
    let mut worst: f64 = 0.0;
    for n in 0..max {
        let r = plant.step(fw);
        assert_ne!(
            r.mode,
            Mode::Fault.code(),
            "fault: {:?}",
            fw.fault_log().last()
        );
        worst = worst.max(r.compute_time_s);
        if r.mode == Mode::Idle.code() && n > 0 {
            assert!(r.flags & flags::MOTION_DONE != 0 || n > 1);
            return (n, worst);
        }
    }
    panic!("motion did not finish in {max} cycles");
}

#[test]
fn joint_ptp_reaches_its_targets_with_scaled_speeds() {
    let (mut fw, mut plant) = Plant::started(FirmwareConfig::thesis_5_2());
    let target = [0.3, 0.15, 0.2, -0.4, 0.5];
    fw.command(Command::JointPtp {
        q_rad: target,
        speed_fraction: 1.0,
    })
    .unwrap();
    // cycle in which each motor comes within 1 motor degree of its final angle
    let m_goal = kinematics::Irb6::DEFAULT
        .joint_rad_to_motor_deg(&target)
        .unwrap();
    let mut arrived = [None; 5];
    let mut n = 0;
    loop {
        let r = plant.step(&mut fw);
        assert_ne!(
            r.mode,
            Mode::Fault.code(),
            "fault: {:?}",
            fw.fault_log().last()
        );
        let m = plant.motor_deg();
        for i in 0..5 {
            if arrived[i].is_none() && (m[i] - m_goal[i]).abs() < 1.0 {
                arrived[i] = Some(n);
            }
        }
        n += 1;
        if r.mode == Mode::Idle.code() || n > 2000 {
            break;
        }
    }
    // speeds scaled by distance: the trapezoids end within v_max/a (one acceleration phase,
    // 3600/20000 s = 22 cycles) of each other; unscaled, the short moves would end ~1 s early
    let a: Vec<usize> = arrived
        .iter()
        .map(|x| x.expect("every motor arrives"))
        .collect();
    let spread = a.iter().max().unwrap() - a.iter().min().unwrap();
    assert!(spread <= 24, "arrival cycles {a:?}");
    let q = plant.q_rad();
    for i in 0..5 {
        assert!(
            (q[i] - target[i]).abs() < 2e-4,
            "joint {} at {} (target {})",
            i + 1,
            q[i],
            target[i]
        );
    }
    // the firmware's own read-back (taken before the plant moves on) agrees with the plant
    plant.step(&mut fw);
    let rq = fw.record().q_rad;
    assert!(rq.iter().zip(q).all(|(a, b)| (a - b).abs() < 1e-9));
    println!("joint ptp: {n} cycles");
}

#[test]
fn cartesian_ptp_reaches_the_pose_through_ik() {
    let (mut fw, mut plant) = Plant::started(FirmwareConfig::thesis_5_2());
    let robot = kinematics::Irb6::DEFAULT;
    let q_goal = [0.2, 0.1, 0.15, -0.3, 0.1];
    let pose: Pose = robot.fk(&q_goal).unwrap();
    fw.command(Command::CartesianPtp {
        pose,
        speed_fraction: 0.8,
    })
    .unwrap();
    assert_eq!(plant.step(&mut fw).mode, Mode::CartesianPtp.code());
    run_until_idle(&mut fw, &mut plant, 2000);
    let p = plant.tool_mm();
    let e = (0..3)
        .map(|k| (p[k] - pose.position_mm[k]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(e < 0.5, "tool {p:?} vs {:?}: {e} mm", pose.position_mm);
}

/// A start pose with the tool pointing down (`q2 + q3 + q4 = +π/2`), as in §5: there the 5-DOF
/// arm can hold the full orientation while it moves.
const TOOL_DOWN: [f64; 5] = [0.0, 0.1, 0.1, std::f64::consts::FRAC_PI_2 - 0.2, 0.0];

fn track(path: Path, max_err_mm: f64) -> f64 {
    let (worst, e_end) = track_with(FirmwareConfig::thesis_5_2(), path);
    assert!(worst < max_err_mm, "geometric error {worst} mm");
    assert!(e_end < 0.1, "end error {e_end} mm");
    worst
}

/// Runs `path` from the tool-down pose: (worst geometric error, end-point error), mm.
fn track_with(cfg: FirmwareConfig, path: Path) -> (f64, f64) {
    let (mut fw, mut plant) = Plant::started(cfg);
    // leave the home pose (wrist pitch at the gimbal lock) for a well-conditioned start
    fw.command(Command::JointPtp {
        q_rad: TOOL_DOWN,
        speed_fraction: 1.0,
    })
    .unwrap();
    run_until_idle(&mut fw, &mut plant, 2000);
    let start = plant.tool_mm();
    fw.command(Command::Path(path)).unwrap();
    let mut worst: f64 = 0.0;
    let mut n = 0;
    loop {
        let r = plant.step(&mut fw);
        assert_ne!(
            r.mode,
            Mode::Fault.code(),
            "fault: {:?}",
            fw.fault_log().last()
        );
        let p = plant.tool_mm();
        worst = worst.max(geometric_error(&path, start, p));
        n += 1;
        if r.mode == Mode::Idle.code() {
            break;
        }
        assert!(n < 5000);
    }
    let end = path.end_point_mm(start);
    let p = plant.tool_mm();
    let e_end = (0..3).map(|k| (p[k] - end[k]).powi(2)).sum::<f64>().sqrt();
    println!("path: {n} cycles, worst geometric error {worst:.4} mm, end error {e_end:.4} mm");
    (worst, e_end)
}

fn geometric_error(path: &Path, start: [f64; 3], p: [f64; 3]) -> f64 {
    match *path {
        Path::Line { delta_mm, .. } => {
            let d = [p[0] - start[0], p[1] - start[1], p[2] - start[2]];
            let len2: f64 = delta_mm.iter().map(|x| x * x).sum();
            let k = ((d[0] * delta_mm[0] + d[1] * delta_mm[1] + d[2] * delta_mm[2]) / len2)
                .clamp(0.0, 1.0);
            (0..3)
                .map(|i| (d[i] - k * delta_mm[i]).powi(2))
                .sum::<f64>()
                .sqrt()
        }
        Path::Circle {
            center_offset_mm, ..
        } => {
            let c = [
                start[0] + center_offset_mm[0],
                start[1] + center_offset_mm[1],
            ];
            let r0 = center_offset_mm[0].hypot(center_offset_mm[1]);
            let r = (p[0] - c[0]).hypot(p[1] - c[1]);
            (r - r0).hypot(p[2] - start[2])
        }
    }
}

#[test]
fn cartesian_line_is_tracked() {
    // stated error: 0.2 mm from the geometric line (measured ≈ 0.05 mm), 0.1 mm at the end
    track(
        Path::Line {
            delta_mm: [-100.0, 150.0, -80.0],
            speed_mm_s: 100.0,
        },
        0.2,
    );
}

#[test]
fn cartesian_circle_is_tracked() {
    track(
        Path::Circle {
            center_offset_mm: [0.0, 60.0],
            sweep_rad: 2.0 * std::f64::consts::PI,
            speed_mm_s: 60.0,
        },
        0.2, // stated error: 0.2 mm from the circle (measured ≈ 0.03 mm)
    );
}

#[test]
fn pure_delta_xc_over_dt_drifts_and_the_position_feedback_removes_it() {
    // the thesis's velocity control integrates ΔXC/Δt through the linearised (2.69) open loop;
    // the firmware adds kx (XC − X) (PathConfig::position_gain_per_s, docs/errata/firmware.md)
    let circle = Path::Circle {
        center_offset_mm: [0.0, 150.0],
        sweep_rad: 2.0 * std::f64::consts::PI,
        speed_mm_s: 200.0,
    };
    let mut open = FirmwareConfig::thesis_5_2();
    open.path.position_gain_per_s = 0.0;
    let (e_open, end_open) = track_with(open, circle);
    let (e_closed, end_closed) = track_with(FirmwareConfig::thesis_5_2(), circle);
    println!(
        "open loop {e_open:.3} mm (end {end_open:.3}), with feedback {e_closed:.3} mm (end {end_closed:.3})"
    );
    assert!(
        e_open > 1.0 && e_open > 5.0 * e_closed,
        "open {e_open} vs closed {e_closed}"
    );
    assert!(end_open > 1.0 && end_closed < 0.1);
}

#[test]
fn a_requested_stop_halts_a_path_and_new_commands_are_accepted() {
    let (mut fw, mut plant) = Plant::started(FirmwareConfig::thesis_5_2());
    fw.command(Command::JointPtp {
        q_rad: TOOL_DOWN,
        speed_fraction: 1.0,
    })
    .unwrap();
    run_until_idle(&mut fw, &mut plant, 2000);
    fw.command(Command::Path(Path::Line {
        delta_mm: [0.0, 200.0, 0.0],
        speed_mm_s: 100.0,
    }))
    .unwrap();
    for _ in 0..60 {
        plant.step(&mut fw);
    }
    fw.request_stop(firmware::StopKind::Smooth);
    let rec = plant.step(&mut fw);
    assert_eq!(rec.mode, Mode::Stopped.code());
    assert!(
        rec.flags & flags::STOP_ISSUED != 0,
        "stop issued at the next cycle boundary"
    );
    // decelerates with the programmed acceleration, then stands still
    for _ in 0..240 {
        plant.step(&mut fw);
    }
    let p0 = plant.tool_mm();
    for _ in 0..12 {
        plant.step(&mut fw);
    }
    let p1 = plant.tool_mm();
    let moved = (0..3).map(|k| (p1[k] - p0[k]).powi(2)).sum::<f64>().sqrt();
    assert!(moved < 1e-6, "still moving: {moved} mm in 0.1 s");
    assert!(
        p1[1] > 10.0 && p1[1] < 200.0,
        "stopped part-way, y = {}",
        p1[1]
    );
    assert_eq!(fw.fault_log().total(), 0, "a requested stop is not a fault");
    fw.command(Command::JointPtp {
        q_rad: TOOL_DOWN,
        speed_fraction: 1.0,
    })
    .unwrap();
    run_until_idle(&mut fw, &mut plant, 2000);
    let q = plant.q_rad();
    assert!(
        q.iter().zip(TOOL_DOWN).all(|(a, b)| (a - b).abs() < 2e-4),
        "{q:?}"
    );
}
