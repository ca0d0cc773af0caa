//! The `sim` binary: commands, exit codes, outputs.

use std::process::Command;

fn sim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sim"))
}

#[test]
fn list_help_and_exit_codes() {
    let out = sim().arg("list").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for n in [
        "fig4_4", "fig4_10", "fig5_2", "fig5_4", "fig5_5", "fig5_6", "fig5_7", "fig5_8", "fig5_10",
    ] {
        assert!(text.contains(n), "{text}");
    }
    for args in [
        vec!["--help"],
        vec!["run", "--help"],
        vec!["list", "--help"],
    ] {
        assert!(
            sim().args(&args).output().unwrap().status.success(),
            "{args:?}"
        );
    }
    let bad = sim().args(["run", "no_such_scenario"]).output().unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("unknown scenario"));
    assert_eq!(
        sim().arg("frobnicate").output().unwrap().status.code(),
        Some(2)
    );
}

#[test]
fn invalid_scenario_file_exits_2_with_a_located_message() {
    let dir = std::env::temp_dir().join(format!("sim-cli-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = sim::scenario::BUILTIN
        .iter()
        .find(|(n, _)| *n == "fig4_4")
        .unwrap()
        .1;
    let p = dir.join("bad.toml");
    std::fs::write(&p, text.replace("speed_mm_s = 20.0", "speed_mm_s = -5.0")).unwrap();
    let out = sim()
        .args(["run", p.to_str().unwrap(), "--quiet"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.toml:") && err.contains("approach.speed_mm_s") && err.contains("mm/s"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn run_writes_metrics_csv_and_png_plots() {
    let dir = std::env::temp_dir().join(format!("sim-cli-run-{}", std::process::id()));
    let out = sim()
        .args([
            "run",
            "fig4_5",
            "--quiet",
            "--seed",
            "3",
            "--out",
            dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("seed 3"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(json["variants"].as_array().unwrap().len(), 3);
    assert!(
        json["variants"][0]["metrics"]["final_f_mm"]
            .as_f64()
            .unwrap()
            > 30.0
    );
    for png in ["force.png", "position.png", "adaptive.png", "error.png"] {
        let b = std::fs::read(dir.join(png)).unwrap();
        assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "{png}");
        assert!(b.len() > 20_000, "{png}: {} bytes", b.len());
    }
    let csv = std::fs::read_to_string(dir.join("trace_0_ideal_joint_20_mm_s.csv")).unwrap();
    assert!(csv.starts_with(sim::experiments::trace::CSV_HEADER));
    assert_eq!(csv.lines().count(), 1 + 16_000);
    std::fs::remove_dir_all(&dir).unwrap();
}
