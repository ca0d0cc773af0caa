//! The thesis's statements about Figs. 4.4–4.10 as assertions on the metrics of the shipped
//! scenarios. Where the twin shows something else, the test asserts what it shows and
//! `crates/sim/README.md` ("Reproduction") says why.

use sim::experiments::metrics::Metrics;
use sim::experiments::{RunResult, run};
use sim::scenario::Scenario;

fn go(name: &str) -> RunResult {
    let sc = Scenario::load(name).unwrap();
    run(&sc, sc.seed, &mut |_| {}).unwrap()
}

fn m(r: &RunResult, i: usize) -> &Metrics {
    &r.variants[i].metrics
}

/// Fig. 4.4: em starts at Fr at contact and decays to 0 along (3.10) (ζ = 1, ω = 20 rad/s:
/// em(t) = Fr (1 + ωt) e^{−ωt}).
#[test]
fn fig4_4_em_decays_from_fr_to_zero_after_contact() {
    let r = go("fig4_4");
    let rows = &r.variants[0].rows;
    let ci = rows.iter().position(|x| x.in_contact).unwrap();
    assert!((rows[ci].em_n - 10.0).abs() < 1e-9, "em starts at Fr");
    for x in &rows[..ci] {
        assert!((x.em_n - x.e_n).abs() < 1e-12, "free motion: em = e");
    }
    let t0 = rows[ci].t_s;
    for x in rows[ci..].iter().step_by(20) {
        let t = x.t_s - t0;
        let expect = 10.0 * (1.0 + 20.0 * t) * (-20.0 * t).exp();
        assert!(
            (x.em_n - expect).abs() < 1e-6,
            "t {t}: em {} vs {expect}",
            x.em_n
        );
    }
    assert!(rows.last().unwrap().em_n.abs() < 1e-3);
}

/// Fig. 4.5 + (3.7): with an ideal joint the force follows Fr − em (no impact impulse) and f
/// converges to xE + Fr/kE; with the joint model an impact impulse appears and grows with the
/// approach speed, then the force settles at Fr.
#[test]
fn fig4_5_ideal_joint_follows_the_model_joint_model_has_a_growing_impact_peak() {
    let r = go("fig4_5");
    let expect_f = r.scenario.expected_f_mm();
    let (ideal, slow, fast) = (m(&r, 0), m(&r, 1), m(&r, 2));
    assert!(ideal.impact_peak_n < 2.0, "ideal: {}", ideal.impact_peak_n);
    assert!(
        ideal.rms_e_minus_em_n < 0.5,
        "ideal: {}",
        ideal.rms_e_minus_em_n
    );
    assert!(ideal.overshoot_pct < 8.0);
    assert!(
        (ideal.final_f_mm - expect_f).abs() < 0.01,
        "{} vs {expect_f}",
        ideal.final_f_mm
    );
    assert!(ideal.steady_state_error_n.abs() < 0.05);
    assert!(!ideal.contact_lost);
    // the joint model adds an impulse, larger at 40 mm/s than at 20 mm/s
    assert!(
        slow.impact_peak_n > 5.0 * ideal.impact_peak_n,
        "{}",
        slow.impact_peak_n
    );
    assert!(
        fast.impact_peak_n > 1.5 * slow.impact_peak_n,
        "{} vs {}",
        fast.impact_peak_n,
        slow.impact_peak_n
    );
    assert!(fast.peak_force_n > slow.peak_force_n);
    // ... and then settles at Fr with f at (3.7)
    for x in [slow, fast] {
        assert!(
            x.settling_time_s.is_some_and(|t| t < 1.6),
            "{:?}",
            x.settling_time_s
        );
        assert!(
            x.steady_state_error_n.abs() < 0.3,
            "{}",
            x.steady_state_error_n
        );
        assert!((x.final_f_mm - expect_f).abs() < 0.05, "{}", x.final_f_mm);
    }
    // the impulse lifts the tool off the surface: briefly (< 20 ms) at 20 mm/s, for much
    // longer at 40 mm/s (the thesis's warning that fast approaches can lose contact)
    let lift_off_s = |i: usize| {
        let v = &r.variants[i];
        let t0 = v.metrics.contact_time_s.unwrap();
        let n = v
            .rows
            .iter()
            .filter(|x| x.t_s > t0 && x.force_n <= 0.0)
            .count();
        n as f64 * r.scenario.controller_dt_s
    };
    let (l20, l40) = (lift_off_s(1), lift_off_s(2));
    assert!(l20 < 0.02, "lift-off at 20 mm/s {l20} s");
    assert!(
        l40 > 0.05 && l40 > 3.0 * l20,
        "lift-off at 40 mm/s {l40} s vs {l20} s"
    );
}

/// Fig. 4.6: e follows em (small RMS of e − em once the impact transient has passed) and the
/// derivatives agree in the tail.
#[test]
fn fig4_6_force_error_tracks_its_model_after_the_impact() {
    let r = go("fig4_6");
    let rows = &r.variants[0].rows;
    let ci = rows.iter().position(|x| x.in_contact).unwrap();
    let tail: Vec<_> = rows.iter().filter(|x| x.t_s > rows[ci].t_s + 0.7).collect();
    let rms =
        (tail.iter().map(|x| (x.e_n - x.em_n).powi(2)).sum::<f64>() / tail.len() as f64).sqrt();
    assert!(rms < 0.5, "rms(e − em) after the transient {rms}");
    let rms_d = (tail
        .iter()
        .map(|x| (x.e_dot_n_s - x.em_dot_n_s).powi(2))
        .sum::<f64>()
        / tail.len() as f64)
        .sqrt();
    assert!(rms_d < 5.0, "rms(ė − ėm) {rms_d}");
}

/// Fig. 4.7: f converges to xE + Fr/kE (3.7), kp and kd stay small and finite.
#[test]
fn fig4_7_f_converges_to_xe_plus_fr_over_ke() {
    let r = go("fig4_7");
    let x = m(&r, 0);
    assert!(
        (x.final_f_mm - r.scenario.expected_f_mm()).abs() < 0.01,
        "{}",
        x.final_f_mm
    );
    assert!(x.final_kp_mm_per_n.abs() < 0.01 && x.final_kd_mm_s_per_n.abs() < 0.01);
    assert!(x.steady_state_error_n.abs() < 0.1);
}

/// Fig. 4.8: Xm follows Xr in free motion, stops near the surface in contact (Xm → xE + Fr/kE).
#[test]
fn fig4_8_position_follows_the_reference_and_stops_at_the_surface() {
    let r = go("fig4_8");
    let rows = &r.variants[0].rows;
    let last = rows.last().unwrap();
    assert!(
        (last.xm_mm - r.scenario.expected_f_mm()).abs() < 0.01,
        "{}",
        last.xm_mm
    );
    let free: Vec<_> = rows
        .iter()
        .filter(|x| !x.in_contact && x.t_s > 0.2)
        .collect();
    // the position loop lags by about v/Kv = 20/50 = 0.4 mm
    for x in free {
        assert!(
            (x.xr_mm - x.xm_mm) > 0.3 && (x.xr_mm - x.xm_mm) < 0.5,
            "{}",
            x.xr_mm - x.xm_mm
        );
    }
}

/// Fig. 4.9: both the fast and the slow reference model are tracked (the force reaches Fr
/// along each model; the slow one leaves the force lower for longer).
#[test]
fn fig4_9_fast_and_slow_reference_models_are_both_tracked() {
    let r = go("fig4_9");
    let (fast, slow) = (&r.variants[0], &r.variants[1]);
    for v in [fast, slow] {
        assert!(
            v.metrics.steady_state_error_n.abs() < 0.5,
            "{}: {}",
            v.variant.label,
            v.metrics.steady_state_error_n
        );
        assert!((v.metrics.final_f_mm - r.scenario.expected_f_mm()).abs() < 0.05);
    }
    // half a second after contact: fast model force ≈ Fr, slow ≈ Fr − em (well below Fr)
    let at = |v: &sim::experiments::VariantResult, dt: f64| {
        let t0 = v.metrics.contact_time_s.unwrap();
        *v.rows.iter().find(|x| x.t_s >= t0 + dt).unwrap()
    };
    let (f, s) = (at(fast, 0.5), at(slow, 0.5));
    assert!((f.force_n - 10.0).abs() < 1.2, "fast {}", f.force_n);
    assert!(
        s.force_n < 8.0 && (s.force_n - s.fr_minus_em_n).abs() < 2.0,
        "slow {} vs {}",
        s.force_n,
        s.fr_minus_em_n
    );
    // tracking of the course after the impact: rms over the last 1.5 s
    for v in [fast, slow] {
        let tail: Vec<_> = v.rows.iter().filter(|x| x.t_s > 1.5).collect();
        let rms = (tail
            .iter()
            .map(|x| (x.force_n - x.fr_minus_em_n).powi(2))
            .sum::<f64>()
            / tail.len() as f64)
            .sqrt();
        assert!(rms < 0.6, "{}: {rms}", v.variant.label);
    }
}

/// Fig. 4.10: the thesis says the stiffer impedance (1, 7, 11) oscillates more around Fr than
/// the compliant (1, 5, 9). With the twin's joint model both settle; the stiffer one settles
/// faster and its force stays closer to Fr (README "Reproduction": not reproduced, why).
#[test]
fn fig4_10_stiff_and_compliant_impedance_both_settle() {
    let r = go("fig4_10");
    let (stiff, soft) = (m(&r, 0), m(&r, 1));
    for x in [stiff, soft] {
        assert!(x.settling_time_s.is_some());
        assert!(x.steady_state_error_n.abs() < 0.2);
    }
    assert!(stiff.settling_time_s < soft.settling_time_s);
}
