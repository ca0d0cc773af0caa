//! The 3-axis stepping API (`sim::experiments::stepping3::Stepper3`) on the §5.2 scenarios:
//! the episode starts at the rig's start pose (after the set-up move, as `sim run`), a PI law on
//! the Cartesian `XC` presses the fig5_5 table at its reference, the same seed gives the same
//! episode and another seed only other noise, a NaN, a step beyond the limit and a setpoint out
//! of the workspace each terminate with the firmware's fault and finite DACs, a step allocates
//! nothing, and other kinds are refused.

use firmware::{FaultKind, FirmwareConfig};
use sim::experiments::stepping::Stepper;
use sim::experiments::stepping3::{Observation3, Stepper3};
use sim::scenario::Scenario;

#[global_allocator]
static GLOBAL: testkit::alloc::Counting = testkit::alloc::Counting;

fn fig5_5() -> Scenario {
    Scenario::load("fig5_5").unwrap()
}

/// A whole episode with `law` (observation → next `XC`), its observations and how it ended.
fn episode(
    sc: &Scenario,
    seed: u64,
    max_step_mm: f64,
    mut law: impl FnMut(&Observation3) -> [f64; 3],
) -> (Vec<Observation3>, bool, bool) {
    let (mut st, mut o) = Stepper3::reset(sc, 0, seed, max_step_mm).unwrap();
    let mut obs = vec![o];
    loop {
        let r = st.step(law(&o)).unwrap();
        o = r.observation;
        obs.push(o);
        for v in o.dac_v {
            assert!(v.is_finite(), "DAC {v} V at {} s", o.t_s);
        }
        if r.terminated || r.truncated {
            assert!(st.step(o.xc_mm).is_err(), "no step after the end");
            assert_eq!(st.rows().len(), obs.len(), "one trace row per cycle");
            return (obs, r.terminated, r.truncated);
        }
    }
}

/// A PI law on the pressing force `−F_z` towards `−reference_z` (x, y held at the start):
/// approach at 20 mm/s until contact, then `XC_z = z₀ − kp e − ki ∫e`.
fn pi_law(dt_s: f64) -> impl FnMut(&Observation3) -> [f64; 3] {
    let (kp, ki) = (0.004, 0.2); // mm/N, mm/(N·s)
    let mut integral = 0.0;
    let mut base: Option<f64> = None;
    let mut xy: Option<[f64; 2]> = None;
    move |o: &Observation3| {
        let [x, y] = *xy.get_or_insert([o.xc_mm[0], o.xc_mm[1]]);
        if !o.in_contact && base.is_none() {
            return [x, y, o.xc_mm[2] - 20.0 * dt_s];
        }
        let b = *base.get_or_insert(o.xc_mm[2]);
        let e = -o.reference_force_n[2] - -o.force_filtered_n[2];
        integral += ki * e * dt_s;
        [x, y, b - kp * e - integral]
    }
}

#[test]
fn an_episode_starts_at_the_start_pose_and_a_pi_law_presses_the_table() {
    let sc = fig5_5(); // the table 5 mm below the start point, fR = (0, 0, −40) N
    let (st, o) = Stepper3::reset(&sc, 0, sc.seed, 0.5).unwrap();
    assert_eq!(o.t_s, 0.0);
    assert!(!o.in_contact && o.fault.is_none());
    assert_eq!(o.reference_force_n, [0.0, 0.0, -40.0]);
    assert_eq!(o.tool_velocity_mm_s, [0.0; 3]);
    // XC starts at the tool point read back at the start pose (after the set-up move)
    for k in 0..3 {
        assert!((o.xc_mm[k] - o.tool_mm[k]).abs() < 0.5, "{o:?}");
    }
    assert_eq!(st.episode_cycles(), 540); // 4.5 s at 120 Hz
    let (obs, terminated, truncated) = episode(&sc, sc.seed, 0.5, pi_law(sc.controller_dt_s));
    assert!(!terminated && truncated, "{:?}", obs.last().unwrap().fault);
    assert_eq!(obs.len(), 540);
    let t_contact = obs.iter().find(|o| o.in_contact).unwrap().t_s;
    assert!(t_contact < 0.6, "contact at {t_contact} s");
    for o in obs.iter().filter(|o| o.t_s >= t_contact + 2.0) {
        assert!(
            (-o.force_filtered_n[2] - 40.0).abs() < 1.0,
            "{} N at {} s",
            -o.force_filtered_n[2],
            o.t_s
        );
        // x, y held: the tool stays near its start point, its rate near zero
        assert!((o.tool_mm[1] - obs[0].tool_mm[1]).abs() < 1.0, "{o:?}");
        assert!(o.tool_velocity_mm_s[2].abs() < 5.0, "{o:?}");
    }
}

#[test]
fn the_same_seed_gives_the_same_episode_and_another_seed_only_other_noise() {
    let mut sc = fig5_5();
    sc.duration_s = 1.0;
    let dt = sc.controller_dt_s;
    let (a, ..) = episode(&sc, 7, 0.5, pi_law(dt));
    let (b, ..) = episode(&sc, 7, 0.5, pi_law(dt));
    assert_eq!(a, b);
    // an open-loop approach: the same commands under both seeds, only the sensed force differs
    let approach = |o: &Observation3| [o.xc_mm[0], o.xc_mm[1], o.xc_mm[2] - 0.1];
    let (c, ..) = episode(&sc, 7, 0.5, approach);
    let (d, ..) = episode(&sc, 8, 0.5, approach);
    assert_eq!(c.len(), d.len());
    assert!(c.iter().zip(&d).all(|(x, y)| x.xc_mm == y.xc_mm));
    assert!(
        c.iter()
            .zip(&d)
            .any(|(x, y)| x.force_raw_n != y.force_raw_n),
        "the seed changes the noise"
    );
    let max_dz = c
        .iter()
        .zip(&d)
        .map(|(x, y)| (x.tool_mm[2] - y.tool_mm[2]).abs())
        .fold(0.0, f64::max);
    assert!(
        max_dz < 0.05,
        "the motion is the same to the noise: {max_dz} mm"
    );
}

/// The fault and the faulting cycle's observation when the setpoint of step 20 is `bad` (the
/// others hold `XC`), with the firmware accepting `max_step_mm` per cycle.
fn fault_at_20(max_step_mm: f64, bad: impl Fn([f64; 3]) -> [f64; 3]) -> (FaultKind, f64, usize) {
    let mut sc = fig5_5();
    sc.duration_s = 0.5;
    let mut n = 0;
    let (obs, terminated, _) = episode(&sc, 1, max_step_mm, |o| {
        n += 1;
        if n == 20 { bad(o.xc_mm) } else { o.xc_mm }
    });
    assert!(terminated);
    let last = obs.last().unwrap();
    assert!(last.xc_mm.iter().all(|x| x.is_finite()), "{last:?}");
    let (kind, value) = last.fault.unwrap();
    (kind, value, obs.len() - 1)
}

#[test]
fn bad_setpoints_terminate_with_their_fault_and_finite_dacs() {
    let (kind, axis, n) = fault_at_20(0.5, |x| [x[0], f64::NAN, x[2]]);
    assert_eq!((kind, axis, n), (FaultKind::Controller, 1.0, 20));
    let (kind, speed, n) = fault_at_20(0.5, |x| [x[0] + 0.6, x[1], x[2]]);
    assert_eq!((kind, n), (FaultKind::SpeedLimit, 20));
    assert!((speed - 0.6 * 120.0).abs() < 1e-6, "{speed} mm/s");
    let z_max = FirmwareConfig::thesis_5_2().limits.workspace_max_mm[2];
    let (kind, z, n) = fault_at_20(1e6, |x| [x[0], x[1], z_max + 1.0]);
    assert_eq!((kind, z, n), (FaultKind::Workspace, z_max + 1.0, 20));
}

#[test]
fn a_step_allocates_nothing() {
    let sc = fig5_5();
    let (mut st, mut o) = Stepper3::reset(&sc, 0, 3, 0.5).unwrap();
    let (_, allocations) = testkit::alloc::count(|| {
        for _ in 0..100 {
            o = st
                .step([o.xc_mm[0], o.xc_mm[1], o.xc_mm[2] - 0.05])
                .unwrap()
                .observation;
        }
    });
    assert_eq!(allocations, 0);
    assert!(o.fault.is_none(), "{:?}", o.fault);
}

#[test]
fn other_kinds_and_missing_variants_are_refused() {
    let e = Stepper3::reset(&Scenario::load("fig5_2").unwrap(), 0, 1, 0.5)
        .unwrap_err()
        .to_string();
    assert!(e.contains("firmware_3axis"), "{e}");
    let e = Stepper::reset(&fig5_5(), 0, 1, 0.5)
        .unwrap_err()
        .to_string();
    assert!(e.contains("firmware_1dof"), "{e}");
    let e = Stepper3::reset(&fig5_5(), 5, 1, 0.5)
        .unwrap_err()
        .to_string();
    assert!(e.contains("variant 5 does not exist"), "{e}");
    // every 3-axis built-in starts an episode (fig5_10's PID variant too)
    for name in ["fig5_6", "fig5_7", "fig5_8", "fig5_10"] {
        let sc = Scenario::load(name).unwrap();
        for v in 0..sc.variants.len() {
            let (_, o) = Stepper3::reset(&sc, v, 1, 0.5).unwrap();
            assert!(
                o.fault.is_none() && !o.in_contact,
                "{name} variant {v}: {o:?}"
            );
        }
    }
}
