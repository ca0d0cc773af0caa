//! `[controller] leakage_per_s` and `integrator_limits`: parsed, validated with located
//! errors, off by default (the thesis), and carried into the firmware's MRAC axis configs.

use firmware::Command;
use mrac::{Bounds, Leakage};
use sim::error::SimError;
use sim::scenario::{AdaptiveRobustness, Scenario};

const FIG5_8: &str = include_str!("../scenarios/fig5_8.toml");
const DT_LINE: &str = "dt_s = 0.008333333333333333\n";

fn with(extra: &str) -> Result<Scenario, SimError> {
    let text = FIG5_8.replacen(DT_LINE, &format!("{DT_LINE}{extra}\n"), 1);
    assert_ne!(text, FIG5_8);
    Scenario::parse(&text, "robust.toml", "robust")
}

fn axes(sc: &Scenario) -> [mrac::AxisConfig; 3] {
    match sim::experiments::firmware_3axis::command(sc, &sc.variants[0]).unwrap() {
        Command::Force3Axis(c) => c.axes,
        other => panic!("{other:?}"),
    }
}

#[test]
fn default_is_the_thesis_law() {
    let sc = Scenario::parse(FIG5_8, "fig5_8.toml", "fig5_8").unwrap();
    assert_eq!(sc.robustness, AdaptiveRobustness::default());
    for a in axes(&sc) {
        assert_eq!(a.mrac.leakage(), Leakage::OFF);
        assert_eq!(a.mrac.kp_bounds_mm_per_n(), Bounds::UNBOUNDED);
    }
}

#[test]
fn leakage_and_limits_reach_the_firmware_axis_configs() {
    let sc =
        with("leakage_per_s = [0.0, 0.1, 0.2]\nintegrator_limits = [inf, 1e-3, 2e-5]").unwrap();
    let want = Leakage {
        f_per_s: 0.0,
        kp_per_s: 0.1,
        kd_per_s: 0.2,
    };
    assert_eq!(sc.robustness.leakage, want);
    for a in axes(&sc) {
        assert_eq!(a.mrac.leakage(), want);
        assert_eq!(a.mrac.f_bounds_mm(), Bounds::UNBOUNDED);
        assert_eq!(a.mrac.kp_bounds_mm_per_n(), Bounds::symmetric(1e-3));
        assert_eq!(a.mrac.kd_bounds_mm_s_per_n(), Bounds::symmetric(2e-5));
    }
    // the 1-DOF / chapter-4 builder too
    let ax = sim::experiments::chapter4_model::axis_config(&sc, &sc.variants[0]).unwrap();
    assert_eq!(ax.mrac.leakage(), want);
}

#[test]
fn bad_values_are_located_errors() {
    let line = FIG5_8
        .lines()
        .position(|l| l == DT_LINE.trim_end())
        .unwrap()
        + 2;
    for (extra, field) in [
        (
            "leakage_per_s = [0.0, -0.1, 0.1]",
            "controller.leakage_per_s",
        ),
        (
            "leakage_per_s = [0.0, nan, 0.1]",
            "controller.leakage_per_s",
        ),
        (
            "leakage_per_s = [0.0, 0.1, 1e4]",
            "controller.leakage_per_s",
        ),
        (
            "integrator_limits = [1.0, 0.0, 1.0]",
            "controller.integrator_limits",
        ),
        (
            "integrator_limits = [1.0, -1.0, nan]",
            "controller.integrator_limits",
        ),
    ] {
        match with(extra) {
            Err(SimError::Invalid {
                file,
                line: l,
                field: f,
                unit,
                ..
            }) => {
                assert_eq!(file, "robust.toml");
                assert_eq!(l, line, "{extra}");
                assert_eq!(f, field);
                assert!(unit.contains('/'), "{unit}");
            }
            other => panic!("{extra}: {other:?}"),
        }
    }
}

/// fig5_8 (9 s) with the soak's robust setting `sim::studies::soak::ROBUST` (σ = 0.1 1/s on kp, kd):
/// the figure's metrics barely change (measured: rms(e−em) +0.0003 N, steady-state error
/// +0.002 N, peak +0.004 N, settling one cycle, final f −0.0005 mm), while kp, kd end lower.
#[test]
fn fig5_8_metrics_barely_change_with_the_robust_setting() {
    let thesis = Scenario::load("fig5_8").unwrap();
    let mut robust = thesis.clone();
    robust.robustness = sim::studies::soak::ROBUST;
    let a = sim::experiments::run(&thesis, 1, &mut |_| {}).unwrap();
    let b = sim::experiments::run(&robust, 1, &mut |_| {}).unwrap();
    let (ma, mb) = (&a.variants[0].metrics, &b.variants[0].metrics);
    println!("thesis {ma:#?}\nrobust {mb:#?}");
    assert!((ma.rms_e_minus_em_n - mb.rms_e_minus_em_n).abs() < 0.01);
    assert!((ma.steady_state_error_n - mb.steady_state_error_n).abs() < 0.01);
    assert!((ma.peak_force_n - mb.peak_force_n).abs() < 0.05);
    let (sa, sb) = (ma.settling_time_s.unwrap(), mb.settling_time_s.unwrap());
    assert!((sa - sb).abs() < 0.05, "settling {sa} vs {sb}");
    assert!((ma.final_f_mm - mb.final_f_mm).abs() < 0.005);
    // the leakage does act: the adaptive gains end lower (and the runs are not identical)
    assert!(mb.final_kp_mm_per_n.abs() < 0.8 * ma.final_kp_mm_per_n.abs());
    assert!(mb.final_kd_mm_s_per_n.abs() < 0.8 * ma.final_kd_mm_s_per_n.abs());
}
