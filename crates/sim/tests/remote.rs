//! Remote commands (`sim::command`, `sim::live`): sent from another process (`sim command`) to
//! a running `sim run --live`, applied at a cycle boundary and visible in the very next cycle;
//! invalid ones rejected with their reason and without effect. Unique service names per test.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use firmware::StateRecord;
use serde_json::Value;
use sim::command::{self, CommandEvents, Irb6CommandV1, kind, reason};
use sim::experiments::CycleObserver;
use sim::live;
use sim::scenario::{BUILTIN, Scenario};

#[path = "support/live.rs"]
mod live_support;
use live_support::{field, unique};

/// `sim command SERVICE --seq SEQ --timeout 60 WORDS…`.
fn sim_command(service: &str, seq: u64, words: &[&str]) -> (i32, String) {
    let seq = seq.to_string();
    live_support::sim_command(
        service,
        &[&["--seq", &seq, "--timeout", "60"][..], words].concat(),
    )
}

/// fig5_2 shortened to one variant of `duration_s`, written to `dir/short.toml`.
fn short_scenario(dir: &Path, duration_s: f64) -> PathBuf {
    let text = BUILTIN.iter().find(|(n, _)| *n == "fig5_2").unwrap().1;
    let cut = text.rfind("[[variant]]").unwrap();
    // the table 3 mm below the tool: contact after ≈ 0.15 s
    let t = text[..cut]
        .replace("duration_s = 14.0", &format!("duration_s = {duration_s}"))
        .replace("position_mm = 187.0", "position_mm = 3.0");
    assert!(t.contains(&format!("duration_s = {duration_s}")) && t.contains("= 3.0"));
    let p = dir.join("short.toml");
    std::fs::write(&p, t).unwrap();
    p
}

#[test]
fn a_force_change_from_another_process_takes_effect_in_the_next_cycle_invalid_ones_change_nothing()
{
    let dir = std::env::temp_dir().join(unique("sim-remote"));
    std::fs::create_dir_all(&dir).unwrap();
    // 12 s at real time: room for four `sim command` processes on a loaded CI machine
    let sc = short_scenario(&dir, 12.0);
    let service = format!("irb6/test-remote/{}", unique("r"));
    let out_dir = dir.join("out");
    let child = Command::new(env!("CARGO_BIN_EXE_sim"))
        .arg("run")
        .arg(&sc)
        .args(["--quiet", "--realtime", "1", "--live", &service, "--out"])
        .arg(&out_dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // the run creates its command service before the first cycle
    let name = live::command_service_name(&service);
    let t0 = Instant::now();
    while live::CommandClient::new(&name).is_err() {
        assert!(t0.elapsed() < Duration::from_secs(60), "no command service");
        std::thread::sleep(Duration::from_millis(20));
    }
    let (rc, ok) = sim_command(&service, 11, &["set-force", "30"]);
    assert_eq!(rc, 0, "{ok}");
    assert_eq!(field(&ok, "status"), "accepted");
    assert_eq!(field(&ok, "seq"), "11");
    let eff: usize = field(&ok, "effective_index").parse().unwrap();
    let recv: usize = field(&ok, "received_run_seq").parse().unwrap();
    assert_eq!(eff, recv + 1);
    // invalid: NaN, out of range, (3.31) violated (wp/wd = 5/0.1 = 50 ≥ 2·1·20 = 40)
    // NaN is refused by `sim command` itself, before anything is sent (issue 15)
    let (rc, nan) = sim_command(&service, 12, &["set-force", "nan"]);
    assert_eq!(rc, 2, "{nan}");
    assert!(
        nan.contains("pressing_force_n = `nan`: not a finite number"),
        "{nan}"
    );
    let (rc, big) = sim_command(&service, 13, &["set-force", "1000"]);
    assert_eq!(
        (rc, field(&big, "reason")),
        (3, reason::OUT_OF_RANGE.to_string()),
        "{big}"
    );
    assert_eq!(
        (field(&big, "value"), field(&big, "max")),
        ("1000".into(), "150".into())
    );
    let gains = [
        "z", "0.11", "0.03", "3e-5", "5e-5", "1e-8", "1e-8", "5", "0.1", "1", "20",
    ];
    let (rc, ly) = sim_command(&service, 14, &[&["set-gains"][..], &gains].concat());
    assert_eq!(
        (rc, field(&ly, "reason")),
        (3, reason::LYAPUNOV.to_string()),
        "{ly}"
    );
    assert!(ly.contains("(3.31)"), "{ly}");
    let late: usize = field(&ly, "effective_index").parse().unwrap();
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // (the NaN never left `sim command`)
    assert!(stdout.contains("1 accepted, 2 rejected"), "{stdout}");

    // the trace: fR = 10 N up to the cycle the command was read in, 30 N from the next one on
    // (the rejected ones changed nothing: still 30, finite)
    let csv = std::fs::read_to_string(out_dir.join("trace_0_impedance_1_6_32_10.csv")).unwrap();
    let fr: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    assert!(late < fr.len(), "the commands arrived during the run");
    assert!(
        fr[..eff].iter().all(|&f| f == 10.0),
        "before: {:?}",
        &fr[eff - 2..eff]
    );
    assert!(
        fr[eff..].iter().all(|&f| f == 30.0),
        "after: {:?}",
        &fr[eff..eff + 2]
    );

    // the recording: three command messages, the state at run_seq eff shows 30 N, a log line each
    let buf = std::fs::read(out_dir.join("run.mcap")).unwrap();
    let mut cmds = Vec::new();
    let mut state_fr = std::collections::BTreeMap::new();
    let mut logs = Vec::new();
    let mut schemas = std::collections::HashMap::new();
    for m in mcap::MessageStream::new(&buf).unwrap() {
        let m = m.unwrap();
        let v: Value = sim::outputs::record::decode::decode_message(&mut schemas, &m).unwrap();
        match m.channel.topic.as_str() {
            "/irb6/v0/commands" => cmds.push(v),
            "/irb6/v0/state" => {
                let s = v["run_seq"].as_u64().unwrap();
                if s + 1 >= eff as u64 && s <= eff as u64 {
                    state_fr.insert(s, v["force_ref_n"]["z"].as_f64().unwrap());
                }
            }
            "/irb6/v0/log" => logs.push(v["message"].as_str().unwrap().to_owned()),
            _ => {}
        }
    }
    // three: the NaN never left `sim command` (the run's own NaN rejection is pinned
    // in-process by `rejected_commands_leave_the_run_bit_identical_valid_ones_change_it`)
    assert_eq!(cmds.len(), 3);
    assert_eq!(cmds[0]["accepted"], true);
    assert_eq!(cmds[0]["effective_run_seq"], eff as u64);
    assert!(cmds[1..].iter().all(|c| c["accepted"] == false));
    assert_eq!(cmds[1]["reason_code"], reason::OUT_OF_RANGE);
    assert_eq!(cmds[2]["reason_code"], reason::LYAPUNOV);
    // 1-DOF: the record holds the axis's reference in the thesis convention (pressing > 0)
    assert_eq!(state_fr[&(eff as u64 - 1)], 10.0);
    assert_eq!(state_fr[&(eff as u64)], 30.0);
    assert!(
        logs.iter()
            .any(|l| l.starts_with("command #11 accepted: set-force 30 N"))
    );
    assert!(
        logs.iter()
            .any(|l| l.starts_with("command #14 rejected: Lyapunov"))
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Sends fixed requests at fixed cycles through `validate` + `apply` (what the server does),
/// in-process, so two runs can be compared bit for bit.
struct Inject {
    at: Vec<(u64, Irb6CommandV1)>,
    n: u64,
    results: Vec<Result<(), command::Rejection>>,
}

impl CycleObserver for Inject {
    fn cycle(&mut self, _rec: &StateRecord, _contact_normal_n: f64) {
        self.n += 1;
    }
    fn between_cycles(
        &mut self,
        fw: &mut firmware::Firmware,
        rec: &StateRecord,
        _out: &mut CommandEvents,
    ) {
        for (at, c) in &self.at {
            if *at == self.n {
                let l = command::CommandLimits::from_firmware(fw.config());
                self.results
                    .push(command::handle(fw, rec, &l, c).map(|_| ()));
            }
        }
    }
}

fn req(k: u32, arg: u32, v: &[f64]) -> Irb6CommandV1 {
    let mut c = Irb6CommandV1 {
        kind: k,
        arg,
        ..Irb6CommandV1::default()
    };
    c.values[..v.len()].copy_from_slice(v);
    c
}

#[test]
fn rejected_commands_leave_the_run_bit_identical_valid_ones_change_it() {
    let dir = std::env::temp_dir().join(unique("sim-remote-inproc"));
    std::fs::create_dir_all(&dir).unwrap();
    let sc = Scenario::load(short_scenario(&dir, 1.5).to_str().unwrap()).unwrap();
    let run = |at: Vec<(u64, Irb6CommandV1)>| {
        let mut o = Inject {
            at,
            n: 0,
            results: Vec::new(),
        };
        let r = sim::experiments::run_observed(&sc, 3, &mut |_| {}, &mut o).unwrap();
        (r.variants[0].rows.clone(), o.results)
    };
    let (base, _) = run(Vec::new());
    let g = [0.11, 0.03, 3e-5, 5e-5, 1e-8, 1e-8, 5.0, 2.0, 1.0, 20.0];
    let mut lyap = g;
    lyap[7] = 0.1; // wp/wd = 50 ≥ 2ζω = 40
    let bad = vec![
        (100, req(kind::SET_FORCE, 0, &[f64::NAN])),
        (100, req(kind::SET_FORCE, 0, &[-5.0])),
        (150, req(kind::SET_GAINS, 2, &lyap)),
        (
            150,
            req(kind::SET_IMPEDANCE, 2, &[1.0, 6.32, f64::INFINITY]),
        ),
        (200, req(kind::SET_IMPEDANCE, 0, &[1.0, 6.32, 10.0])), // x in 1-DOF: wrong mode
        (200, req(kind::STOP, 7, &[])),
        (200, req(kind::SET_GAINS, 0, &g)), // x gains in 1-DOF: no such axis running
    ];
    let (rows, res) = run(bad);
    assert_eq!(res.len(), 7);
    // x gains in 1-DOF: rejected as not fitting the mode, with the reason (issue 15)
    let r6 = res[6].as_ref().unwrap_err();
    assert!(matches!(r6, command::Rejection::NotInMode { .. }), "{r6:?}");
    assert_eq!(r6.code(), reason::FIRMWARE);
    assert!(
        r6.to_string().contains("does not fit the running mode"),
        "{r6}"
    );
    assert!(res.iter().all(Result::is_err), "{res:?}");
    assert_eq!(rows, base, "rejected commands changed the run");
    // valid gains (the §4 set with a slower reference model) and impedance do change it
    let mut slow = g;
    slow[9] = 10.0;
    let (rows, res) = run(vec![
        (150, req(kind::SET_GAINS, 2, &slow)),
        (150, req(kind::SET_IMPEDANCE, 2, &[1.0, 5.0, 3.0])),
    ]);
    assert!(res.iter().all(Result::is_ok), "{res:?}");
    assert_eq!(
        rows[..150],
        base[..150],
        "nothing changes before the boundary"
    );
    assert_ne!(rows[150], base[150], "the change shows in the next cycle");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn three_axis_force_references_and_a_stop_apply_at_the_next_cycle() {
    let sc = Scenario::load("fig5_5").unwrap();
    let mut sc = sc;
    sc.duration_s = 1.5;
    sc.variants.truncate(1);
    let mut o = Inject {
        at: vec![
            (60, req(kind::SET_FORCE_AXES, 0, &[5.0, -5.0, -30.0])),
            (90, req(kind::SET_FORCE, 0, &[20.0])), // z only: x, y kept
            (120, req(kind::STOP, 1, &[])),
        ],
        n: 0,
        results: Vec::new(),
    };
    struct Modes(Vec<u32>);
    impl CycleObserver for Modes {
        fn cycle(&mut self, rec: &StateRecord, _c: f64) {
            self.0.push(rec.mode);
        }
    }
    let mut modes = Modes(Vec::new());
    let r = sim::experiments::run_observed(
        &sc,
        1,
        &mut |_| {},
        &mut sim::experiments::Tee(vec![&mut o, &mut modes]),
    )
    .unwrap();
    assert!(o.results.iter().all(Result::is_ok), "{:?}", o.results);
    let a = &r.variants[0].axes;
    assert_eq!(a[59].fr_n, sc.task.unwrap().reference_n);
    assert_eq!(a[60].fr_n, [5.0, -5.0, -30.0]);
    assert_eq!(a[89].fr_n, [5.0, -5.0, -30.0]);
    assert_eq!(a[90].fr_n, [5.0, -5.0, -20.0]);
    let force3 = firmware::Mode::Force3Axis.code();
    assert_eq!(modes.0[119], force3);
    assert_eq!(modes.0[120], firmware::Mode::Stopped.code());
    // the stop ended the variant cleanly at that cycle (issue 15)
    assert_eq!(a.len(), 121);
}
