//! Choice of the default step sizes: halving them changes every metric by < 0.5 %.
//! (Settling time is a threshold-crossing time and jumps with the sample grid; it is not
//! compared.)
//!
//! * chapter 4: controller period 0.125 ms and joint-model step 25 µs (1 ms → 0.5 ms changes
//!   the joint model's impact peak by 0.7 %, 0.5 → 0.25 ms by 1.7 %; the thesis's controller
//!   was a continuous SIMULINK model, so its period is a step size here);
//! * the twin: plant tick 50 µs (the firmware's 4.9 ms cycle is part of the experiment, not a
//!   step size), at the fixed 2 kHz mechanics rate (JR3 noise drawn at the same instants).

use sim::experiments::metrics::Metrics;
use sim::experiments::run;
use sim::scenario::{BUILTIN, Scenario};

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale
}

fn compare(name: &str, a: &Metrics, b: &Metrics, fr: f64, tol: f64) {
    let pairs = [
        (
            "contact_time_s",
            a.contact_time_s.unwrap(),
            b.contact_time_s.unwrap(),
            a.contact_time_s.unwrap(),
        ),
        (
            "peak_force_n",
            a.peak_force_n,
            b.peak_force_n,
            a.peak_force_n,
        ),
        (
            "impact_peak_n",
            a.impact_peak_n,
            b.impact_peak_n,
            a.impact_peak_n,
        ),
        // overshoot is a percentage of Fr: its change is judged in percent of Fr
        ("overshoot_pct", a.overshoot_pct, b.overshoot_pct, 100.0),
        // errors and RMS values relative to the reference force they are errors of
        (
            "steady_state_error_n",
            a.steady_state_error_n,
            b.steady_state_error_n,
            fr,
        ),
        (
            "rms_e_minus_em_n",
            a.rms_e_minus_em_n,
            b.rms_e_minus_em_n,
            fr,
        ),
        ("final_f_mm", a.final_f_mm, b.final_f_mm, a.final_f_mm),
    ];
    for (field, x, y, s) in pairs {
        if field == "impact_peak_n" && a.impact_peak_n < 2.0 {
            // ideal joint: no impulse; the value is the force of the first sample above the
            // 1 N contact threshold, a sampling artefact bounded by kE·v·dt (0.16 N here)
            assert!((x - y).abs() < 0.2, "{name}: {field} {x} vs {y}");
            continue;
        }
        let r = rel(x, y, s);
        println!("{name}: {field}: {x} vs {y} ({:.3} %)", 100.0 * r);
        assert!(
            r < tol,
            "{name}: {field} changed by {:.3} % on halving",
            100.0 * r
        );
    }
}

#[test]
fn chapter4_default_steps_are_converged() {
    let text = BUILTIN.iter().find(|(n, _)| *n == "fig4_5").unwrap().1;
    let a = Scenario::parse(text, "fig4_5", "fig4_5").unwrap();
    let half = text
        .replace("dt_s = 0.000125", "dt_s = 0.0000625")
        .replace("plant_dt_s = 0.000025", "plant_dt_s = 0.0000125");
    let b = Scenario::parse(&half, "half", "half").unwrap();
    let ra = run(&a, 1, &mut |_| {}).unwrap();
    let rb = run(&b, 1, &mut |_| {}).unwrap();
    for (x, y) in ra.variants.iter().zip(&rb.variants) {
        compare(&x.variant.label, &x.metrics, &y.metrics, 10.0, 0.005);
    }
}

#[test]
fn twin_default_tick_is_converged() {
    let text = BUILTIN.iter().find(|(n, _)| *n == "fig5_4").unwrap().1;
    let a = Scenario::parse(text, "fig5_4", "fig5_4").unwrap();
    let half = text.replace("plant_dt_s = 0.00005", "plant_dt_s = 0.000025");
    let b = Scenario::parse(&half, "half", "half").unwrap();
    let ra = run(&a, 1, &mut |_| {}).unwrap();
    let rb = run(&b, 1, &mut |_| {}).unwrap();
    for (x, y) in ra.variants.iter().zip(&rb.variants) {
        compare(&x.variant.label, &x.metrics, &y.metrics, 10.0, 0.005);
    }
}
