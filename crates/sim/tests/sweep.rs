//! `sim::studies::sweep` and `sim sweep`: reproducibility, parallel == serial, failed runs as rows, an
//! analytic relation over a grid, and the CLI writing its files.

use std::process::Command;

use sim::studies::sweep::{Goal, Mode, ParamValues, SweepSpec};

/// fig4_4 (chapter 4, ideal joint, 1.5 s): f → xE + Fr/kE (3.7), contact at (xE − start)/v.
fn analytic_spec() -> SweepSpec {
    let mut s = SweepSpec::new("fig4_4");
    s.add(
        "surface.stiffness_n_per_mm",
        ParamValues::parse("16, 32, 64").unwrap(),
    );
    s.add("surface.position_mm", ParamValues::parse("25, 30").unwrap());
    s.metric = "final_f_mm".into();
    s
}

#[test]
fn grid_follows_the_analytic_f_and_contact_time_and_parallel_equals_serial() {
    let spec = analytic_spec();
    let par = spec.run(4, &|_, _| {}).unwrap();
    assert_eq!(par.rows.len(), 6, "3 × 2 grid");
    for r in &par.rows {
        assert!(r.error.is_none(), "{:?}", r.error);
        let ke = r.values[0].as_integer().unwrap() as f64;
        let xe = r.values[1].as_integer().unwrap() as f64;
        let f = r.metric("final_f_mm").unwrap();
        assert!(
            (f - (xe + 10.0 / ke)).abs() < 0.05,
            "kE {ke} xE {xe}: f {f}"
        );
        let tc = r.metric("contact_time_s").unwrap();
        // from 20 mm at 20 mm/s until the force passes the 1 N contact threshold (1/kE mm deep)
        let expect = (xe - 20.0 + 1.0 / ke) / 20.0;
        assert!(
            (tc - expect).abs() < 1e-3,
            "contact at {tc}, expected {expect}"
        );
    }
    // softer surface → deeper f, at each surface position
    for j in 0..2 {
        let f: Vec<f64> = (0..3)
            .map(|i| par.rows[2 * i + j].metric("final_f_mm").unwrap())
            .collect();
        assert!(f[0] > f[1] && f[1] > f[2], "{f:?}");
    }
    // the serial run is bit-identical (every metric, every row)
    let ser = spec.run(1, &|_, _| {}).unwrap();
    assert_eq!(par, ser);
    for (a, b) in par.rows.iter().zip(&ser.rows) {
        for ((na, xa), (nb, xb)) in a.metrics.iter().zip(&b.metrics) {
            assert_eq!(na, nb);
            assert_eq!(xa.to_bits(), xb.to_bits(), "{na}");
        }
    }
    assert_eq!(par.csv(), ser.csv());
    assert_eq!(par.json(), ser.json());
    // best by min f: the stiffest surface nearest the start
    let best = par.best().unwrap();
    assert_eq!(best.index, 4);
    let mut max = spec.clone();
    max.goal = Goal::Maximize;
    let mut res = par.clone();
    res.spec = max;
    assert_eq!(res.best().unwrap().index, 1);
}

#[test]
fn random_firmware_sweep_is_reproducible_and_failed_runs_are_rows() {
    // a short §5.1 run (2 s, table 30 mm below the start): approach speed × impedance k
    let mut s = SweepSpec::new("fig5_2");
    s.variant = Some(1);
    s.add("duration_s", ParamValues::parse("2.0").unwrap());
    s.add("surface.position_mm", ParamValues::parse("30.0").unwrap());
    s.add(
        "approach.speed_mm_s",
        ParamValues::parse("uniform(20, 40)").unwrap(),
    );
    s.mode = Mode::Random {
        samples: 3,
        seed: 5,
    };
    let a = s.run(2, &|_, _| {}).unwrap();
    let b = s.run(2, &|_, _| {}).unwrap();
    assert_eq!(a.csv(), b.csv(), "same spec twice, same table");
    assert_eq!(a.rows.len(), 3);
    for r in &a.rows {
        let v = r.values[2].as_float().unwrap();
        assert!((20.0..=40.0).contains(&v));
        assert_eq!(r.variant, "impedance (1, 5, 3)");
        let tc = r.metric("contact_time_s").unwrap();
        assert!(tc > 0.5 && tc < 2.0, "contact {tc}");
    }
    // the selected variant keeps its `sim run` seed (seed + index)
    let (sc, _) = sim::scenario::edit::ScenarioSource::load("fig5_2")
        .unwrap()
        .with_changes(&[
            ("duration_s".into(), toml::Value::Float(2.0)),
            ("surface.position_mm".into(), toml::Value::Float(30.0)),
            ("approach.speed_mm_s".into(), a.rows[0].values[2].clone()),
        ])
        .unwrap();
    let full = sim::experiments::run(&sc, sc.seed, &mut |_| {}).unwrap();
    let bits = |m: &[(String, f64)]| -> Vec<(String, u64)> {
        m.iter().map(|(n, x)| (n.clone(), x.to_bits())).collect()
    };
    assert_eq!(
        bits(&sim::studies::sweep::flatten_metrics(
            &full.variants[1].metrics
        )),
        bits(&a.rows[0].metrics)
    );

    // a value the scenario rejects and a path that leads nowhere: rows with typed errors
    let mut bad = SweepSpec::new("fig4_4");
    bad.add(
        "surface.stiffness_n_per_mm",
        ParamValues::parse("-1, 64").unwrap(),
    );
    let r = bad.run(2, &|_, _| {}).unwrap();
    assert_eq!(r.rows.len(), 2);
    let e = r.rows[0].error.as_deref().unwrap();
    assert!(
        e.contains("surface.stiffness_n_per_mm") && e.contains("N/mm") && e.contains("-1"),
        "{e}"
    );
    assert!(r.rows[1].error.is_none());
    assert!(r.csv().lines().nth(1).unwrap().contains("must be > 0"));
    let mut nowhere = SweepSpec::new("fig4_4");
    nowhere.add(
        "surfce.stiffness_n_per_mm",
        ParamValues::parse("1").unwrap(),
    );
    let r = nowhere.run(1, &|_, _| {}).unwrap();
    assert!(
        r.rows[0]
            .error
            .as_deref()
            .unwrap()
            .contains("no section `surfce`")
    );
    // an unknown metric is an error before writing anything (when some run succeeded)
    let mut m = analytic_spec();
    m.params.truncate(1);
    m.params[0].values = ParamValues::parse("64").unwrap();
    m.metric = "overshot_pct".into();
    let e = m.run(1, &|_, _| {}).unwrap_err().to_string();
    assert!(
        e.contains("overshot_pct") && e.contains("overshoot_pct"),
        "{e}"
    );
}

#[test]
fn cli_writes_table_json_best_and_plots() {
    let dir = std::env::temp_dir().join(format!("sim-sweep-cli-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let spec = dir.join("spec.toml");
    std::fs::write(
        &spec,
        "scenario = \"fig4_4\"\nmetric = \"final_f_mm\"\ngoal = \"max\"\n\
         [[param]]\npath = \"surface.stiffness_n_per_mm\"\nrange = [16.0, 64.0]\nsteps = 3\n",
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_sim"))
        .args(["sweep", "--spec"])
        .arg(&spec)
        .args(["--param", "surface.position_mm=28,30", "--quiet", "--out"])
        .arg(dir.join("o"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("best final_f_mm (max)") && text.contains("surface.stiffness_n_per_mm = 16"),
        "{text}"
    );
    let csv = std::fs::read_to_string(dir.join("o/sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 6);
    assert!(csv.starts_with("index,surface.stiffness_n_per_mm,surface.position_mm,variant,error,"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("o/sweep.json")).unwrap()).unwrap();
    assert_eq!(json["runs"].as_array().unwrap().len(), 6);
    assert_eq!(json["best"]["params"]["surface.position_mm"], 30);
    assert!(
        std::fs::read_to_string(dir.join("o/best.txt"))
            .unwrap()
            .contains("= 30")
    );
    let png = std::fs::read(dir.join("o/sweep_final_f_mm.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG", "heat map");
    // bad flag: exit 2 with a located message
    let bad = Command::new(env!("CARGO_BIN_EXE_sim"))
        .args(["sweep", "fig4_4", "--param", "controller.zeta", "--quiet"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--param controller.zeta"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn shipped_example_spec_parses_into_a_3_by_4_grid() {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/sweeps/fig5_2_k_stiffness.toml"
    );
    let s = SweepSpec::load(std::path::Path::new(p)).unwrap();
    assert_eq!(s.scenario, "fig5_2");
    assert_eq!(s.variant, Some(0));
    assert_eq!(s.points().unwrap().len(), 12);
}
