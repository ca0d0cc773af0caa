//! §5.2 (Figs. 5.5–5.10): the real firmware in mode `Force3Axis` / `PidForce` against the twin
//! with a flat or 3° tilted wooden table (Coulomb μ = 0.5 with a 25 N/mm stick spring, see the
//! scenario files and docs/errata/sim.md §7–§8). Every number compared here comes from the
//! scenario (μ, Fn, tilt, speeds) or is a bound stated in the thesis's words.

use sim::experiments::metrics::Metrics3;
use sim::experiments::{RunResult, run};
use sim::scenario::{ForceLaw, Scenario};

fn go(name: &str) -> RunResult {
    let sc = Scenario::load(name).unwrap();
    run(&sc, 1, &mut |_| {}).unwrap()
}

fn m3(r: &RunResult, i: usize) -> &Metrics3 {
    r.variants[i].metrics.three_axis.as_ref().unwrap()
}

#[test]
fn fig5_5_contact_force_held_while_sliding_and_friction_along_y() {
    let r = go("fig5_5");
    let m = m3(&r, 0);
    let sc = &r.scenario;
    println!("{m:#?}");
    // contact at the 20 mm/s approach after the 5 mm gap
    let tc = m.contact_time_s.expect("contact reached");
    assert!((tc - 5.0 / 20.0).abs() < 0.1, "contact at {tc} s");
    // |Fz − 40| small while sliding (the firmware convention: pressing is F_z < 0)
    assert!(m.mean_error_sliding_n[2].abs() < 0.5, "{m:?}");
    assert!(m.max_abs_error_sliding_n[2] < 3.0, "{m:?}");
    // the slide ran at the commanded speed along +y
    let v = m.mean_velocity_sliding_mm_s;
    assert!(v[1] > 80.0 && v[0].abs() < 5.0, "{v:?}");
    // friction: a y force (the tool drags the table along the motion, so the force on the tool
    // is opposite to the motion) of about μ·Fn = 20 N (plus viscous 0.002·100 = 0.2 N)
    let mu_fn = sc.friction_coefficient * 40.0;
    let fy = m.mean_force_sliding_n[1];
    assert!(
        fy * v[1] > 0.0,
        "force on the table along the motion: {fy} N"
    );
    assert!(
        fy > 0.6 * mu_fn && fy < 1.1 * mu_fn + 0.5,
        "Fy {fy} N vs μFn {mu_fn} N"
    );
    // no lateral force along x beyond the settling wobble
    assert!(m.mean_force_sliding_n[0].abs() < 2.0);
}

#[test]
fn fig5_6_three_components_reach_their_references_without_slip() {
    let r = go("fig5_6");
    let m = m3(&r, 0);
    println!("{m:#?}");
    let want = [10.0, 10.0, -40.0];
    for (k, (got, want)) in m.mean_force_final_n.iter().zip(want).enumerate() {
        assert!((got - want).abs() < 1.0, "axis {k}: {got} N vs {want} N");
    }
    // |Fxy| = 14.1 N < μ Fn = 20 N: the tool sticks; it moves only by the stick spring's
    // deflection 14.1 N / 25 N/mm = 0.57 mm (plus the impact wobble), and no longer creeps
    let elastic = 200f64.sqrt() / r.scenario.stick_stiffness_n_per_mm;
    assert!(m.slip_mm < elastic + 0.3, "slip {} mm", m.slip_mm);
    assert!(
        m.final_lateral_speed_mm_s < 0.1,
        "{}",
        m.final_lateral_speed_mm_s
    );
}

#[test]
fn fig5_7_z_corrected_on_the_tilted_table_error_while_sliding_decays_after() {
    let r = go("fig5_7");
    let m = m3(&r, 0);
    println!("{m:#?}");
    let axes = &r.variants[0].axes;
    let (p0, p1) = (m.path_start_s.unwrap(), m.path_end_s.unwrap());
    let at = |t: f64| axes.iter().find(|a| a.t_s >= t).unwrap();
    // z corrected: the tool climbs the 3° slope over the 60 mm slide by 60·tan 3° = 3.14 mm
    let rise = at(p1).plant_x_mm[2] - at(p0).plant_x_mm[2];
    let slope = 60.0 * 3f64.to_radians().tan();
    assert!(
        (rise - slope).abs() < 0.2 * slope,
        "rise {rise} mm vs {slope} mm"
    );
    // while sliding uphill the force error is not zero (pressing harder: Fr − F > 0) ...
    let e_slide = m.mean_error_sliding_n[2];
    assert!(e_slide > 1.0, "sliding error {e_slide} N");
    // ... and it decays once sliding stops: 40 N is reached
    let e_end = m.mean_error_final_n[2];
    assert!(
        e_end.abs() < 0.6 && e_end.abs() < 0.5 * e_slide,
        "final {e_end} N"
    );
}

#[test]
fn fig5_8_circle_path_deviates_in_the_direction_of_the_friction_forces() {
    let r = go("fig5_8");
    let m = m3(&r, 0);
    println!("{m:#?}");
    // the circle gains are the scenario's
    let g = r.scenario.task.unwrap().gains;
    assert!((g.a1 - 0.041).abs() < 1e-12 && (g.c2 - 1e-10).abs() < 1e-20);
    // a visible deviation from the commanded circle ...
    assert!(
        m.path_deviation_rms_mm > 0.5 && m.path_deviation_max_mm < 10.0,
        "{m:?}"
    );
    // ... pointing where the table's friction force on the tool points
    assert!(m.path_deviation_cos_friction > 0.5, "{m:?}");
    assert!(m.correction_cos_friction > 0.7, "{m:?}");
    // the normal force is still regulated while circling
    assert!(m.mean_error_sliding_n[2].abs() < 1.5, "{m:?}");
}

#[test]
fn fig5_10_pid_overshoots_more_than_adaptive_and_keeps_oscillating() {
    let r = go("fig5_10");
    assert_eq!(r.variants[0].variant.law, ForceLaw::Pid);
    assert_eq!(r.variants[1].variant.law, ForceLaw::Adaptive);
    let (pid, ad) = (&r.variants[0].metrics, &r.variants[1].metrics);
    let (p3, a3) = (m3(&r, 0), m3(&r, 1));
    println!(
        "PID overshoot {:.1} % p-p {:.2} N; adaptive {:.1} % p-p {:.2} N",
        pid.overshoot_pct, p3.fz_peak_to_peak_final_n, ad.overshoot_pct, a3.fz_peak_to_peak_final_n
    );
    assert!(pid.overshoot_pct > ad.overshoot_pct + 50.0);
    // keeps oscillating in the last third of the run, the adaptive one does not
    assert!(p3.fz_peak_to_peak_final_n > 20.0);
    assert!(p3.fz_peak_to_peak_final_n > 5.0 * a3.fz_peak_to_peak_final_n);
    assert!(a3.mean_error_final_n[2].abs() < 0.5);
}

fn pid_only(mut sc: Scenario, pid: [f64; 5]) -> Scenario {
    sc.variants.retain(|v| v.law == ForceLaw::Pid);
    let mut t = sc.task.unwrap();
    t.pid = pid;
    sc.task = Some(t);
    sc
}

#[test]
fn fig5_10_pid_gains_are_fine_on_a_soft_surface() {
    // "the PID is fine on soft surfaces": the same gains, 1 N/mm, 10 N
    let base = Scenario::load("fig5_10").unwrap();
    let pid = base.task.unwrap().pid;
    let mut sc = pid_only(base, pid);
    sc.surface_stiffness_n_per_mm = 1.0;
    let mut t = sc.task.unwrap();
    t.reference_n = [0.0, 0.0, -10.0];
    sc.task = Some(t);
    sc.duration_s = 8.0;
    let r = run(&sc, 1, &mut |_| {}).unwrap();
    let m = m3(&r, 0);
    println!(
        "soft: {m:?} overshoot {}",
        r.variants[0].metrics.overshoot_pct
    );
    assert!(m.mean_error_final_n[2].abs() < 0.5);
    assert!(m.fz_peak_to_peak_final_n < 1.5);
}

#[test]
fn fig5_10_half_pid_gains_settle_on_the_hard_table() {
    // the oscillation is a loop-gain effect (kp·kE past the margin): half the gains settle
    let sc = pid_only(
        Scenario::load("fig5_10").unwrap(),
        [0.05, 0.5, 0.0, 50.0, 0.0],
    );
    let r = run(&sc, 1, &mut |_| {}).unwrap();
    let m = m3(&r, 0);
    println!(
        "half: {m:?} overshoot {}",
        r.variants[0].metrics.overshoot_pct
    );
    assert!(m.fz_peak_to_peak_final_n < 3.0);
    assert!(m.mean_error_final_n[2].abs() < 0.5);
}

#[test]
fn three_axis_outputs_are_written() {
    let r = go("fig5_6");
    let dir = std::env::temp_dir().join(format!("sim-3axis-{}", std::process::id()));
    let files = r.write(&dir).unwrap();
    for f in [
        "metrics.json",
        "force_xyz.png",
        "position_xyz.png",
        "path_xy.png",
    ] {
        assert!(files.iter().any(|p| p.ends_with(f)), "{f} in {files:?}");
    }
    let json = std::fs::read_to_string(dir.join("metrics.json")).unwrap();
    assert!(json.contains("\"three_axis\"") && json.contains("slip_mm"));
    assert!(json.contains("\"law\": \"adaptive\""), "{json}");
    let csv = std::fs::read_to_string(dir.join("axes_0_run.csv")).unwrap();
    assert!(csv.starts_with(sim::experiments::trace::CSV3_HEADER));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn task_table_errors_are_located() {
    let text = sim::scenario::BUILTIN
        .iter()
        .find(|(n, _)| *n == "fig5_5")
        .unwrap()
        .1;
    let bad = text.replace("path_speed_mm_s = 100.0", "path_speed_mm_s = -3.0");
    let e = Scenario::parse(&bad, "x.toml", "x")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("task.path_speed_mm_s") && e.contains("-3"),
        "{e}"
    );
    let bad = text.replace(
        "reference_n = [0.0, 0.0, -40.0]",
        "reference_n = [0.0, 0.0, -400.0]",
    );
    let e = Scenario::parse(&bad, "x.toml", "x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("task.reference_n"), "{e}");
    let bad = text.replace("[task]", "[task]\nbogus = 1");
    assert!(Scenario::parse(&bad, "x.toml", "x").is_err());
    let bad = text.replace("kind = \"firmware_3axis\"", "kind = \"firmware_1dof\"");
    let e = Scenario::parse(&bad, "x.toml", "x")
        .unwrap_err()
        .to_string();
    // the first 3-axis-only field of the file is named, located, with the kind that uses it
    assert!(
        e.starts_with("x.toml:") && e.contains("is not used by firmware_1dof scenarios"),
        "{e}"
    );
    assert!(e.contains("used by firmware_3axis scenarios only"), "{e}");
}
