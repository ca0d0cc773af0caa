//! Impact compensation on the twin (beyond the thesis): where the plain §5.1 firmware scheme
//! loses contact as the approach speed rises, the calibrated compensator, its scenario table,
//! and the measured (negative) result, pinned so that a change of it is noticed (see
//! docs/errata/sim.md, "Impact compensation").
//!
//! The table is shortened to 20 mm below the start (the approach speed, not its length,
//! decides the impact; `cargo run --release -p sim --example impact_series` runs the full
//! 187 mm series).

use sim::scenario::Scenario;
use sim::studies::impact::{calibrate, run_at_speed};
use twin::robot::RobotFile;

fn scenario() -> Scenario {
    let mut sc = Scenario::load("fig5_2").unwrap();
    sc.surface_mm = 20.0;
    sc
}

#[test]
fn plain_scheme_keeps_contact_at_25_and_bounces_at_30_mm_s() {
    let (sc, robot) = (scenario(), RobotFile::irb6().unwrap());
    let (r20, _) = run_at_speed(&sc, 20.0, None, &robot, 1).unwrap();
    let (r25, _) = run_at_speed(&sc, 25.0, None, &robot, 1).unwrap();
    let (r30, _) = run_at_speed(&sc, 30.0, None, &robot, 1).unwrap();
    assert!(r20.kept_contact() && r25.kept_contact(), "{r20:?} {r25:?}");
    assert!(!r30.kept_contact() && r30.lost_s > 0.02, "{r30:?}");
    // the impact peak grows with the approach speed (Fig. 4.5 / 5.4)
    assert!(r20.peak_force_n < r25.peak_force_n && r25.peak_force_n < r30.peak_force_n);
    assert!(
        r20.peak_force_n > 15.0,
        "fR = 10 N, peak {}",
        r20.peak_force_n
    );
}

/// A compensator with zero gain is wired through the firmware but subtracts nothing: every
/// row is bit-identical to the plain (thesis) run.
#[test]
fn compensation_with_zero_gain_is_bit_identical_through_the_firmware() {
    let (sc, robot) = (scenario(), RobotFile::irb6().unwrap());
    let m = mrac::ImpactModel {
        b: [0.05, 0.0, 0.0],
        a: [-0.9, 0.0],
    };
    let zero = mrac::ImpactConfig::new(m, 0.5, 0.2, 0.0).unwrap();
    let (_, plain) = run_at_speed(&sc, 30.0, None, &robot, 1).unwrap();
    let (_, off) = run_at_speed(&sc, 30.0, Some(zero), &robot, 1).unwrap();
    assert_eq!(plain.len(), off.len());
    for (a, b) in plain.iter().zip(&off) {
        assert_eq!(a.force_n.to_bits(), b.force_n.to_bits());
        assert_eq!(a.f_mm.to_bits(), b.f_mm.to_bits());
        assert_eq!(a.xc_mm.to_bits(), b.xc_mm.to_bits());
    }
}

/// The calibrated compensator (plain runs at 10 and 20 mm/s, ARX(2, 3, 0) impulse model) runs
/// and changes the force the law sees only after contact, but in the twin it does NOT keep
/// contact at 30 mm/s and it raises the impact peak: the adaptive law's early retraction is
/// what limits the peak, and removing the impact from its input delays that retraction.
/// This pins the measured result recorded in docs/errata/sim.md.
#[test]
fn calibrated_compensation_result_at_the_bounce_speed() {
    let (sc, robot) = (scenario(), RobotFile::irb6().unwrap());
    let cal = calibrate(&sc, 10.0, 20.0, 0.5, &robot, 1).unwrap();
    assert!(cal.model.is_stable());
    // the fit reproduces the measured speed-proportional transient's first sample exactly
    // (b0 is a free parameter of the impulse fit) and its overall course
    assert!((cal.model_per_mm_s[0] - cal.measured_per_mm_s[0]).abs() < 1e-9);
    let peak_meas = cal.measured_per_mm_s.iter().copied().fold(0.0, f64::max);
    assert!(peak_meas > 0.2, "transient {peak_meas} N per mm/s");
    let cfg = mrac::ImpactConfig::new(cal.model, 0.5, 0.2, 1.0).unwrap();
    let (plain, rp) = run_at_speed(&sc, 30.0, None, &robot, 1).unwrap();
    let (comp, rc) = run_at_speed(&sc, 30.0, Some(cfg), &robot, 1).unwrap();
    let c = rp.iter().position(|r| r.in_contact).unwrap();
    assert_eq!(c, rc.iter().position(|r| r.in_contact).unwrap());
    for k in 0..=c {
        assert_eq!(
            rp[k].e_n.to_bits(),
            rc[k].e_n.to_bits(),
            "before contact, k {k}"
        );
    }
    let max_diff = (c + 1..c + 100)
        .map(|k| (rp[k].e_n - rc[k].e_n).abs())
        .fold(0.0, f64::max);
    assert!(
        max_diff > 1.0,
        "the compensator changed e by at most {max_diff} N"
    );
    // the measured result (negative): no contact kept, no peak reduction
    assert!(!comp.kept_contact(), "{comp:?}");
    assert!(comp.lost_s >= plain.lost_s, "{comp:?} vs {plain:?}");
    assert!(
        comp.peak_force_n >= plain.peak_force_n,
        "{comp:?} vs {plain:?}"
    );
    for r in &rc {
        assert!(r.xc_mm.is_finite() && r.force_n.is_finite());
    }
    // the series plot
    let (p25, _) = run_at_speed(&sc, 25.0, None, &robot, 1).unwrap();
    let (c25, _) = run_at_speed(&sc, 25.0, Some(cfg), &robot, 1).unwrap();
    let png = std::env::temp_dir().join(format!("irb6-impact-{}.png", std::process::id()));
    sim::studies::impact::plot_series(&[(p25, c25), (plain, comp)], &png).unwrap();
    let len = std::fs::metadata(&png).unwrap().len();
    assert!(len > 10_000, "{len} bytes");
    let _ = std::fs::remove_file(&png);
}

#[test]
fn impact_table_in_a_scenario() {
    let base = sim::scenario::BUILTIN
        .iter()
        .find(|(n, _)| *n == "fig5_2")
        .unwrap()
        .1;
    let good = format!(
        "{base}\n[impact]\nb = [0.05, 0.01, 0.0]\na = [-1.6, 0.7]\nwindow_s = 0.4\nfade_s = 0.1\n"
    );
    let sc = Scenario::parse(&good, "t.toml", "t").unwrap();
    let ic = sc.impact.unwrap();
    assert_eq!(ic.model().a, [-1.6, 0.7]);
    assert!((ic.gain() - 1.0).abs() < 1e-15);
    assert!(Scenario::load("fig5_2").unwrap().impact.is_none());
    let unstable =
        format!("{base}\n[impact]\nb = [0.05, 0.01, 0.0]\na = [-2.0, 1.0]\nwindow_s = 0.4\n");
    let e = Scenario::parse(&unstable, "t.toml", "t")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("impact") && e.contains("unit circle") && e.contains("t.toml:"),
        "{e}"
    );
    let fade = format!(
        "{base}\n[impact]\nb = [0.05, 0.01, 0.0]\na = [-1.6, 0.7]\nwindow_s = 0.4\nfade_s = 0.5\n"
    );
    let e = Scenario::parse(&fade, "t.toml", "t")
        .unwrap_err()
        .to_string();
    assert!(e.contains("fade_s"), "{e}");
    let chapter4 = sim::scenario::BUILTIN
        .iter()
        .find(|(n, _)| *n == "fig4_5")
        .unwrap()
        .1;
    let wrong_kind =
        format!("{chapter4}\n[impact]\nb = [0.05, 0.01, 0.0]\na = [-1.6, 0.7]\nwindow_s = 0.4\n");
    let e = Scenario::parse(&wrong_kind, "t.toml", "t")
        .unwrap_err()
        .to_string();
    assert!(e.contains("firmware_1dof"), "{e}");
}
