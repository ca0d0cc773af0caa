//! MCAP recording and iceoryx2 publishing: counts, order, events, a subscriber in another
//! process, and a SIGKILLed run's file. Service names are unique per test and process.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;
use sim::scenario::Scenario;

fn tmp(name: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let d = std::env::temp_dir().join(format!("sim-live-{name}-{}-{nanos}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// (topic, sequence, log_time, JSON) of every message a streaming reader yields, and the
/// error it stopped with (None = clean end).
type Msgs = Vec<(String, u32, u64, Value)>;

/// The recorded value is the run's, bit for bit (protobuf doubles).
fn close(v: &Value, x: f64) -> bool {
    v.as_f64().unwrap().to_bits() == x.to_bits()
}
fn read_stream(path: &Path) -> (Msgs, Option<String>) {
    let buf = std::fs::read(path).unwrap();
    let mut out = Vec::new();
    let stream = match mcap::MessageStream::new(&buf) {
        Ok(s) => s,
        Err(e) => return (out, Some(e.to_string())),
    };
    let mut schemas = std::collections::HashMap::new();
    for m in stream {
        match m {
            Ok(m) => out.push((
                m.channel.topic.clone(),
                m.sequence,
                m.log_time,
                sim::outputs::record::decode::decode_message(&mut schemas, &m)
                    .expect("every message decodes with its schema"),
            )),
            Err(e) => return (out, Some(e.to_string())),
        }
    }
    (out, None)
}

#[test]
fn recording_has_one_state_message_per_cycle_events_and_metadata() {
    let sc = Scenario::load("fig4_4").unwrap();
    let dir = tmp("rec");
    let path = dir.join("run.mcap");
    let mut rec = sim::outputs::record::Recorder::start(&path, &sc, 3, Default::default()).unwrap();
    let res = sim::experiments::run_observed(&sc, 3, &mut |_| {}, &mut rec).unwrap();
    let stats = rec.finish().unwrap();
    let rows = &res.variants[0].rows;
    assert_eq!(stats.state_messages, rows.len() as u64);
    // (waits depend on the machine: counted and reported, never a loss)

    let (msgs, err) = read_stream(&path);
    assert!(err.is_none(), "{err:?}");
    let state: Vec<_> = msgs.iter().filter(|m| m.0 == "/irb6/v0/state").collect();
    assert_eq!(state.len(), rows.len());
    for (i, (m, row)) in state.iter().zip(rows).enumerate() {
        assert_eq!(m.1 as usize, i, "sequence");
        assert_eq!(m.3["run_seq"], i);
        // the recorded values are the run's (z = the 1-DOF axis)
        assert!(close(&m.3["f_mm"]["z"], row.f_mm));
        assert!(close(&m.3["e_n"]["z"], row.e_n));
        assert_eq!(m.3["contact_z"] == 1, row.in_contact);
    }
    assert!(
        state.windows(2).all(|w| w[1].2 > w[0].2),
        "log times increase"
    );
    let logs: Vec<&str> = msgs
        .iter()
        .filter(|m| m.0 == "/irb6/v0/log")
        .map(|m| m.3["message"].as_str().unwrap())
        .collect();
    assert!(
        logs.iter().any(|l| l.starts_with("contact z made")),
        "{logs:?}"
    );
    assert!(logs.last().unwrap().contains("finished"), "{logs:?}");
    assert_eq!(logs.len() as u64, stats.log_messages);

    // summary, chunk compression and metadata
    let buf = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&buf).unwrap().expect("summary section");
    let st = summary.stats.expect("statistics");
    assert_eq!(
        st.message_count,
        stats.state_messages + stats.log_messages + stats.wrench_messages
    );
    assert!(!summary.chunk_indexes.is_empty());
    assert!(
        summary
            .chunk_indexes
            .iter()
            .all(|c| c.compression.is_empty())
    );
    let mut metas = Vec::new();
    for r in mcap::read::LinearReader::new(&buf).unwrap() {
        if let mcap::records::Record::Metadata(m) = r.unwrap() {
            metas.push(m);
        }
    }
    let run = metas.iter().find(|m| m.name == "irb6_run").unwrap();
    assert_eq!(run.metadata["scenario"], "fig4_4");
    assert_eq!(run.metadata["seed"], "3");
    assert_eq!(run.metadata["sim_version"], env!("CARGO_PKG_VERSION"));
    let fin = metas.iter().find(|m| m.name == "irb6_recording").unwrap();
    assert_eq!(fin.metadata["state_messages"], rows.len().to_string());
    std::fs::remove_dir_all(&dir).ok();
}

/// A file that takes 10 ms for every write: a disk slower than the loop.
struct SlowFile(std::fs::File);

impl std::io::Write for SlowFile {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        std::thread::sleep(Duration::from_millis(10));
        self.0.write(b)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.0.flush()
    }
}

impl std::io::Seek for SlowFile {
    fn seek(&mut self, to: std::io::SeekFrom) -> std::io::Result<u64> {
        self.0.seek(to)
    }
}

#[test]
fn a_full_queue_makes_the_loop_wait_and_count_never_drop() {
    // a 1-segment queue in front of a slow disk: the loop waits and counts, nothing is lost
    let sc = Scenario::load("fig4_4").unwrap();
    let dir = tmp("queue");
    let path = dir.join("run.mcap");
    let cfg = sim::outputs::record::RecordConfig {
        queue_segments: 1,
        ..Default::default()
    };
    let slow = Box::new(SlowFile(std::fs::File::create(&path).unwrap()));
    let mut rec =
        sim::outputs::record::Recorder::start_with_sink(&path, slow, &sc, 1, cfg).unwrap();
    let res = sim::experiments::run_observed(&sc, 1, &mut |_| {}, &mut rec).unwrap();
    let stats = rec.finish().unwrap();
    assert!(stats.queue_full_waits > 0, "{stats:?}");
    assert!(stats.to_string().contains("DISK FELL BEHIND"), "{stats}");
    let (msgs, err) = read_stream(&path);
    assert!(err.is_none());
    let n = msgs.iter().filter(|m| m.0 == "/irb6/v0/state").count();
    assert_eq!(n, res.variants[0].rows.len());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_subscriber_in_another_process_receives_every_cycle_in_order() {
    let service = format!(
        "irb6/test/{}/{}",
        std::process::id(),
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos())
    );
    // subscribe first (history 0: a later subscriber would miss the first cycles)
    let sub = sim::live::LiveSubscriber::new(&service).unwrap();
    let dir = tmp("live");
    let mut child = Command::new(env!("CARGO_BIN_EXE_sim"))
        .args([
            "run",
            "fig5_2",
            "--quiet",
            "--realtime",
            "20",
            "--live",
            &service,
        ])
        .arg("--out")
        .arg(&dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut got = Vec::new();
    let t0 = Instant::now();
    loop {
        while let Some(r) = sub.try_recv().unwrap() {
            got.push(r);
        }
        if child.try_wait().unwrap().is_some() {
            while let Some(r) = sub.try_recv().unwrap() {
                got.push(r);
            }
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(120), "run did not end");
        std::thread::sleep(Duration::from_micros(500));
    }
    let wall_s = t0.elapsed().as_secs_f64();
    // --realtime 20: 2 × 14 s simulated take at least 1.4 s
    assert!(wall_s >= 1.35, "paced run took {wall_s} s");
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let sc = Scenario::load("fig5_2").unwrap();
    let per_variant = (sc.duration_s / sc.controller_dt_s).round() as usize;
    let expected = per_variant * sc.variants.len();
    assert!(
        stdout.contains(&format!("published {expected} records")),
        "{stdout}"
    );
    assert_eq!(got.len(), expected, "every cycle received");
    for (i, r) in got.iter().enumerate() {
        assert_eq!(r.run_seq, i as u64, "in order");
        assert_eq!(r.variant as usize, i / per_variant);
    }
    assert!(
        got.windows(2)
            .filter(|w| w[0].variant == w[1].variant)
            .all(|w| w[1].record.time_s > w[0].record.time_s
                && w[1].record.cycle == w[0].record.cycle + 1)
    );
    // the same values as the recording of the same run
    let (msgs, err) = read_stream(&dir.join("run.mcap"));
    assert!(err.is_none());
    let state: Vec<_> = msgs.iter().filter(|m| m.0.ends_with("/state")).collect();
    assert_eq!(state.len(), expected);
    for m in state.iter().step_by(97) {
        let r = &got[m.3["run_seq"].as_u64().unwrap() as usize];
        assert!(close(&m.3["f_mm"]["z"], r.record.f_mm[2]));
        assert!(close(
            &m.3["force_filtered_n"]["z"],
            r.record.force_filtered_n[2]
        ));
        assert!(close(&m.3["contact_normal_n"], r.contact_normal_n));
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_sigkilled_run_leaves_a_file_readable_up_to_its_last_finished_chunk() {
    let dir = tmp("kill");
    // 20 s simulated at 4× real time: ≈ 5 s, killed after ≥ 4 chunks reached the file
    let mut child = Command::new(env!("CARGO_BIN_EXE_sim"))
        .args(["run", "fig5_4", "--quiet", "--realtime", "4"])
        .arg("--out")
        .arg(&dir)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // the run writes into its partial folder beside `dir` (the atomic output folder); a
    // killed run's recording stays there
    let name = dir.file_name().unwrap().to_string_lossy().into_owned();
    let path = dir
        .parent()
        .unwrap()
        .join(format!(".{name}.partial-{}", child.id()))
        .join("run.mcap");
    let t0 = Instant::now();
    // (chunks are uncompressed: 4 chunks = 4 × the default 64 KiB)
    let four_chunks = 4 * sim::outputs::record::DEFAULT_CHUNK_SIZE_BYTES;
    while std::fs::metadata(&path).map_or(0, |m| m.len()) < four_chunks {
        assert!(t0.elapsed() < Duration::from_secs(60), "no data written");
        assert!(child.try_wait().unwrap().is_none(), "ended before the kill");
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL on Unix
    let status = child.wait().unwrap();
    assert!(!status.success());
    let (msgs, err) = read_stream(&path);
    assert!(
        err.is_some(),
        "a killed file has no end: the reader must say so"
    );
    let state: Vec<_> = msgs.iter().filter(|m| m.0 == "/irb6/v0/state").collect();
    // everything before the open chunk is there, complete and in order
    assert!(state.len() >= 100, "{} messages, {err:?}", state.len());
    let sc = Scenario::load("fig5_4").unwrap();
    assert!(state.len() < (sc.duration_s / sc.controller_dt_s) as usize);
    for (i, m) in state.iter().enumerate() {
        assert_eq!(m.1 as usize, i);
        assert_eq!(m.3["run_seq"], i);
        assert!(m.3["time_s"].is_number());
    }
    let logs = msgs.iter().filter(|m| m.0 == "/irb6/v0/log").count();
    assert!(logs >= 1, "the start log is in the first chunk");
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_dir_all(path.parent().unwrap()).ok();
}

#[test]
fn sim_monitor_prints_the_live_values_of_a_run() {
    use std::io::{BufRead, BufReader};
    let service = format!("irb6/test-monitor/{}", std::process::id());
    let sc = Scenario::load("fig5_2").unwrap();
    let expected = (sc.duration_s / sc.controller_dt_s).round() as usize * sc.variants.len();
    let mut mon = Command::new(env!("CARGO_BIN_EXE_sim"))
        .args(["monitor", &service, "--idle-exit", "5", "--count"])
        .arg(expected.to_string())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // wait until it listens (history 0)
    let mut err = BufReader::new(mon.stderr.take().unwrap());
    let mut line = String::new();
    err.read_line(&mut line).unwrap();
    assert!(line.contains("listening"), "{line}");
    let dir = tmp("monitor");
    let run = Command::new(env!("CARGO_BIN_EXE_sim"))
        .args([
            "run",
            "fig5_2",
            "--quiet",
            "--realtime",
            "20",
            "--live",
            &service,
        ])
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    assert!(run.status.success());
    let out = mon.wait_with_output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains(&format!("received {expected} records (0 sequence gaps)")),
        "{text}"
    );
    // a header and value lines
    assert!(text.lines().next().unwrap().contains("Fz_n"));
    assert!(text.lines().next().unwrap().ends_with("lat_ms"));
    assert!(text.lines().count() > 5, "{text}");
    // the latency summary: 0 <= median <= p99 <= max, and below 5 s on any machine
    let last = text.lines().last().unwrap();
    let ms: Vec<f64> = last
        .split(' ')
        .filter_map(|w| w.parse::<f64>().ok())
        .collect();
    assert!(
        last.starts_with("latency publish -> receive: median"),
        "{last}"
    );
    assert!(
        ms.len() >= 3 && 0.0 <= ms[0] && ms[0] <= ms[1] && ms[1] <= ms[2] && ms[2] < 5000.0,
        "{last}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn mode_changes_contacts_faults_and_errors_are_logged_with_levels() {
    use firmware::{Mode, StateRecord, flags};
    use sim::experiments::CycleObserver;
    let sc = Scenario::load("fig5_2").unwrap();
    let dir = tmp("events");
    let path = dir.join("run.mcap");
    let mut rec = sim::outputs::record::Recorder::start(&path, &sc, 1, Default::default()).unwrap();
    rec.begin_variant(0, &sc.variants[0]);
    let mut r = StateRecord {
        mode: Mode::Idle.code(),
        ..StateRecord::default()
    };
    let script: [(u32, u32, u32); 6] = [
        (Mode::Idle.code(), 0, 0),
        (Mode::ForceZ1Dof.code(), 0, 0),
        (
            Mode::ForceZ1Dof.code(),
            flags::CONTACT_Z | flags::CONTACT_X,
            0,
        ),
        (Mode::ForceZ1Dof.code(), flags::CONTACT_X, 0),
        (Mode::Fault.code(), flags::CONTACT_X, 1 << 3),
        (Mode::Fault.code(), flags::CONTACT_X, 0),
    ];
    for (n, (mode, fl, new_faults)) in script.into_iter().enumerate() {
        r.time_s = n as f64 * 0.0049;
        r.mode = mode;
        r.flags = fl;
        r.new_fault_bits = new_faults;
        r.fault_bits |= new_faults;
        rec.cycle(&r, 1.0);
    }
    let err = sim::SimError::Diverged {
        t_s: 0.0245,
        message: "firmware fault: test".to_owned(),
    };
    rec.end_variant(0, Err(&err));
    let stats = rec.finish().unwrap();
    assert_eq!(stats.state_messages, 6);
    let (msgs, e) = read_stream(&path);
    assert!(e.is_none());
    let logs: Vec<(u64, String)> = msgs
        .iter()
        .filter(|m| m.0 == "/irb6/v0/log")
        .map(|m| {
            (
                m.3["level"].as_u64().unwrap(),
                m.3["message"].as_str().unwrap().to_owned(),
            )
        })
        .collect();
    let expect: [(u64, &str); 8] = [
        (2, "variant 0 starts in mode Idle"),
        (2, "mode Idle -> ForceZ1Dof"),
        (2, "contact x made"),
        (2, "contact z made"),
        (3, "contact z lost"),
        (4, "mode ForceZ1Dof -> Fault"),
        (4, "fault bits 0x00000008"),
        (
            4,
            "variant 0 stopped: simulation failed at t = 0.0245 s: firmware fault: test",
        ),
    ];
    assert_eq!(logs.len(), expect.len(), "{logs:?}");
    for ((lvl, msg), (el, em)) in logs.iter().zip(expect) {
        assert_eq!(*lvl, el, "{msg}");
        assert!(msg.starts_with(em), "{msg} vs {em}");
    }
    // a log's foxglove timestamp equals its log time
    let first = msgs.iter().find(|m| m.0 == "/irb6/v0/log").unwrap();
    let ts = &first.3["timestamp"];
    assert_eq!(
        ts["seconds"].as_u64().unwrap() * 1_000_000_000 + ts["nanos"].as_u64().unwrap(),
        first.2
    );
    std::fs::remove_dir_all(&dir).ok();
}
