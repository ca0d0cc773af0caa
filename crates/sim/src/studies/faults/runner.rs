//! The fault runner: one clone of the base state, its faults injected at their cycle
//! boundaries, the whole experiment recorded into `run.mcap` (and published live for the
//! subscriber fault), every outcome observed cycle by cycle, then read back from the file and
//! judged.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use firmware::StateRecord;

use super::base::Base;
use super::inject::{self, Active};
use super::outcome::{FaultOutcome, Observed, judge};
use super::sink::FailingFile;
use crate::error::SimError;
use crate::experiments::CycleObserver;
use crate::experiments::rig::fw_err;
use crate::live::{LivePublisher, LiveSubscriber};
use crate::outputs::record::{RecordConfig, Recorder};
use crate::scenario::faults::{Expected, FaultSpec, Injection};

/// Options of a fault run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Simulated time after the last injection, s.
    pub post_s: f64,
    /// `sim` executable to spawn a `sim monitor` subscriber process for `subscriber_killed`
    /// (otherwise an in-process subscriber is dropped).
    pub monitor_exe: Option<PathBuf>,
}

/// What [`read_back`] finds: state `run_seq`s, log texts, command messages.
type ReadBack = (Vec<u64>, Vec<String>, Vec<serde_json::Value>);

/// Reads a (possibly truncated) MCAP file: the `run_seq` of every state message, every
/// log message text and every `/commands` message, until the first read error.
fn read_back(path: &Path) -> ReadBack {
    let Ok(buf) = std::fs::read(path) else {
        return (Vec::new(), Vec::new(), Vec::new());
    };
    let (mut seqs, mut logs, mut commands) = (Vec::new(), Vec::new(), Vec::new());
    let Ok(stream) = mcap::MessageStream::new(&buf) else {
        return (seqs, logs, commands);
    };
    let mut schemas = std::collections::HashMap::new();
    for m in stream {
        let Ok(m) = m else { break };
        let Ok(v) = crate::outputs::record::decode::decode_message(&mut schemas, &m) else {
            continue;
        };
        if m.channel.topic.ends_with("/state") {
            seqs.push(v["run_seq"].as_u64().unwrap_or(u64::MAX));
        } else if m.channel.topic.ends_with("/commands") {
            commands.push(v);
        } else if let Some(s) = v["message"].as_str() {
            logs.push(s.to_owned());
        }
    }
    (seqs, logs, commands)
}

fn unique_service(tag: &str) -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    format!("irb6/faults/{tag}/{}/{nanos}", std::process::id())
}

/// The subscriber of a `subscriber_killed` run.
enum Subscriber {
    Process(std::process::Child),
    InProcess(LiveSubscriber),
}

/// The live side of a `subscriber_killed` run: the publisher, the subscriber to kill, and the
/// publisher's failure count when it was killed.
struct Live {
    publisher: LivePublisher,
    subscriber: Option<Subscriber>,
    failed_at_kill: u64,
}

impl Live {
    /// A publisher on a fresh service and its subscriber: a `sim monitor` process of
    /// `monitor_exe`, else an in-process one.
    fn open(monitor_exe: Option<&PathBuf>) -> Result<Self, SimError> {
        let service = unique_service("sub");
        let publisher = LivePublisher::new(&service)?;
        let subscriber = match monitor_exe {
            Some(exe) => Subscriber::Process(
                std::process::Command::new(exe)
                    .args(["monitor", &service, "--idle-exit", "30"])
                    .stdout(std::process::Stdio::null())
                    .stderr(std::process::Stdio::null())
                    .spawn()
                    .map_err(|e| fw_err(format!("spawning the monitor: {e}")))?,
            ),
            None => Subscriber::InProcess(LiveSubscriber::new(&service)?),
        };
        Ok(Self {
            publisher,
            subscriber: Some(subscriber),
            failed_at_kill: 0,
        })
    }

    /// Kills (or drops) the subscriber; the publisher goes on.
    fn kill_subscriber(&mut self) {
        self.failed_at_kill = self.publisher.stats().failed;
        match self.subscriber.take() {
            Some(Subscriber::Process(mut c)) => {
                let _ = c.kill();
                let _ = c.wait();
            }
            Some(Subscriber::InProcess(s)) => drop(s),
            None => {}
        }
    }
}

/// The recorder of a fault run into `path`: a [`FailingFile`] switched by `fail` when a
/// recording fault is among `specs`, else the plain file.
fn open_recorder(
    path: &Path,
    specs: &[FaultSpec],
    sc: &crate::scenario::Scenario,
    fail: &Arc<AtomicBool>,
) -> Result<Recorder, SimError> {
    match specs.iter().find(|s| s.injection.is_recording()) {
        Some(s) => {
            let f = std::fs::File::create(path).map_err(|e| SimError::Output {
                path: path.to_path_buf(),
                message: e.to_string(),
            })?;
            let disk_full = matches!(s.injection, Injection::RecordingDiskFull);
            Recorder::start_with_sink(
                path,
                Box::new(FailingFile::new(f, Arc::clone(fail), disk_full)),
                sc,
                1,
                RecordConfig::default(),
            )
        }
        None => Recorder::start(path, sc, 1, RecordConfig::default()),
    }
}

/// A fault run in progress.
struct FaultRun {
    b: Base,
    dt: f64,
    end_cycle: usize,
    path: PathBuf,
    recorder: Recorder,
    /// the [`FailingFile`]'s switch
    fail: Arc<AtomicBool>,
    live: Option<Live>,
    /// faults not injected yet, by time
    pending: Vec<FaultSpec>,
    active: Vec<Active>,
    outcomes: Vec<FaultOutcome>,
    /// the cycle at which a slowed bus is restored
    restore_io: Option<usize>,
    fault_logged_any: bool,
    /// the last record before the cycle boundary (what the command service sees)
    last_rec: StateRecord,
}

impl FaultRun {
    /// Clones `base`, opens the recording (and the live side), records every cycle of the
    /// base first.
    fn start(
        base: &Base,
        specs: &[FaultSpec],
        dir: &Path,
        opts: &RunOptions,
    ) -> Result<Self, SimError> {
        let b = base.clone();
        let dt = b.sc.controller_dt_s;
        let last_t = specs.iter().map(|s| s.time_s).fold(b.time_s(), f64::max);
        let end_cycle = ((last_t + opts.post_s) / dt).round() as usize;
        let path = dir.join("run.mcap");
        std::fs::create_dir_all(dir).map_err(|e| SimError::Output {
            path: dir.to_path_buf(),
            message: e.to_string(),
        })?;
        let fail = Arc::new(AtomicBool::new(false));
        let mut recorder = open_recorder(&path, specs, &b.sc, &fail)?;
        let wants_live = specs
            .iter()
            .any(|s| matches!(s.injection, Injection::SubscriberKilled));
        let mut live = if wants_live {
            Some(Live::open(opts.monitor_exe.as_ref())?)
        } else {
            None
        };
        recorder.begin_variant(0, &b.variant);
        if let Some(l) = live.as_mut() {
            l.publisher.begin_variant(0, &b.variant);
        }
        for (r, c) in &b.history {
            recorder.cycle(r, *c);
            if let Some(l) = live.as_mut() {
                l.publisher.cycle(r, *c);
            }
        }
        let mut pending: Vec<FaultSpec> = specs.to_vec();
        pending.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        let last_rec = b.history.last().map_or_else(|| *b.rig.fw.record(), |h| h.0);
        Ok(Self {
            b,
            dt,
            end_cycle,
            path,
            recorder,
            fail,
            live,
            pending,
            active: Vec::new(),
            outcomes: Vec::new(),
            restore_io: None,
            fault_logged_any: false,
            last_rec,
        })
    }

    /// Injects `spec` at run cycle `k` (experiment time `t`) and logs it into the recording.
    fn inject(&mut self, spec: FaultSpec, k: usize, t: f64) {
        let mut command_event = None;
        let frozen_v = inject::adc_inputs(&self.b.rig);
        let window_end = self.pending.first().map_or(self.end_cycle, |s| {
            ((s.time_s / self.dt) - 1e-9).ceil().max(0.0) as usize
        });
        let mut out = FaultOutcome::injected(spec, k, t, window_end);
        let mut msg = format!(
            "fault injected: {} {:?}",
            spec.injection.name(),
            spec.injection
        );
        match spec.injection {
            Injection::SetpointNan | Injection::SetpointOutOfRange { .. } => {
                let (ev, rejection) = inject::setpoint(
                    &mut self.b.rig.fw,
                    &self.last_rec,
                    k,
                    &spec.injection,
                    &mut msg,
                );
                if rejection.is_some() {
                    out.rejection = rejection;
                    out.detected_cycle = Some(k);
                }
                command_event = Some(ev);
            }
            Injection::RecordingDiskFull | Injection::RecordingWriteError => {
                // the event goes in first: it is the last thing the healthy sink takes
                // the disk fills up right after the injection event reached it: the
                // recorder is synced first so the campaign is deterministic (a disk that
                // fills at an arbitrary moment also loses the open chunk, the open segment
                // and the file's block buffer: docs/errata/sim.md)
                self.recorder.log_event(t, true, &msg);
                self.recorder.sync();
                self.fail.store(true, Ordering::Relaxed);
            }
            Injection::SubscriberKilled => {
                if let Some(l) = self.live.as_mut() {
                    l.kill_subscriber();
                }
            }
            _ => inject::machine(&mut self.b.rig, &spec.injection, k, &mut self.restore_io),
        }
        if !spec.injection.is_recording() {
            self.recorder.log_event(
                t,
                !matches!(spec.injection.expected(), Expected::Continue),
                &msg,
            );
        }
        if let Some(ev) = command_event.take() {
            self.recorder.command(&ev);
        }
        self.active.push(Active {
            spec,
            cycle: k,
            frozen_v,
        });
        self.outcomes.push(out);
    }

    /// Run cycle `k`: the plant to its time, the due injections, the overrides, the
    /// firmware's cycle, the record, and what every open fault window sees.
    fn cycle(&mut self, k: usize) -> Result<(), SimError> {
        let t = k as f64 * self.dt;
        self.b.rig.advance_to_cycle(k)?;
        // ---- the cycle boundary: new injections
        while self.pending.first().is_some_and(|s| s.time_s <= t + 1e-9) {
            let spec = self.pending.remove(0);
            self.inject(spec, k, t);
        }
        if self.restore_io == Some(k) {
            self.b
                .rig
                .twin
                .bus_mut()
                .set_io_cycle_ns(hal_isreg::xtbus::DEFAULT_IO_CYCLE_NS);
            self.restore_io = None;
        }
        inject::apply_overrides(&mut self.b.rig, &self.active, k, self.dt);
        // ---- the firmware cycle
        let rec = self.b.rig.firmware_cycle();
        self.last_rec = rec;
        let plant = self.b.rig.twin.state();
        let contact = plant.contact.normal_n;
        self.recorder.cycle(&rec, contact);
        if let Some(l) = self.live.as_mut() {
            l.publisher.cycle(&rec, contact);
        }
        if rec.new_fault_bits != 0 {
            self.fault_logged_any = true;
        }
        let dac: [f64; 5] =
            core::array::from_fn(|i| self.b.rig.twin.bus().dac_output_v(i).unwrap_or(0.0));
        let rec_finite = rec.force_filtered_n.iter().all(|v| v.is_finite())
            && rec.xc_mm.iter().all(|v| v.is_finite())
            && rec.motor_rate_cmd_deg_s.iter().all(|v| v.is_finite());
        let seen = Observed {
            rec: &rec,
            plant: &plant,
            dac: &dac,
            rec_finite,
            fw: &self.b.rig.fw,
            writer_failed: self.recorder.writer_failed(),
        };
        for o in self.outcomes.iter_mut().filter(|o| k < o.window_end_cycle) {
            o.observe(k, &seen);
        }
        Ok(())
    }

    /// Ends the run after `k` cycles: closes the recording, reads it back, completes and
    /// judges every outcome.
    fn finish(mut self, k: usize) -> Vec<FaultOutcome> {
        let live_failed = self.live.as_ref().map(|l| l.publisher.stats().failed);
        let live_failed_at_kill = self.live.as_ref().map_or(0, |l| l.failed_at_kill);
        if let Some(l) = self.live.as_mut() {
            l.publisher.end_variant(0, Ok(k));
            drop(l.subscriber.take());
        }
        self.recorder.end_variant(0, Ok(k));
        let rec_result = self.recorder.finish();
        let (seqs, logs, commands) = read_back(&self.path);
        let b = &self.b;
        let post_cycles = self.end_cycle.saturating_sub(
            self.outcomes
                .iter()
                .map(|o| o.injected_cycle)
                .max()
                .unwrap_or(0),
        );
        let first_fw_cycle = b.history.first().map_or(0, |(r, _)| r.cycle);
        for o in &mut self.outcomes {
            let from = first_fw_cycle + o.injected_cycle as u64;
            o.fault_log = b
                .rig
                .fw
                .fault_log()
                .iter()
                .filter(|e| e.cycle >= from && e.cycle < first_fw_cycle + o.window_end_cycle as u64)
                .map(|e| (e.cycle - first_fw_cycle, e.kind, e.value, e.reaction))
                .collect();
            o.cycles_total = k;
            o.recorded_cycles = seqs.len();
            o.all_cycles_before_fault_recorded = seqs.len() >= o.injected_cycle
                && seqs[..o.injected_cycle]
                    .iter()
                    .enumerate()
                    .all(|(i, &s)| s == i as u64);
            o.injection_logged = logs
                .iter()
                .any(|l| l.contains("fault injected") && l.contains(o.spec.injection.name()));
            o.fault_logged =
                self.fault_logged_any && logs.iter().any(|l| l.starts_with("fault bits"));
            o.contact_lost_logged = logs.iter().any(|l| l.starts_with("contact z lost"));
            let seq = o.injected_cycle as u64;
            o.command_recorded = commands.iter().any(|c| {
                c["seq"].as_u64() == Some(seq)
                    && c["accepted"] == serde_json::Value::Bool(false)
                    && c["reason"]
                        .as_str()
                        .is_some_and(|r| o.rejection.as_deref() == Some(r))
            });
            o.command_logged = logs
                .iter()
                .any(|l| l.starts_with(&format!("command #{seq} rejected: ")));
            if let Err(e) = &rec_result {
                o.recording_error = Some(e.to_string());
            }
            judge(o, post_cycles, live_failed.map(|f| f - live_failed_at_kill));
        }
        self.outcomes
    }
}

/// Runs the faults `specs` on a clone of `base` and records the whole experiment (every cycle
/// of `base` first) into `dir/run.mcap`; one [`FaultOutcome`] per spec. Injections at times
/// before the base's time are applied at its first cycle.
///
/// # Errors
/// Plant errors (the arm leaving its ranges), or the recorder failing to start.
pub fn run_faults(
    base: &Base,
    specs: &[FaultSpec],
    dir: &Path,
    opts: &RunOptions,
) -> Result<Vec<FaultOutcome>, SimError> {
    let mut run = FaultRun::start(base, specs, dir, opts)?;
    let mut k = run.b.history.len();
    while k < run.end_cycle {
        run.cycle(k)?;
        k += 1;
    }
    Ok(run.finish(k))
}
