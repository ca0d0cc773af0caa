//! The determinism matrix of issue 17, the conditions of a run that must not change what it
//! records: a `sim run --record-bus` recording (`run.mcap`, bus trace included) is byte for
//! byte the same with and without `--realtime` pacing, with a live iceoryx2 subscriber, with a
//! Foxglove WebSocket client connected and subscribed, and when the process is paused
//! (SIGSTOP) and resumed (SIGCONT) mid-run; and a firmware sweep gives the same outputs on 1
//! and on 2 worker threads; and every built-in scenario with all four conditions at once
//! (the table of promises: docs/determinism.md).

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use sim::scenario::BUILTIN;

fn tmp(name: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let d = std::env::temp_dir().join(format!("sim-detm-{name}-{}-{nanos}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// fig5_2 with the table 30 mm below the start and `duration_s`: free motion, contact at
/// ≈ 1.5 s and force control, both variants; written once and run by every case.
fn short_scenario(dir: &Path, duration_s: f64) -> PathBuf {
    let text = BUILTIN.iter().find(|(n, _)| *n == "fig5_2").unwrap().1;
    let changed = sim::scenario::edit::apply_changes(
        text,
        "fig5_2",
        &[
            ("surface.position_mm".into(), toml::Value::Float(30.0)),
            ("duration_s".into(), toml::Value::Float(duration_s)),
        ],
    )
    .unwrap();
    let p = dir.join("fig5_2_short.toml");
    std::fs::write(&p, changed).unwrap();
    p
}

fn sim_run(scenario: &Path, out: &Path, extra: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sim"));
    c.arg("run")
        .arg(scenario)
        .args(["--quiet", "--record-bus"])
        .args(extra)
        .arg("--out")
        .arg(out);
    c
}

fn finish(child: Child) {
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn mcap(dir: &Path) -> Vec<u8> {
    std::fs::read(dir.join("run.mcap")).unwrap()
}

/// The bytes of `run.mcap` must equal the reference's (and name the first differing byte).
fn assert_same(what: &str, reference: &[u8], got: &[u8]) {
    assert!(
        reference.len() > 100_000,
        "a real recording ({} bytes)",
        reference.len()
    );
    let first = reference.iter().zip(got).position(|(a, b)| a != b);
    assert!(
        reference == got,
        "{what}: run.mcap differs ({} vs {} bytes, first difference at byte {first:?})",
        reference.len(),
        got.len()
    );
}

/// The recording of the plain run (no pacing, nothing attached).
fn reference(scenario: &Path, dir: &Path) -> Vec<u8> {
    let out = dir.join("plain");
    finish(
        sim_run(scenario, &out, &[])
            .stdout(Stdio::null())
            .spawn()
            .unwrap(),
    );
    mcap(&out)
}

#[test]
fn pacing_and_a_pause_leave_the_recording_byte_identical() {
    let dir = tmp("pace");
    let sc = short_scenario(&dir, 2.0);
    let plain = reference(&sc, &dir);
    assert!(
        sim::replay::read_recording(&dir.join("plain/run.mcap"))
            .unwrap()
            .variants[0]
            .segments
            .len()
            > 100,
        "the bus is recorded"
    );
    // --realtime 8: 2 variants × 2 s take ≥ 0.5 s
    let t0 = Instant::now();
    let paced = dir.join("paced");
    finish(
        sim_run(&sc, &paced, &["--realtime", "8"])
            .stdout(Stdio::null())
            .spawn()
            .unwrap(),
    );
    assert!(t0.elapsed() >= Duration::from_millis(450), "paced");
    assert_same("--realtime 8", &plain, &mcap(&paced));
    // SIGSTOP for 0.6 s in the middle of a paced run (the pacer then lags its schedule)
    let paused = dir.join("paused");
    let child = sim_run(&sc, &paused, &["--realtime", "4"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id().to_string();
    std::thread::sleep(Duration::from_millis(300));
    let signal = |s: &str| {
        assert!(
            Command::new("kill")
                .args([s, &pid])
                .status()
                .unwrap()
                .success()
        );
    };
    signal("-STOP");
    std::thread::sleep(Duration::from_millis(600));
    signal("-CONT");
    finish(child);
    assert_same("SIGSTOP/SIGCONT mid-run", &plain, &mcap(&paused));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_live_subscriber_leaves_the_recording_byte_identical() {
    let dir = tmp("live");
    let sc = short_scenario(&dir, 1.0);
    let plain = reference(&sc, &dir);
    let service = format!(
        "irb6/test/detm/{}/{}",
        std::process::id(),
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos())
    );
    let sub = sim::live::LiveSubscriber::new(&service).unwrap();
    let live = dir.join("live");
    let mut child = sim_run(&sc, &live, &["--realtime", "8", "--live", &service])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut received = 0usize;
    let t0 = Instant::now();
    loop {
        while sub.try_recv().unwrap().is_some() {
            received += 1;
        }
        if child.try_wait().unwrap().is_some() {
            while sub.try_recv().unwrap().is_some() {
                received += 1;
            }
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(120), "run did not end");
        std::thread::sleep(Duration::from_micros(500));
    }
    finish(child);
    let parsed = sim::scenario::Scenario::load(sc.to_str().unwrap()).unwrap();
    let per_variant = (parsed.duration_s / parsed.controller_dt_s).round() as usize;
    assert_eq!(
        received,
        per_variant * parsed.variants.len(),
        "the subscriber got every cycle"
    );
    assert_same("a live iceoryx2 subscriber", &plain, &mcap(&live));
    std::fs::remove_dir_all(&dir).ok();
}

/// A WebSocket frame from the server (unmasked): (opcode, payload); `None` at the end.
fn read_frame(s: &mut impl Read) -> Option<(u8, Vec<u8>)> {
    let mut h = [0u8; 2];
    s.read_exact(&mut h).ok()?;
    let mut len = u64::from(h[1] & 0x7f);
    if len == 126 {
        let mut b = [0u8; 2];
        s.read_exact(&mut b).ok()?;
        len = u64::from(u16::from_be_bytes(b));
    } else if len == 127 {
        let mut b = [0u8; 8];
        s.read_exact(&mut b).ok()?;
        len = u64::from_be_bytes(b);
    }
    let mut p = vec![0u8; usize::try_from(len).ok()?];
    s.read_exact(&mut p).ok()?;
    Some((h[0] & 0x0f, p))
}

/// A masked text frame from the client.
fn text_frame(text: &str) -> Vec<u8> {
    let mask = [0x37u8, 0xfa, 0x21, 0x3d];
    let p = text.as_bytes();
    let mut f = vec![0x81u8];
    if p.len() < 126 {
        f.push(0x80 | p.len() as u8);
    } else {
        f.push(0x80 | 126);
        f.extend_from_slice(&(p.len() as u16).to_be_bytes());
    }
    f.extend_from_slice(&mask);
    f.extend(p.iter().enumerate().map(|(i, b)| b ^ mask[i % 4]));
    f
}

/// A minimal Foxglove WebSocket client: connects, subscribes to every advertised channel and
/// counts the binary message frames until the server closes. Returns (channels, messages).
fn foxglove_client(port: u16) -> (usize, usize) {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    write!(
        s,
        "GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
         Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\
         Sec-WebSocket-Protocol: foxglove.sdk.v1\r\n\r\n"
    )
    .unwrap();
    let mut r = BufReader::new(s.try_clone().unwrap());
    let mut status = String::new();
    r.read_line(&mut status).unwrap();
    assert!(status.contains(" 101 "), "WebSocket upgrade: {status}");
    loop {
        let mut l = String::new();
        r.read_line(&mut l).unwrap();
        if l.trim().is_empty() {
            break;
        }
    }
    let (mut channels, mut messages, mut next_id) = (0, 0, 1);
    while let Some((op, payload)) = read_frame(&mut r) {
        match op {
            1 => {
                let v: serde_json::Value = serde_json::from_slice(&payload).unwrap();
                if v["op"] == "advertise" {
                    for ch in v["channels"].as_array().unwrap() {
                        let sub = serde_json::json!({"op": "subscribe", "subscriptions":
                            [{"id": next_id, "channelId": ch["id"]}]});
                        next_id += 1;
                        channels += 1;
                        s.write_all(&text_frame(&sub.to_string())).unwrap();
                    }
                }
            }
            2 if payload.first() == Some(&1) => messages += 1,
            8 => break,
            _ => {}
        }
    }
    (channels, messages)
}

#[test]
fn a_connected_foxglove_client_leaves_the_recording_byte_identical() {
    let dir = tmp("fox");
    let sc = short_scenario(&dir, 2.0);
    let plain = reference(&sc, &dir);
    let fox = dir.join("fox");
    let mut child = sim_run(&sc, &fox, &["--realtime", "2", "--foxglove", "127.0.0.1:0"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    let port: u16 = loop {
        line.clear();
        assert!(err.read_line(&mut line).unwrap() > 0, "no server line");
        if let Some(rest) = line.trim().strip_prefix("sim: serving Foxglove on ws://") {
            break rest.rsplit(':').next().unwrap().parse().unwrap();
        }
    };
    let client = std::thread::spawn(move || foxglove_client(port));
    std::thread::spawn(move || std::io::copy(&mut err, &mut std::io::sink()));
    let status = child.wait().unwrap();
    assert!(status.success());
    let (channels, messages) = client.join().unwrap();
    assert!(channels > 0, "channels advertised");
    assert!(
        messages > 100,
        "the client received the run ({messages} messages)"
    );
    assert_same("a Foxglove client", &plain, &mcap(&fox));
    std::fs::remove_dir_all(&dir).ok();
}

/// Every file of a sweep's output folder (name → bytes).
fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn a_firmware_sweep_gives_the_same_outputs_on_1_and_2_threads() {
    let dir = tmp("sweep");
    let sc = short_scenario(&dir, 2.0);
    let sweep = |jobs: &str| {
        let out = dir.join(format!("j{jobs}"));
        let o = Command::new(env!("CARGO_BIN_EXE_sim"))
            .arg("sweep")
            .arg(&sc)
            .args([
                "--param",
                "approach.speed_mm_s=20,30",
                "--param",
                "controller.zeta=0.8,1.0",
                "--jobs",
                jobs,
                "--quiet",
                "--out",
            ])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        outputs(&out)
    };
    let one = sweep("1");
    let two = sweep("2");
    let names = |v: &[(String, Vec<u8>)]| v.iter().map(|f| f.0.clone()).collect::<Vec<_>>();
    assert!(
        names(&one).contains(&"sweep.csv".to_owned()),
        "{:?}",
        names(&one)
    );
    assert_eq!(names(&one), names(&two));
    let csv =
        String::from_utf8_lossy(&one.iter().find(|f| f.0 == "sweep.csv").unwrap().1).into_owned();
    assert_eq!(
        csv.lines().count(),
        1 + 2 * 2 * 2,
        "4 points × 2 variants:\n{csv}"
    );
    for ((name, a), (_, b)) in one.iter().zip(&two) {
        assert!(a == b, "{name} differs between --jobs 1 and --jobs 2");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The port of the Foxglove server `child` announces on stderr; the rest of stderr is drained.
fn foxglove_port(child: &mut Child) -> u16 {
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    let port = loop {
        line.clear();
        assert!(err.read_line(&mut line).unwrap() > 0, "no server line");
        if let Some(rest) = line.trim().strip_prefix("sim: serving Foxglove on ws://") {
            break rest.rsplit(':').next().unwrap().parse().unwrap();
        }
    };
    std::thread::spawn(move || std::io::copy(&mut err, &mut std::io::sink()));
    port
}

/// Polls `sub` until `child` has ended; the number of records received.
fn drain_until_exit(sub: &sim::live::LiveSubscriber, child: &mut Child) -> usize {
    let (mut received, t0) = (0, Instant::now());
    loop {
        let ended = child.try_wait().unwrap().is_some();
        while sub.try_recv().unwrap().is_some() {
            received += 1;
        }
        if ended {
            return received;
        }
        assert!(t0.elapsed() < Duration::from_secs(300), "run did not end");
        std::thread::sleep(Duration::from_micros(500));
    }
}

/// One built-in scenario, recorded plain and then with everything that must not matter at
/// once: `--realtime` pacing, a live iceoryx2 subscriber, a Foxglove client connected and
/// subscribed, and a SIGSTOP/SIGCONT pause mid-run. The two `run.mcap` must be equal.
fn all_conditions(name: &str, dir: &Path) {
    let firmware = !BUILTIN
        .iter()
        .any(|(n, t)| *n == name && t.contains("kind = \"chapter4\""));
    let args = |out: &Path, extra: &[&str]| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_sim"));
        c.args(["run", name, "--quiet"]);
        if firmware {
            c.arg("--record-bus");
        }
        c.args(extra).arg("--out").arg(out);
        c
    };
    let plain_dir = dir.join(format!("{name}-plain"));
    finish(args(&plain_dir, &[]).stdout(Stdio::null()).spawn().unwrap());
    let service = format!("irb6/test/detm-all/{}/{name}", std::process::id());
    let sub = sim::live::LiveSubscriber::new(&service).unwrap();
    let watched = dir.join(format!("{name}-watched"));
    let extra = ["--realtime", "100", "--live", &service];
    let mut child = args(&watched, &extra)
        .args(["--foxglove", "127.0.0.1:0"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let port = foxglove_port(&mut child);
    let client = std::thread::spawn(move || foxglove_client(port));
    let pid = child.id().to_string();
    let pause = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(40));
        let kill = |s: &str| Command::new("kill").args([s, &pid]).status();
        let stopped = kill("-STOP").is_ok_and(|s| s.success());
        std::thread::sleep(Duration::from_millis(150));
        let _ = kill("-CONT");
        stopped
    });
    let received = drain_until_exit(&sub, &mut child);
    let stopped = pause.join().unwrap();
    finish(child);
    let (channels, _) = client.join().unwrap();
    assert!(received > 0 && channels > 0, "{name}: observed");
    assert!(stopped || received > 0, "{name}: paused or ended first");
    let plain = mcap(&plain_dir);
    let first = plain.iter().zip(&mcap(&watched)).position(|(a, b)| a != b);
    assert!(
        plain == mcap(&watched),
        "{name}: run.mcap differs under pacing + subscriber + Foxglove client + pause \
         (first difference at byte {first:?})"
    );
}

#[test]
fn every_built_in_scenario_records_the_same_paced_observed_and_paused() {
    let dir = tmp("all");
    for (name, _) in BUILTIN {
        all_conditions(name, &dir);
    }
    std::fs::remove_dir_all(&dir).ok();
}
