//! The §5.1 statements (Figs. 5.2–5.4) through the real firmware against the emulated PC and
//! the full plant. Forces are the plant's true contact force (N).

use sim::experiments::{RunResult, VariantResult, run};
use sim::scenario::Scenario;

fn go(name: &str) -> RunResult {
    let sc = Scenario::load(name).unwrap();
    run(&sc, sc.seed, &mut |_| {}).unwrap()
}

/// Mean and peak-to-peak of the contact force over `[t0, t1)`.
fn window(v: &VariantResult, t0: f64, t1: f64) -> (f64, f64) {
    let xs: Vec<f64> = v
        .rows
        .iter()
        .filter(|r| r.t_s >= t0 && r.t_s < t1)
        .map(|r| r.force_n)
        .collect();
    let mean = xs.iter().sum::<f64>() / xs.len() as f64;
    let (lo, hi) = xs
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    (mean, hi - lo)
}

/// Fig. 5.2: with both impedances the contact is made at the table (187 mm at 20 mm/s →
/// ≈ 9.35 s) and the force settles at Fr = 10 N; the stiffer impedance (1, 6.32, 10)
/// oscillates more around Fr than (1, 5, 3).
#[test]
fn fig5_2_both_impedances_reach_fr_the_stiffer_oscillates_more() {
    let r = go("fig5_2");
    let (a, b) = (&r.variants[0], &r.variants[1]);
    for v in [a, b] {
        let tc = v.metrics.contact_time_s.unwrap();
        assert!((tc - 187.0 / 20.0).abs() < 0.1, "contact at {tc}");
        let (mean, _) = window(v, 12.0, 14.0);
        assert!(
            (mean - 10.0).abs() < 0.4,
            "{}: mean {mean}",
            v.variant.label
        );
        assert!(v.metrics.settling_time_s.is_some());
    }
    let (_, pp_a) = window(a, 12.0, 14.0);
    let (_, pp_b) = window(b, 12.0, 14.0);
    assert!(pp_a > pp_b, "peak-to-peak {pp_a} vs {pp_b}");
}

/// Fig. 5.3: fast and slow reference models are both tracked to Fr; the slow model keeps the
/// force lower for longer after the impact.
#[test]
fn fig5_3_fast_and_slow_models_are_tracked() {
    let r = go("fig5_3");
    let (fast, slow) = (&r.variants[0], &r.variants[1]);
    for v in [fast, slow] {
        let (mean, _) = window(v, 12.5, 14.0);
        assert!((mean - 10.0).abs() < 0.5, "{}: {mean}", v.variant.label);
    }
    let tc = fast.metrics.contact_time_s.unwrap();
    let (mf, _) = window(fast, tc + 0.6, tc + 1.0);
    let (ms, _) = window(slow, tc + 0.6, tc + 1.0);
    assert!(ms < mf - 2.0, "slow {ms} vs fast {mf}");
}

/// Fig. 5.4: approaching at 40 mm/s gives a clearly larger impact impulse than at 20 mm/s;
/// once in stable contact the steps 10 → 5 → 12 N are tracked.
#[test]
fn fig5_4_faster_approach_larger_impact_then_fr_steps_are_tracked() {
    let r = go("fig5_4");
    let (slow, fast) = (&r.variants[0], &r.variants[1]);
    assert!(
        fast.metrics.peak_force_n > 1.5 * slow.metrics.peak_force_n,
        "{} vs {}",
        fast.metrics.peak_force_n,
        slow.metrics.peak_force_n
    );
    assert!(fast.metrics.impact_peak_n > 1.5 * slow.metrics.impact_peak_n);
    for v in [slow, fast] {
        let segs = &v.metrics.segments;
        assert_eq!(segs.len(), 3, "{}", v.variant.label);
        for (s, fr) in segs.iter().zip([10.0, 5.0, 12.0]) {
            assert_eq!(s.fr_n, fr);
            assert!(
                s.steady_state_error_n.abs() < 0.5,
                "{}: Fr {fr}: {}",
                v.variant.label,
                s.steady_state_error_n
            );
        }
        let (m5, _) = window(v, 16.0, 17.0);
        let (m12, _) = window(v, 19.0, 20.0);
        assert!(
            (m5 - 5.0).abs() < 0.5 && (m12 - 12.0).abs() < 0.5,
            "{m5} {m12}"
        );
    }
}

/// The printed (5.1) coefficients (DC gain 1.032) make the firmware regulate the filtered force
/// to Fr, so the true contact force settles 3 % below the run with the designed filter
/// (docs/errata/mrac.md §5).
#[test]
fn printed_5_1_filter_leaves_the_true_force_3_percent_low() {
    let text = sim::scenario::BUILTIN
        .iter()
        .find(|(n, _)| *n == "fig5_2")
        .unwrap()
        .1;
    let printed = text.replace("filter = \"designed\"", "filter = \"printed\"");
    let sc = Scenario::parse(&printed, "printed", "printed").unwrap();
    let r = run(&sc, 1, &mut |_| {}).unwrap();
    let designed = go("fig5_2");
    let (mp, _) = window(&r.variants[1], 11.0, 14.0);
    let (md, _) = window(&designed.variants[1], 11.0, 14.0);
    let ratio = md / mp;
    assert!(
        (ratio - 1.0323).abs() < 0.01,
        "designed {md} N / printed {mp} N = {ratio}"
    );
}
