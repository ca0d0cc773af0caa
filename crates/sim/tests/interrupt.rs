//! Issue 15, item 7 (graceful interrupt) and the kill half of item 6: SIGINT/SIGTERM during
//! `sim run` ends after a whole cycle with a closed, indexed `run.mcap` and a `metrics.json`
//! marked `"interrupted": true`, exit 130; a second SIGINT exits at once; a SIGKILLed run
//! leaves no file under a final name (the run writes into a partial folder beside it).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sim-interrupt-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `sim run fig5_4` paced to real time (2 variants × 20 s: far longer than the test waits)
/// into `out`.
fn start_long_run(out: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_sim"))
        .args(["run", "fig5_4", "--quiet", "--realtime", "1", "--out"])
        .arg(out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Waits until the run has recorded its first chunk into its partial folder (the loop is
/// running), at most 60 s.
fn wait_running(parent: &Path) {
    let t0 = Instant::now();
    loop {
        let recording = std::fs::read_dir(parent).unwrap().flatten().any(|e| {
            let partial = e.file_name().to_string_lossy().contains(".partial-");
            let p = e.path().join("run.mcap");
            partial && p.metadata().is_ok_and(|m| m.len() > 64 * 1024)
        });
        if recording {
            return;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the run never started"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn signal(child: &Child, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
}

fn logs(buf: &[u8]) -> Vec<String> {
    let mut out = Vec::new();
    let mut schemas = std::collections::HashMap::new();
    for m in mcap::MessageStream::new(buf).unwrap() {
        let m = m.unwrap();
        if m.channel.topic.ends_with("/log") {
            let v = sim::outputs::record::decode::decode_message(&mut schemas, &m).unwrap();
            out.push(v["message"].as_str().unwrap().to_owned());
        }
    }
    out
}

#[test]
fn sigint_closes_the_recording_and_marks_metrics_interrupted() {
    for sig in ["-INT", "-TERM"] {
        let d = tmp(&format!("int{sig}"));
        let out = d.join("o");
        let child = start_long_run(&out);
        wait_running(&d);
        signal(&child, sig);
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(130), "{sig}: {err}");
        assert!(err.contains("interrupted at t = "), "{err}");

        // run.mcap: closed with summary and index, readable by the indexed reader
        let buf = std::fs::read(out.join("run.mcap")).unwrap();
        let summary = mcap::Summary::read(&buf).unwrap().expect("summary section");
        assert!(!summary.chunk_indexes.is_empty());
        let stats = summary.stats.clone().expect("statistics");
        let mut indexed = 0u64;
        for ci in &summary.chunk_indexes {
            indexed += summary.stream_chunk(&buf, ci).unwrap().count() as u64;
        }
        assert_eq!(indexed, stats.message_count);
        let l = logs(&buf);
        assert!(
            l.last().unwrap().starts_with("run interrupted"),
            "{sig}: {l:?}"
        );

        // metrics.json: interrupted, the time reached below the duration, only real files
        let j: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("metrics.json")).unwrap()).unwrap();
        assert_eq!(j["interrupted"], true, "{j}");
        let t = j["time_reached_s"].as_f64().unwrap();
        let duration = j["duration_s"].as_f64().unwrap();
        assert!(t > 0.0 && t < duration, "{t} of {duration}");
        let variants = j["variants"].as_array().unwrap();
        assert!(!variants.is_empty() && variants.len() < 2, "{j}");
        for v in variants {
            assert!(out.join(v["csv"].as_str().unwrap()).is_file(), "{v}");
        }
        // the trace ends at the time reached
        let csv = std::fs::read_to_string(out.join(variants[0]["csv"].as_str().unwrap())).unwrap();
        let last_t: f64 = csv
            .lines()
            .last()
            .unwrap()
            .split(',')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!((last_t - t).abs() < 1e-9, "{last_t} vs {t}");
        std::fs::remove_dir_all(&d).ok();
    }
}

#[test]
fn a_second_sigint_exits_at_once() {
    let d = tmp("twice");
    let out = d.join("o");
    let mut child = start_long_run(&out);
    wait_running(&d);
    signal(&child, "-INT");
    // Standard signals do not queue: a second SIGINT sent while the first is still pending
    // (the child not yet scheduled, as on a loaded CI machine) merges with it, and the run
    // takes the graceful path. So signal again every 2 ms until the child is gone: the first
    // SIGINT delivered asks for the graceful stop, the next one delivered exits at once,
    // long before the graceful path has written the run's files.
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() && t0.elapsed() < Duration::from_secs(20) {
        let _ = Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .stderr(Stdio::null())
            .status();
        std::thread::sleep(Duration::from_millis(2));
    }
    let o = child.wait_with_output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // the graceful path's message never came: the process ended in the handler
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("interrupted at t = "), "{err}");
    assert!(t0.elapsed() < Duration::from_secs(20));
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn sigint_during_a_sweep_abandons_the_runs_in_flight() {
    let d = tmp("sweep");
    let out = d.join("s");
    let child = Command::new(env!("CARGO_BIN_EXE_sim"))
        .args(["sweep", "fig5_4", "--quiet", "--jobs", "1", "--out"])
        .arg(&out)
        .args(["--param", "controller.zeta=linspace(0.9,1.1,20)"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    signal(&child, "-INT");
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("abandoned"), "{err}");
    let j: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("sweep.json")).unwrap()).unwrap();
    let rows = j["runs"].as_array().unwrap();
    assert!(!rows.is_empty() && rows.len() < 20, "{}", rows.len());
    // the run in flight is an error row, never a result cut short
    let last = rows.last().unwrap();
    assert!(
        last["error"].as_str().unwrap().contains("abandoned"),
        "{last}"
    );
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn sigkill_leaves_no_file_under_a_final_name() {
    let d = tmp("kill");
    let out = d.join("o");
    // an earlier run of another scenario in the folder
    let o = Command::new(env!("CARGO_BIN_EXE_sim"))
        .args(["run", "fig4_4", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0));
    let before: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .map(|e| (e.path(), std::fs::read(e.path()).unwrap()))
        .collect();
    let mut child = start_long_run(&out);
    wait_running(&d);
    child.kill().unwrap(); // SIGKILL
    let _ = child.wait();
    // the folder is the earlier run's, byte for byte; the killed run's files are only in
    // its partial folder
    let mut after: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .map(|e| (e.path(), std::fs::read(e.path()).unwrap()))
        .collect();
    let mut before = before;
    before.sort();
    after.sort();
    assert_eq!(before, after);
    let partial = format!(".o.partial-{}", child.id());
    assert!(d.join(&partial).join("run.mcap").is_file());
    // the next run into the folder removes the leftover
    let o = Command::new(env!("CARGO_BIN_EXE_sim"))
        .args(["run", "fig4_4", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0));
    assert!(!d.join(&partial).exists());
    let left: Vec<_> = std::fs::read_dir(&d).unwrap().flatten().collect();
    assert_eq!(left.len(), 1, "{left:?}");
    std::fs::remove_dir_all(&d).ok();
}
