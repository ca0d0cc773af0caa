//! The emulated PC + plant closed loop: LM628 position loop through the power stage, motor,
//! resolver module and encoder counts; loss of track; determinism.

use twin::drive::{P_ONLY, init_channels, move_to, real_position};
use twin::{Twin, TwinConfig};

const COUNTS_PER_RAD: f64 = 4096.0 / std::f64::consts::TAU;

fn twin() -> Twin {
    let mut cfg = TwinConfig::new().unwrap();
    cfg.motor0_deg = [0.0, 0.0, -300.0, 0.0, 0.0];
    Twin::new(&cfg).unwrap()
}

#[test]
fn lm628_position_move_closes_through_resolver_counts() {
    let mut t = twin();
    init_channels(t.bus_mut(), 5, P_ONLY).unwrap();
    let m0 = t.axes()[2].state().motor_rad;
    move_to(t.bus_mut(), 2, 2000, 3600.0, 36_000.0).unwrap();
    let t0 = t.bus().now_ns();
    t.advance_to_ns(t0 + 1_500_000_000).unwrap();
    let pos = real_position(t.bus_mut(), 2).unwrap();
    assert!((pos - 2000).abs() <= 3, "LM628 real position {pos}");
    let dm = (t.axes()[2].state().motor_rad - m0) * COUNTS_PER_RAD;
    assert!(
        (dm - f64::from(pos)).abs() < 2.0,
        "motor moved {dm} counts, LM628 counted {pos}"
    );
    // the other axes held still (gravity sag only on the load side)
    for k in [0, 1, 3, 4] {
        assert!(real_position(t.bus_mut(), k).unwrap().abs() <= 2);
    }
    assert!(t.state().servo_on.iter().all(|&s| s));
}

#[test]
fn loss_of_track_switches_the_servo_off_and_raises_the_dio_line() {
    let mut cfg = TwinConfig::new().unwrap();
    cfg.motor0_deg = [0.0, 0.0, -300.0, 0.0, 0.0];
    // a comparator that trips at 2 rev/s (the real one: 100 rev/s) so that a fast move trips it
    cfg.resolver.comparator.velocity_threshold_rps = Some(2.0);
    let mut t = Twin::new(&cfg).unwrap();
    init_channels(t.bus_mut(), 5, P_ONLY).unwrap();
    move_to(t.bus_mut(), 2, 40_000, 3600.0, 36_000.0).unwrap();
    let t0 = t.bus().now_ns();
    t.advance_to_ns(t0 + 1_000_000_000).unwrap();
    let s = t.state();
    assert!(!s.servo_on[2], "servo should be off");
    assert!(s.servo_on[0] && s.servo_on[1]);
    assert_eq!(t.bus().dio().inputs() & (1 << 2), 1 << 2);
    assert!(t.axes()[2].state().current_a.abs() < 1e-9);
}

#[test]
fn two_twin_runs_are_bit_identical() {
    let run = || {
        let mut t = twin();
        init_channels(t.bus_mut(), 5, P_ONLY).unwrap();
        for ch in 0..5 {
            move_to(t.bus_mut(), ch, 500 * (ch as i32 + 1), 1800.0, 20_000.0).unwrap();
        }
        let t0 = t.bus().now_ns();
        t.advance_to_ns(t0 + 300_000_000).unwrap();
        let s = t.state();
        (
            s.motor_deg.map(f64::to_bits),
            s.tool_mm.map(f64::to_bits),
            t.bus().now_ns(),
        )
    };
    assert_eq!(run(), run());
}

/// dp/dM (mm per motor rad) of motor `k` at load angles `m_deg`, by central differences.
fn dp_dm(m_deg: [f64; 5], k: usize) -> [f64; 3] {
    let r = kinematics::Irb6::DEFAULT;
    let h = 1e-3;
    let (mut a, mut b) = (m_deg, m_deg);
    a[k] += h;
    b[k] -= h;
    let pa = r
        .fk(&r.motor_deg_to_joint_rad(&a).unwrap())
        .unwrap()
        .position_mm;
    let pb = r
        .fk(&r.motor_deg_to_joint_rad(&b).unwrap())
        .unwrap()
        .position_mm;
    core::array::from_fn(|i| (pa[i] - pb[i]) / (2.0 * h.to_radians()))
}

/// The robot file's claim: M3's 0.36 N·m/rad is 25 N/mm at the tool along z at the 1-DOF pose.
#[test]
fn joint_3_compliance_is_25_n_per_mm_at_the_tool() {
    let robot = twin::robot::RobotFile::irb6().unwrap();
    let d = dp_dm([0.0; 5], 2);
    let k_tip = robot.axes[2].stiffness_nm_per_rad * 1000.0 / (d[2] * d[2]);
    assert!(
        (k_tip - robot.compliance.tip_stiffness_n_per_mm).abs() < 0.5,
        "{k_tip} N/mm"
    );
}

/// A static contact force held by the LM628 position loops deflects every elastic transmission
/// by (∂p/∂M)ᵀ F / ks (Jᵀ mapping through the mechanism, series compliance).
#[test]
fn static_contact_force_gives_the_predicted_joint_deflections() {
    let mut cfg = TwinConfig::new().unwrap();
    let home = cfg.kinematics.fk(&[0.0; 5]).unwrap().position_mm;
    cfg.tip_mass_kg = 0.0;
    // a ceiling 1 mm below the tool point: it pushes the tool down (−z)
    let mut s =
        twin::environment::Surface::new([home[0], home[1], home[2] - 1.0], [0.0, 0.0, -1.0], 20.0);
    s.damping_n_s_per_mm = 0.5;
    cfg.surface = Some(s);
    let mut t = Twin::new(&cfg).unwrap();
    init_channels(t.bus_mut(), 5, twin::drive::P_ONLY).unwrap();
    let t0 = t.bus().now_ns();
    t.advance_to_ns(t0 + 4_000_000_000).unwrap();
    let st = t.state();
    let f = st.contact.force_on_tool_n;
    assert!(f[2] < -5.0, "contact force {f:?}");
    let robot = twin::robot::RobotFile::irb6().unwrap();
    for k in 0..5 {
        let d = dp_dm(st.load_deg, k);
        let tau = (d[0] * f[0] + d[1] * f[1] + d[2] * f[2]) * 1e-3;
        let expect = -tau / robot.axes[k].stiffness_nm_per_rad;
        let defl = (st.motor_deg[k] - st.load_deg[k]).to_radians();
        assert!(
            (defl - expect).abs() < 0.02 * expect.abs().max(1e-3),
            "axis {k}: {defl} vs {expect}"
        );
    }
}
