//! Determinism and typed, located scenario errors.

use sim::SimError;
use sim::experiments::run;
use sim::scenario::{BUILTIN, Scenario};

#[test]
fn two_runs_are_bit_identical_and_the_seed_matters_with_noise() {
    let text = BUILTIN
        .iter()
        .find(|(n, _)| *n == "fig4_5")
        .unwrap()
        .1
        .replace(
            "dt_s = 0.000125\n",
            "dt_s = 0.001\nforce_noise_n_rms = 0.2\n",
        );
    let sc = Scenario::parse(&text, "noisy.toml", "noisy").unwrap();
    let a = run(&sc, 5, &mut |_| {}).unwrap();
    let b = run(&sc, 5, &mut |_| {}).unwrap();
    let c = run(&sc, 6, &mut |_| {}).unwrap();
    for (x, y) in a.variants.iter().zip(&b.variants) {
        assert_eq!(
            sim::experiments::trace::to_csv(&x.rows),
            sim::experiments::trace::to_csv(&y.rows)
        );
    }
    assert_eq!(a.metrics_json(), b.metrics_json());
    assert!(
        sim::experiments::trace::to_csv(&a.variants[1].rows)
            != sim::experiments::trace::to_csv(&c.variants[1].rows)
    );
}

#[test]
fn every_builtin_scenario_parses() {
    for (n, _) in BUILTIN {
        Scenario::load(n).unwrap();
    }
}

fn base() -> String {
    BUILTIN
        .iter()
        .find(|(n, _)| *n == "fig4_4")
        .unwrap()
        .1
        .to_owned()
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

#[test]
fn invalid_value_names_file_line_field_value_and_unit() {
    let text = base().replace("stiffness_n_per_mm = 64.0", "stiffness_n_per_mm = -3.0");
    let e = Scenario::parse(&text, "bad.toml", "bad").unwrap_err();
    match &e {
        SimError::Invalid {
            file,
            line,
            field,
            value,
            unit,
            ..
        } => {
            assert_eq!(file, "bad.toml");
            assert_eq!(*line, line_of(&text, "stiffness_n_per_mm"));
            assert_eq!(field, "surface.stiffness_n_per_mm");
            assert_eq!(value, "-3");
            assert_eq!(*unit, "N/mm");
        }
        other => panic!("wrong error {other:?}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("bad.toml:") && msg.contains("N/mm") && msg.contains("-3"),
        "{msg}"
    );
}

#[test]
fn unknown_field_and_wrong_type_are_parse_errors_with_a_line() {
    let text = base().replace("zeta = 1.0", "zeta = 1.0\nzetta = 2.0");
    match Scenario::parse(&text, "typo.toml", "typo").unwrap_err() {
        SimError::Parse { line, message, .. } => {
            assert_eq!(line, line_of(&text, "zetta"));
            assert!(message.contains("zetta"), "{message}");
        }
        other => panic!("wrong error {other:?}"),
    }
    let text = base().replace("dt_s = 0.000125", "dt_s = \"fast\"");
    match Scenario::parse(&text, "type.toml", "type").unwrap_err() {
        SimError::Parse { line, .. } => assert_eq!(line, line_of(&text, "dt_s = \"fast\"")),
        other => panic!("wrong error {other:?}"),
    }
}

#[test]
fn cross_field_rules_are_checked() {
    let text = base().replace("plant_dt_s = 0.000025", "plant_dt_s = 0.00003");
    assert!(
        matches!(Scenario::parse(&text, "f", "f"), Err(SimError::Invalid { ref field, .. }) if field == "joint.plant_dt_s")
    );
    let text = base().replace("position_mm = 30.0", "position_mm = 10.0");
    assert!(
        matches!(Scenario::parse(&text, "f", "f"), Err(SimError::Invalid { ref field, .. }) if field == "surface.position_mm")
    );
    // (3.31): wp/wd = 2.5 < 2ζω must hold; ζ = 1, ω = 1 violates it → rejected by mrac at run
    let text = base().replace("omega_rad_s = 20.0", "omega_rad_s = 1.0");
    let sc = Scenario::parse(&text, "f", "f").unwrap();
    assert!(matches!(
        run(&sc, 1, &mut |_| {}),
        Err(SimError::Config { .. })
    ));
    assert!(matches!(
        Scenario::load("no_such_scenario"),
        Err(SimError::UnknownScenario { .. })
    ));
}

#[test]
fn firmware_twin_runs_are_bit_identical_and_seeded() {
    let sc = Scenario::load("fig5_2").unwrap();
    let mut one = sc.clone();
    one.variants.truncate(1);
    one.duration_s = 10.0;
    let a = run(&one, 4, &mut |_| {}).unwrap();
    let b = run(&one, 4, &mut |_| {}).unwrap();
    let c = run(&one, 5, &mut |_| {}).unwrap();
    let csv =
        |r: &sim::experiments::RunResult| sim::experiments::trace::to_csv(&r.variants[0].rows);
    assert!(csv(&a) == csv(&b));
    // the JR3 noise stream depends on the seed
    assert!(csv(&a) != csv(&c));
    let text = BUILTIN
        .iter()
        .find(|(n, _)| *n == "fig5_2")
        .unwrap()
        .1
        .replace("start_mm = 0.0", "start_mm = 5.0");
    assert!(
        matches!(Scenario::parse(&text, "f", "f"), Err(SimError::Invalid { ref field, .. }) if field == "approach.start_mm")
    );
}
