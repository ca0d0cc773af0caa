//! Issue 15, "Found" items 1, 2, 8 and 9, each as its own test against the `sim` binary: no
//! panic or abort from a float that becomes a `Duration` or a count, bounded work, a rejected
//! controller step is a fault, and the sweep's exit status.

use std::path::PathBuf;
use std::process::{Command, Output};

fn sim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sim"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sim-robust-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const FIG4_4: &str = include_str!("../scenarios/fig4_4.toml");

/// fig4_4 with `old` replaced by `new` (the text must change), written into `dir`.
fn edited(dir: &std::path::Path, name: &str, old: &str, new: &str) -> String {
    let text = FIG4_4.replacen(old, new, 1);
    assert_ne!(text, FIG4_4, "{old}");
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn assert_usage(o: &Output, needle: &str) {
    assert_eq!(o.status.code(), Some(2), "{}", stderr(o));
    assert!(stderr(o).contains(needle), "{}", stderr(o));
}

#[test]
fn item1_floats_that_become_durations_are_range_checked() {
    let o = sim()
        .args(["run", "fig4_4", "--realtime=1e-300", "--quiet"])
        .output()
        .unwrap();
    assert_usage(&o, "--realtime 1e-300 must be finite and in [1e-06, 1e+06]");
    let o = sim()
        .args(["command", "--timeout", "1e30", "SVC", "set-force", "12"])
        .output()
        .unwrap();
    assert_usage(
        &o,
        "--timeout 1e+30 s must be finite and in [0.001, 86400] s",
    );
    let o = sim()
        .args(["monitor", "SVC", "--idle-exit", "1e300"])
        .output()
        .unwrap();
    assert_usage(&o, "--idle-exit 1e+300 s");
}

#[test]
fn item1_sweep_counts_are_bounded_before_any_allocation() {
    let d = tmp("counts");
    let out = d.join("o").display().to_string();
    for (values, needle) in [
        (
            "linspace(10,60,18446744073709551615)",
            "above the most points any sweep may have",
        ),
        ("linspace(10,60,100000000000)", "above the most points"),
        ("linspace(10,60,1000000)", "pass --max-points 1000000"),
    ] {
        let o = sim()
            .args(["sweep", "fig4_4", "--quiet", "--out", &out, "--param"])
            .arg(format!("surface.stiffness_n_per_mm={values}"))
            .output()
            .unwrap();
        assert_usage(&o, needle);
    }
    // a 1000 × 1000 grid: each axis is fine, the product needs --max-points
    let o = sim()
        .args(["sweep", "fig4_4", "--quiet", "--out", &out])
        .args(["--param", "surface.stiffness_n_per_mm=linspace(10,60,1000)"])
        .args(["--param", "controller.zeta=linspace(0.5,2,1000)"])
        .output()
        .unwrap();
    assert_usage(&o, "the sweep has 1000000 points, above the limit of 10000");
    let o = sim()
        .args([
            "sweep", "fig4_4", "--quiet", "--out", &out, "--random", "20000",
        ])
        .args(["--param", "controller.zeta=uniform(0.5,2)"])
        .output()
        .unwrap();
    assert_usage(&o, "--max-points 20000");
    assert!(!d.join("o").exists(), "nothing was written");
}

#[test]
fn item1_a_600_s_run_at_10_us_is_refused_up_front_with_its_estimate() {
    let d = tmp("budget");
    let mut p = edited(&d, "a", "duration_s = 1.5", "duration_s = 600");
    let text = std::fs::read_to_string(&p)
        .unwrap()
        .replacen("dt_s = 0.000125", "dt_s = 0.00001", 1)
        .replacen("plant_dt_s = 0.000025", "plant_dt_s = 0.00001", 1);
    p = d.join("big.toml").display().to_string();
    std::fs::write(&p, text).unwrap();
    let t0 = std::time::Instant::now();
    let o = sim()
        .args(["run", &p, "--quiet", "--out"])
        .arg(d.join("o"))
        .output()
        .unwrap();
    assert_usage(
        &o,
        "GiB of traces (60000001 cycles × 1 variants), above the limit",
    );
    assert!(t0.elapsed().as_secs_f64() < 30.0);
    assert!(!d.join("o").exists(), "refused before anything was written");
}

#[test]
fn item8_step_sizes_paths_and_titles_are_bounded() {
    let d = tmp("bounds");
    let p = edited(&d, "dt", "plant_dt_s = 0.000025", "plant_dt_s = 1.25e-10");
    let o = sim().args(["run", &p, "--quiet"]).output().unwrap();
    assert_usage(
        &o,
        "field `joint.plant_dt_s` = 1.25e-10 s: must be in [1e-06 s",
    );
    let long = format!("title = \"{}\"", "x".repeat(3_000_000));
    let p = edited(
        &d,
        "title",
        "title = \"Fig. 4.4: desired force-error course em\"",
        &long,
    );
    let t0 = std::time::Instant::now();
    let o = sim().args(["run", &p, "--quiet"]).output().unwrap();
    assert_usage(&o, "larger than the limit of 1048576 bytes");
    assert!(t0.elapsed().as_secs_f64() < 10.0);
    let long = format!("title = \"{}\"", "x".repeat(300));
    let p = edited(
        &d,
        "title2",
        "title = \"Fig. 4.4: desired force-error course em\"",
        &long,
    );
    let o = sim().args(["run", &p, "--quiet"]).output().unwrap();
    assert_usage(
        &o,
        "field `title` = (300 characters) text: must be at most 200 characters",
    );
    let o = sim()
        .args(["run", "/dev/zero", "--quiet"])
        .output()
        .unwrap();
    assert_usage(&o, "not a regular file");
    let fifo = d.join("fifo.toml");
    let made = Command::new("mkfifo").arg(&fifo).status();
    if made.is_ok_and(|s| s.success()) {
        let o = sim().arg("run").arg(&fifo).output().unwrap(); // would block before the fix
        assert_usage(&o, "not a regular file");
    }
}

#[test]
fn item2_a_rejected_controller_step_stops_the_run_with_a_fault() {
    let d = tmp("rejected");
    let p = edited(&d, "zeta", "zeta = 1.0", "zeta = 1e6");
    let out = d.join("o");
    let o = sim()
        .args(["run", &p, "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("force controller fault"),
        "{}",
        stderr(&o)
    );
    // the fault is in the recording's log
    let buf = std::fs::read(out.join("run.mcap")).unwrap();
    let mut logs = Vec::new();
    let mut schemas = std::collections::HashMap::new();
    for m in mcap::MessageStream::new(&buf).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == "/irb6/v0/log" {
            let v = sim::outputs::record::decode::decode_message(&mut schemas, &m).unwrap();
            logs.push(v["message"].as_str().unwrap().to_owned());
        }
    }
    assert!(logs.iter().any(|l| l.starts_with("fault bits")), "{logs:?}");
    assert!(
        logs.iter().any(|l| l.contains("force controller fault")),
        "{logs:?}"
    );
    // a sweep over it: the rejected points are failed rows and never the best
    let o = sim()
        .args(["sweep", "fig4_4", "--quiet", "--out"])
        .arg(d.join("s"))
        .args(["--param", "controller.zeta=1.0,1e6"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let j: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("s/sweep.json")).unwrap()).unwrap();
    let rows = j["runs"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    assert!(rows[0]["error"].is_null(), "{}", rows[0]);
    assert!(
        rows[1]["error"]
            .as_str()
            .unwrap()
            .contains("force controller fault"),
        "{}",
        rows[1]
    );
    assert_eq!(j["best"]["params"]["controller.zeta"], 1.0, "{}", j["best"]);
}

#[test]
fn item9_sweep_exits_non_zero_when_every_row_failed_or_there_are_no_points() {
    let d = tmp("exit");
    let o = sim()
        .args(["sweep", "fig4_4", "--quiet", "--out"])
        .arg(d.join("a"))
        .args(["--param", "controller.bogus=1,2"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("every one of the 2 runs failed"),
        "{}",
        stderr(&o)
    );
    let o = sim()
        .args(["sweep", "fig4_4", "--quiet", "--random", "0", "--out"])
        .arg(d.join("b"))
        .args(["--param", "controller.zeta=uniform(0.5,1)"])
        .output()
        .unwrap();
    assert_usage(&o, "zero points");
}

/// The located error of `text` (a scenario that must be refused).
fn parse_err(text: &str) -> String {
    match sim::scenario::Scenario::parse(text, "t.toml", "t") {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn item3_array_fields_have_an_exact_length() {
    for (old, new, line) in [
        (
            "impedance = [1.0, 6.32, 10.0]",
            "impedance = [1.0, 6.32, 10.0, 4.0]",
            13,
        ),
        (
            "impedance = [1.0, 6.32, 10.0]",
            "impedance = [1.0, 6.32]",
            13,
        ),
        (
            "dt_s = 0.000125",
            "dt_s = 0.000125\nforce_steps = [[0.5, 5.0, 9.0]]",
            18,
        ),
        (
            "dt_s = 0.000125",
            "dt_s = 0.000125\nleakage_per_s = [0.1, 0.1, 0.1, 0.1]",
            18,
        ),
    ] {
        let e = parse_err(&FIG4_4.replacen(old, new, 1));
        assert!(e.starts_with(&format!("t.toml:{line}:")), "{e}");
        assert!(e.contains("invalid length"), "{e}");
    }
    let fig5_5 = include_str!("../scenarios/fig5_5.toml");
    let e = parse_err(&fig5_5.replacen("[task]", "[task]\ngains = [1, 2, 3, 4, 5, 6, 7, 8, 9]", 1));
    assert!(e.contains("expected an array of exactly 8 numbers"), "{e}");
    // a sweep value with an extra element is the same located error, as a failed row
    let d = tmp("shape");
    let o = sim()
        .args(["sweep", "fig4_4", "--quiet", "--out"])
        .arg(d.join("o"))
        .args(["--param", "controller.impedance=[1,2,3,4]"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("invalid length 4"), "{}", stderr(&o));
}

#[test]
fn item4_fields_a_kind_ignores_are_rejected_for_that_kind() {
    let fig5_2 = include_str!("../scenarios/fig5_2.toml");
    let fig5_5 = include_str!("../scenarios/fig5_5.toml");
    let at = |text: &str, anchor: &str, extra: &str| {
        let t = text.replacen(anchor, &format!("{anchor}\n{extra}"), 1);
        assert_ne!(t, text, "{anchor}");
        parse_err(&t)
    };
    let e = at(fig5_2, "[controller]", "force_noise_n_rms = 0.5");
    assert!(
        e.contains("field `controller.force_noise_n_rms`") && e.contains("chapter4 scenarios only"),
        "{e}"
    );
    let e = at(FIG4_4, "[surface]", "tilt_deg = 3.0");
    assert!(
        e.contains("`surface.tilt_deg`") && e.contains("firmware_3axis scenarios only"),
        "{e}"
    );
    let e = at(fig5_2, "[surface]", "friction_coefficient = 0.2");
    assert!(e.contains("`surface.friction_coefficient`"), "{e}");
    let e = at(fig5_5, "[controller]", "force_steps = [[1.0, 5.0]]");
    assert!(e.contains("`controller.force_steps`"), "{e}");
    let e = parse_err(&format!(
        "{fig5_2}\n[joint]\nmodel = \"ideal\"\nplant_dt_s = 0.00001\n"
    ));
    assert!(
        e.contains("field `joint`") && e.contains("chapter4 scenarios only"),
        "{e}"
    );
    let e = parse_err(&format!(
        "{FIG4_4}\n[[variant]]\nlabel = \"x\"\nlaw = \"pid\"\n"
    ));
    assert!(e.contains("`variant[0].law`"), "{e}");
    // and where they belong they are still accepted
    assert!(
        sim::scenario::Scenario::parse(
            &FIG4_4.replacen("[controller]", "[controller]\nforce_noise_n_rms = 0.5", 1),
            "t.toml",
            "t"
        )
        .is_ok()
    );
}

#[test]
fn item10_user_facing_errors_use_display_texts_with_short_numbers() {
    let d = tmp("messages");
    let fig5_2 = include_str!("../scenarios/fig5_2.toml")
        .replacen("position_mm = 187.0", "position_mm = 20.0", 1)
        .replacen("stiffness_n_per_mm = 64.0", "stiffness_n_per_mm = 1e6", 1)
        .replacen("duration_s = 14.0", "duration_s = 3.0", 1);
    let p = d.join("stiff.toml");
    std::fs::write(&p, fig5_2).unwrap();
    let o = sim()
        .arg("run")
        .arg(&p)
        .args(["--quiet", "--out"])
        .arg(d.join("o"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("firmware fault: sensor saturated at t = "),
        "{e}"
    );
    assert!(!e.contains("Some(") && !e.contains("FaultEntry"), "{e}");
    let o = sim()
        .args(["command", "SVC", "set-impedance", "q", "1", "2", "3"])
        .output()
        .unwrap();
    assert_usage(&o, "axis must be x, y or z, got `q`");
    // 1e300 prints as 1e+300, not 301 digits
    let p = edited(
        &d,
        "big",
        "stiffness_n_per_mm = 64.0",
        "stiffness_n_per_mm = -1e300",
    );
    let o = sim().args(["run", &p, "--quiet"]).output().unwrap();
    assert_usage(&o, "field `surface.stiffness_n_per_mm` = -1e+300 N/mm");
    // an unknown fault kind names no command that does not exist
    let p = d.join("fault.toml");
    std::fs::write(
        &p,
        format!("{FIG4_4}\n[[faults]]\nkind = \"bogus\"\ntime_s = 0.5\n"),
    )
    .unwrap();
    let o = sim().arg("run").arg(&p).output().unwrap();
    assert_usage(&o, "unknown fault kind");
    assert!(!stderr(&o).contains("--list"), "{}", stderr(&o));
}
