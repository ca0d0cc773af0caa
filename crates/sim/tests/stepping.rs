//! The external law of a `firmware_1dof` scenario (`sim::experiments::external_law`,
//! `stepping`): the built-in §5.1 law run as an external law reproduces `sim run fig5_2`'s
//! force trace; the stepping API is seeded, terminates on the supervisor's faults with finite
//! DACs, truncates at the duration, and a PI law on it holds the reference.

use firmware::{Command, FaultKind};
use mrac::{AxisController, ForceLaw, LawInput};
use sim::experiments::external_law::DEFAULT_MAX_STEP_MM;
use sim::experiments::stepping::{Observation, Stepper, run_with_law};
use sim::experiments::{firmware_1dof, run};
use sim::scenario::Scenario;

fn fig5_2() -> Scenario {
    Scenario::load("fig5_2").unwrap()
}

#[test]
fn the_built_in_law_as_an_external_law_reproduces_fig5_2() {
    let sc = fig5_2(); // contact at ≈ 9.4 s (187 mm at 20 mm/s)
    let seed = sc.seed;
    let built_in = run(&sc, seed, &mut |_| {}).unwrap();
    // the built-in §5.1 law of each variant, outside the firmware: the mode's own axis
    // configuration on the mode's approach ramp, a fresh law per variant
    let law_of = |i: usize| {
        let Command::ForceZ1Dof(cmd) = firmware_1dof::command(&sc, &sc.variants[i]).unwrap() else {
            panic!("not a §5.1 command");
        };
        let mut cfg = cmd.axis;
        cfg.force_filter = mrac::Iir::identity(); // the firmware filters the force itself
        (cfg, cmd.approach_speed_mm_s)
    };
    let mut axis: Option<(usize, AxisController, f64, f64)> = None;
    let external = run_with_law(&sc, seed, DEFAULT_MAX_STEP_MM, &mut (), &mut |i, o| {
        let inp = &o.inputs;
        if axis.as_ref().is_none_or(|a| a.0 != i) {
            let (cfg, speed) = law_of(i);
            let x0 = inp.xc_mm[2];
            axis = Some((i, AxisController::new(cfg, x0).unwrap(), x0, speed));
        }
        let (_, ax, x0, speed) = axis.as_mut().unwrap();
        let s = ForceLaw::step(
            ax,
            &LawInput {
                force_n: -inp.force_filtered_n[2],
                reference_force_n: o.reference_force_n,
                x_desired_mm: *x0 + *speed * (inp.t_s + inp.dt_s),
                dt_s: inp.dt_s,
            },
        );
        [0.0, 0.0, s.xc_mm]
    })
    .unwrap();
    assert_eq!(
        external.faults,
        [None, None],
        "the built-in law never faults"
    );
    let external = external.result;
    assert_eq!(built_in.variants.len(), 2);
    for k in 0..2 {
        let (a, b) = (&built_in.variants[k].rows, &external.variants[k].rows);
        assert_eq!(a.len(), b.len());
        let max_diff = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x.force_n - y.force_n).abs())
            .fold(0.0, f64::max);
        assert!(
            max_diff <= 1e-9,
            "variant {k}: force traces differ by {max_diff} N"
        );
        assert!(a.last().unwrap().force_n > 8.0, "in contact at 10 N");
        // the same report from the same trace; the contact flag of a law run is the
        // variant's threshold on the filtered force (the built-in law's detector has its own
        // latch), so the contact times agree to a few cycles
        let (ma, mb) = (&built_in.variants[k].metrics, &external.variants[k].metrics);
        assert!((ma.peak_force_n - mb.peak_force_n).abs() <= 1e-9);
        let (ta, tb) = (ma.contact_time_s.unwrap(), mb.contact_time_s.unwrap());
        assert!(
            (ta - tb).abs() <= 5.0 * sc.controller_dt_s,
            "variant {k}: contact at {ta} s (built-in) vs {tb} s (law run)"
        );
    }
}

/// A whole episode with `law` (observation → next `XC`), its observations and how it ended.
fn episode(
    sc: &Scenario,
    seed: u64,
    max_step_mm: f64,
    mut law: impl FnMut(&Observation) -> f64,
) -> (Vec<Observation>, bool, bool) {
    let (mut st, mut o) = Stepper::reset(sc, 0, seed, max_step_mm).unwrap();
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
            return (obs, r.terminated, r.truncated);
        }
    }
}

/// A PI law on the force error: `XC = XC₀ + approach until contact, then + kp e + ki ∫e`.
fn pi_law() -> impl FnMut(&Observation) -> f64 {
    let (kp, ki) = (0.005, 0.15); // mm/N, mm/(N·s)
    let dt = 4.9e-3;
    let mut integral = 0.0;
    let mut base: Option<f64> = None;
    move |o: &Observation| {
        if !o.in_contact && base.is_none() {
            return o.xc_mm + 20.0 * dt; // approach at 20 mm/s
        }
        let b = *base.get_or_insert(o.xc_mm);
        let e = o.reference_force_n - o.force_filtered_n;
        integral += ki * e * dt;
        b + kp * e + integral
    }
}

#[test]
fn a_pi_law_holds_10_n_on_the_fig5_2_table() {
    let sc = fig5_2();
    let (obs, terminated, truncated) = episode(&sc, sc.seed, DEFAULT_MAX_STEP_MM, pi_law());
    assert!(!terminated && truncated, "{:?}", obs.last().unwrap().fault);
    let t_contact = obs.iter().find(|o| o.in_contact).unwrap().t_s;
    for o in obs.iter().filter(|o| o.t_s >= t_contact + 3.0) {
        assert!(
            (o.force_filtered_n - 10.0).abs() < 0.5,
            "{} N at {} s",
            o.force_filtered_n,
            o.t_s
        );
    }
}

#[test]
fn the_same_seed_gives_the_same_episode_and_another_seed_only_other_noise() {
    let mut sc = fig5_2();
    sc.duration_s = 2.0;
    let (a, ..) = episode(&sc, 7, DEFAULT_MAX_STEP_MM, pi_law());
    let (b, ..) = episode(&sc, 7, DEFAULT_MAX_STEP_MM, pi_law());
    assert_eq!(a, b);
    // an open-loop approach: the same motion under both seeds, only the sensed force differs
    let approach = |o: &Observation| o.xc_mm + 0.1;
    let (c, ..) = episode(&sc, 7, DEFAULT_MAX_STEP_MM, approach);
    let (d, ..) = episode(&sc, 8, DEFAULT_MAX_STEP_MM, approach);
    assert_eq!(c.len(), d.len());
    assert!(c.iter().zip(&d).all(|(x, y)| x.xc_mm == y.xc_mm));
    assert!(
        c.iter()
            .zip(&d)
            .any(|(x, y)| x.force_raw_n != y.force_raw_n),
        "the seed changes the noise"
    );
    let max_dx = c
        .iter()
        .zip(&d)
        .map(|(x, y)| (x.tool_mm - y.tool_mm).abs())
        .fold(0.0, f64::max);
    assert!(
        max_dx < 0.05,
        "the motion is the same to the noise: {max_dx} mm"
    );
}

/// The fault that ends an episode whose law is `law` (the cycle index → `XC` from the last),
/// and the index of the faulting cycle.
fn fault_of(max_step_mm: f64, law: impl Fn(usize, f64) -> f64) -> (FaultKind, f64, usize) {
    let mut sc = fig5_2();
    sc.duration_s = 14.0;
    let mut n = 0;
    let (obs, terminated, _) = episode(&sc, 1, max_step_mm, |o| {
        n += 1;
        law(n, o.xc_mm)
    });
    assert!(terminated);
    let (kind, value) = obs.last().unwrap().fault.unwrap();
    (kind, value, obs.len() - 1)
}

#[test]
fn bad_setpoints_terminate_with_their_fault() {
    let at_50 = |bad: fn(f64) -> f64| move |n: usize, x: f64| if n == 50 { bad(x) } else { x };
    let (kind, _, n) = fault_of(0.5, at_50(|_| f64::NAN));
    assert_eq!((kind, n), (FaultKind::Controller, 50));
    let (kind, speed, n) = fault_of(0.5, at_50(|x| x + 0.6));
    assert_eq!((kind, n), (FaultKind::SpeedLimit, 50));
    assert!((speed - 0.6 / 4.9e-3).abs() < 1e-3, "{speed} mm/s");
    // upwards at 0.45 mm per cycle until joint 3 leaves its range (the 1-DOF workspace)
    let (kind, _, _) = fault_of(0.5, |_, x| x - 0.45);
    assert_eq!(kind, FaultKind::JointLimit);
}

#[test]
fn other_kinds_and_missing_variants_are_refused() {
    let sc = Scenario::load("fig5_5").unwrap();
    let e = Stepper::reset(&sc, 0, 1, 0.5).unwrap_err().to_string();
    assert!(e.contains("firmware_1dof"), "{e}");
    let e = Stepper::reset(&fig5_2(), 9, 1, 0.5)
        .unwrap_err()
        .to_string();
    assert!(e.contains("variant 9"), "{e}");
}
