//! Issue 15, item 6: the output folder is replaced atomically. A run into a folder of another
//! scenario leaves only its own files; a run that fails while writing (a file name too long,
//! a parent that is a file, a full disk through the test hook) leaves the old folder as it
//! was and no partial folder; a folder holding other files is refused; a run the simulation
//! stopped leaves only its `run.mcap`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sim"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sim-outdir-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(scenario: &str, out: &Path) -> Output {
    sim()
        .args(["run", scenario, "--quiet", "--out"])
        .arg(out)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Every entry of `dir` (names → bytes; folders as empty).
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| {
            let bytes = std::fs::read(e.path()).unwrap_or_default();
            (e.file_name().to_string_lossy().into_owned(), bytes)
        })
        .collect()
}

fn names(dir: &Path) -> Vec<String> {
    snapshot(dir).into_keys().collect()
}

/// fig4_4 with `old` replaced by `new`, written into `dir`.
fn edited(dir: &Path, old: &str, new: &str) -> String {
    let base = include_str!("../scenarios/fig4_4.toml");
    let text = base.replacen(old, new, 1);
    assert_ne!(text, base, "{old}");
    let p = dir.join("edited.toml");
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

#[test]
fn a_run_into_another_scenarios_folder_leaves_only_its_files() {
    let d = tmp("replace");
    let out = d.join("o");
    let o = run("fig5_2", &out);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(names(&out).iter().any(|n| n.starts_with("trace_1_")));
    let o = run("fig4_4", &out);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let fresh = d.join("fresh");
    assert_eq!(run("fig4_4", &fresh).status.code(), Some(0));
    assert_eq!(names(&out), names(&fresh));
    assert!(!names(&out).iter().any(|n| n.starts_with("trace_1_")));
    // metrics.json names only files that exist
    let j: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(j["scenario"], "fig4_4");
    for v in j["variants"].as_array().unwrap() {
        assert!(out.join(v["csv"].as_str().unwrap()).is_file(), "{v}");
    }
    // nothing left beside it
    assert_eq!(names(&d), ["fresh", "o"]);
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_run_that_fails_while_writing_leaves_the_old_folder_unchanged() {
    let d = tmp("fail");
    let out = d.join("o");
    assert_eq!(run("fig5_2", &out).status.code(), Some(0));
    let before = snapshot(&out);

    // a variant label too long for a file name: the trace CSV cannot be created
    let label = "x".repeat(300);
    let p = edited(
        &d,
        "plant_dt_s = 0.000025",
        &format!("plant_dt_s = 0.000025\n\n[[variant]]\nlabel = \"{label}\""),
    );
    let o = run(&p, &out);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("cannot write"), "{}", stderr(&o));
    assert_eq!(snapshot(&out), before);
    assert_eq!(names(&d), ["edited.toml", "o"]);

    // a full disk while the first trace is written (test hook: half the file, then ENOSPC)
    let o = sim()
        .args(["run", "fig4_4", "--quiet", "--out"])
        .arg(&out)
        .env(sim::outputs::FULL_DISK_HOOK, "trace_0")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("No space left on device"),
        "{}",
        stderr(&o)
    );
    assert_eq!(snapshot(&out), before);
    assert_eq!(names(&d), ["edited.toml", "o"]);

    // an output path whose parent is a file
    std::fs::write(d.join("file"), "x").unwrap();
    let o = run("fig4_4", &d.join("file/o"));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("is a file, not a folder"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read(d.join("file")).unwrap(), b"x");
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_folder_with_other_files_is_refused_and_left_alone() {
    let d = tmp("foreign");
    let out = d.join("o");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    std::fs::write(out.join("metrics.json"), "{}").unwrap();
    let before = snapshot(&out);
    let o = run("fig4_4", &out);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("`notes.txt`"), "{}", stderr(&o));
    assert_eq!(snapshot(&out), before);
    let o = run("fig4_4", Path::new(".."));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("folder name"), "{}", stderr(&o));
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_run_the_simulation_stopped_leaves_only_its_recording() {
    let d = tmp("fault");
    let out = d.join("o");
    assert_eq!(run("fig5_2", &out).status.code(), Some(0));
    let p = edited(&d, "zeta = 1.0", "zeta = 1e6");
    let o = run(&p, &out);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert_eq!(names(&out), ["run.mcap"]);
    let buf = std::fs::read(out.join("run.mcap")).unwrap();
    assert!(mcap::Summary::read(&buf).unwrap().is_some());
    std::fs::remove_dir_all(&d).ok();
}
