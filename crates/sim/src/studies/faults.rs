//! Fault injection: `[[faults]]` in scenarios, the runner that applies them at cycle
//! boundaries, and the `sim faults` campaign with its report table.
//!
//! A fault is injected **at a firmware cycle boundary** (after the plant has advanced to the
//! cycle's time, before [`firmware::Firmware::cycle`]) into the place where it happens on the
//! real machine: the A/D inputs or the A/D card (force sensor), the twin's resolver modules
//! and encoder counters, the LM628 emulators, the bus (cycle time), the iceoryx2 command
//! service's validation path ([`crate::command::handle`] with an [`crate::command::Irb6CommandV1`],
//! the same code a remote request meets, recorded in `/irb6/v0/commands` + `foxglove.Log`),
//! the surface, and the MCAP writer. Everything else is the firmware's: detection, reaction,
//! the fault log.
//!
//! Every abrupt stop and motor off also drops the firmware's **servo-power enable** (DIO line
//! 8, `firmware::PortMap::servo_enable_line`, UNVERIFIED wiring) in the detecting cycle; the
//! twin de-energises every power stage at the next plant tick, so the table's "energised
//! after" column is 0 V and the reaction shows `servo power off +1` (cycles after the
//! detection), whatever the LM628s still output.
//!
//! # Specified reactions
//! | kind | injected as | detection (expected) | reaction |
//! |---|---|---|---|
//! | `sensor_nan` | the JR3 output is non-finite: the A/D emulator refuses it (a 12-bit code is always finite); the open input reads the positive rail | `SensorSaturated` | abrupt stop |
//! | `sensor_spike` | `volts` added to one channel for `cycles` cycles (default 8 V = 176 N on Fz) | `ForceLimit` | abrupt (protective) stop |
//! | `sensor_saturation` | one channel held at `volts` (default +10 V, the range end) | `SensorSaturated` | abrupt stop |
//! | `sensor_stuck` | all four A/D inputs frozen | `SensorStuck` after `stuck_cycles` (campaign: 12) | abrupt stop |
//! | `adc_busy_stuck` | the card's busy bit never clears | `SensorTimeout` | abrupt stop |
//! | `sensor_bias_drift` | `volts_per_s` ramp on one channel | none (no redundant force measurement): continue, warning in the MCAP log | continue; bounded by `ForceLimit` |
//! | `resolver_signal_loss` | the sine winding of one module lost (envelope gains 0, 1) | `LossOfTrack` | motor off |
//! | `resolver_excitation_loss` | both stator envelopes 0 (no excitation) | `LossOfTrack` once the motor turns | motor off |
//! | `resolver_amplitude_mismatch` | sine/cosine envelope gains `1 ± mismatch/2` | `LossOfTrack` | motor off |
//! | `encoder_lost_edges` | `edges` counts removed from one LM628 counter | `PositionError` when `edges` > the LM628 error threshold (2000) | motor off |
//! | `encoder_duplicated_edges` | `edges` counts added | none below the threshold: continue with a position offset | continue |
//! | `joint_blocked` | the joint jams (motor and load held) | `PositionError` when the following error reaches 2000 counts | motor off |
//! | `lm628_command_error` | a stray data byte with no command | `CommandError` | abrupt stop |
//! | `lm628_reset` | the chip's RST pulsed mid-run | `UnexpectedMotorOff` | motor off |
//! | `lm628_busy_stuck` | the chip's busy flag stays set (4.3 s per command) | `BusTimeout` | motor off; the hung chip keeps its last trajectory on its DAC, but the servo-power enable (not through the chip) de-energises every stage within one cycle |
//! | `cycle_overrun` | the bus slowed to `io_cycle_ns` per access for `cycles` cycles | `CycleOverrun` | smooth stop |
//! | `setpoint_nan` | command-service request `SET_FORCE_AXES (0, 0, NaN)` through [`crate::command::handle`] | rejected at once (`NonFinite`), request + reason in `/irb6/v0/commands` and the log | continue with the old reference |
//! | `setpoint_out_of_range` | `SET_FORCE_AXES (0, 0, force_n)` through [`crate::command::handle`] | rejected at once (`OutOfRange`, beyond the firmware's force limit, the service's limit too) | continue with the old reference |
//! | `surface_edge` | the table ends under the tool | contact lost (flag); the firmware re-approaches | continue (approach) |
//! | `stiffness_change` | the table's stiffness × `factor` | none needed: the adaptive law re-converges | continue |
//! | `recording_disk_full` / `recording_write_error` | the MCAP sink fails every write from the fault on | the recorder's writer thread stops ([`crate::outputs::record::Recorder::writer_failed`]) | the robot continues; the run reports the recording error naming the file |
//! | `subscriber_killed` | the iceoryx2 subscriber process is SIGKILLed | none needed | the publisher continues, nothing is recorded differently |
//!
//! A SIGKILLed simulator is covered by `tests/live_mcap.rs`
//! (`a_sigkilled_run_leaves_a_file_readable_up_to_its_last_finished_chunk`): every finished
//! chunk stays readable.

use std::io::{Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use firmware::{FaultKind, Firmware, Mode, Reaction, StateRecord, flags};

use crate::error::SimError;
use crate::experiments::CycleObserver;
use crate::experiments::firmware_3axis;
use crate::experiments::rig::{self, Rig, SetupMove, fw_err};
use crate::outputs::record::{RecordConfig, Recorder};
use crate::scenario::faults::{Expected, FaultSpec, Injection, reaction_name};
use crate::scenario::{Kind, Scenario, Variant};
use twin::Twin;
use twin::robot::RobotFile;
// ---------------------------------------------------------------------------- failing sink

/// A file that fails every write once its switch is set (disk full or an I/O error): the
/// fault-injected MCAP sink.
#[derive(Debug)]
pub struct FailingFile {
    file: std::fs::File,
    fail: Arc<AtomicBool>,
    disk_full: bool,
}

impl FailingFile {
    /// Wraps `file`; writes fail once `fail` is true, as "no space left on device"
    /// (`disk_full`) or a generic I/O error.
    #[must_use]
    pub const fn new(file: std::fs::File, fail: Arc<AtomicBool>, disk_full: bool) -> Self {
        Self {
            file,
            fail,
            disk_full,
        }
    }
}

impl Write for FailingFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.fail.load(Ordering::Relaxed) {
            return Err(if self.disk_full {
                std::io::Error::new(
                    std::io::ErrorKind::StorageFull,
                    "No space left on device (injected)",
                )
            } else {
                std::io::Error::other("Input/output error (injected)")
            });
        }
        self.file.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        if self.fail.load(Ordering::Relaxed) {
            return Err(std::io::Error::other("flush failed (injected)"));
        }
        self.file.flush()
    }
}

impl Seek for FailingFile {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.file.seek(pos)
    }
}

// ---------------------------------------------------------------------------- the runner

/// The state of a `firmware_3axis` experiment at some cycle: twin, firmware and every record
/// so far. Cloned for each fault of a campaign (all faults start from the same state).
#[derive(Debug, Clone)]
pub struct Base {
    sc: Scenario,
    variant: Variant,
    rig: Rig,
    /// every experiment cycle so far: (record, contact normal force N); empty for a
    /// streaming run ([`Base::setup`] + [`Base::step`])
    history: Vec<(StateRecord, f64)>,
    /// experiment cycles done
    n: usize,
}

/// Cycles of bit-identical A/D readings that count as a stuck sensor in fault runs (the
/// firmware default is off because a noise-free emulated A/D repeats codes; the twin's JR3
/// has 20 mV noise, ≈ 4 LSB rms).
pub const STUCK_CYCLES: u32 = 12;

/// Cycles of `|F_z| < 2 N` after an established contact that count as a lost contact in
/// fault runs (0.25 s at 120 Hz; the firmware default is off).
pub const CONTACT_LOSS_CYCLES: u32 = 30;

impl Base {
    /// Runs the set-up (joint move to the tool-down pose, rest) and the first variant of `sc`
    /// (kind `firmware_3axis`) up to experiment time `until_s`, with the supervisor's stuck
    /// detection on ([`STUCK_CYCLES`]).
    ///
    /// # Errors
    /// A scenario of another kind, configuration or start-up errors, or a fault before
    /// `until_s`.
    pub fn new(sc: &Scenario, seed: u64, until_s: f64) -> Result<Self, SimError> {
        let mut b = Self::setup(sc, seed)?;
        let n = (until_s / sc.controller_dt_s).round() as usize;
        b.history.reserve(n);
        for _ in 0..n {
            let (rec, c) = b.step()?;
            if rec.mode == Mode::Fault.code() {
                return Err(fw_err(format!(
                    "fault before the injection: {:?}",
                    b.rig.fw.fault_log().last()
                )));
            }
            b.history.push((rec, c));
        }
        Ok(b)
    }

    /// The set-up of [`Base::new`] up to the experiment command (no experiment cycle yet);
    /// drive it with [`Base::step`] (nothing is kept: a streaming run, e.g. the soak).
    ///
    /// # Errors
    /// As [`Base::new`].
    pub fn setup(sc: &Scenario, seed: u64) -> Result<Self, SimError> {
        if sc.kind != Kind::Firmware3axis {
            return Err(fw_err(
                "fault injection runs on firmware_3axis scenarios (e.g. fig5_8)",
            ));
        }
        let v = sc
            .variants
            .first()
            .ok_or_else(|| fw_err("scenario has no variant"))?
            .clone();
        let robot = RobotFile::irb6()?;
        // the §5.2 set-up of the runs, with the supervisor's stuck and contact-loss detection on
        let (mut rig, setup) = rig::start(sc, &robot, seed, &firmware_3axis::RIG, |cfg| {
            cfg.limits.stuck_cycles = STUCK_CYCLES;
            cfg.limits.contact_loss_cycles = CONTACT_LOSS_CYCLES;
        })?;
        if let SetupMove::Fault { .. } = setup {
            return Err(fw_err(format!(
                "set-up move: {:?}",
                rig.fw.fault_log().last()
            )));
        }
        rig.fw
            .command(firmware_3axis::command(sc, &v)?)
            .map_err(fw_err)?;
        Ok(Self {
            sc: sc.clone(),
            variant: v,
            rig,
            history: Vec::new(),
            n: 0,
        })
    }

    /// Experiment time of the next cycle, s.
    #[must_use]
    pub fn time_s(&self) -> f64 {
        self.n as f64 * self.sc.controller_dt_s
    }

    /// The twin.
    #[must_use]
    pub const fn twin(&self) -> &Twin {
        &self.rig.twin
    }

    /// The firmware.
    #[must_use]
    pub const fn firmware(&self) -> &Firmware {
        &self.rig.fw
    }

    /// The records so far.
    #[must_use]
    pub fn history(&self) -> &[(StateRecord, f64)] {
        &self.history
    }

    /// One experiment cycle (plant to the cycle's time, then the firmware): its record and
    /// the contact normal force, N. Allocates nothing.
    ///
    /// # Errors
    /// Plant errors (the arm leaving its ranges).
    pub fn step(&mut self) -> Result<(StateRecord, f64), SimError> {
        let rec = self.rig.cycle(self.n)?;
        self.n += 1;
        Ok((rec, self.rig.twin.state().contact.normal_n))
    }
}

/// Per-injection state kept by the runner.
#[derive(Debug, Clone, Copy)]
struct Active {
    spec: FaultSpec,
    cycle: usize,
    /// frozen A/D inputs (stuck sensor)
    frozen_v: [f64; 4],
}

/// What happened to one injected fault (a row of the campaign table).
#[derive(Debug, Clone, PartialEq)]
pub struct FaultOutcome {
    /// The fault.
    pub spec: FaultSpec,
    /// Specified outcome.
    pub expected: Expected,
    /// Run cycle index (`run_seq`) of the injection.
    pub injected_cycle: usize,
    /// Experiment time of the injection, s.
    pub injected_at_s: f64,
    /// First cycle at or after the injection that detected something (a new fault bit, a
    /// rejected command, the recorder's writer failure), if any.
    pub detected_cycle: Option<usize>,
    /// The first fault kind the firmware logged at or after the injection (the lowest bit
    /// of the detection cycle).
    pub detected_kind: Option<FaultKind>,
    /// Every fault bit new in the detection cycle ([`FaultKind::bit`]).
    pub detected_bits: u32,
    /// The strongest reaction the fault log shows for the detection cycle (a later entry may
    /// escalate it: see [`Self::fault_log`]).
    pub reaction: Option<Reaction>,
    /// The firmware fault log from the injection on: (cycle, kind, value, reaction).
    pub fault_log: Vec<(u64, FaultKind, f64, Reaction)>,
    /// The command API's rejection message (setpoint faults).
    pub rejection: Option<String>,
    /// Mode at the end of this fault's window ([`Mode::code`]): the last cycle before the
    /// next injection, or the end of the run.
    pub final_mode: u32,
    /// First cycle after this fault's window (the next injection, or the run's end).
    pub window_end_cycle: usize,
    /// All motors off (flag) two cycles after the detection.
    pub motors_off_after: bool,
    /// Largest |DAC| over the run after the injection, V.
    pub max_abs_dac_v: f64,
    /// Largest |DAC| from two cycles after the detection on, V (0 V expected after motor off).
    pub max_abs_dac_after_reaction_v: f64,
    /// Cycles from the detection until every servo power stage of the twin is de-energised
    /// (the firmware's servo-power enable line, or the loss-of-track comparators), if they were.
    pub power_off_latency_cycles: Option<usize>,
    /// Largest |DAC| of a stage that is still energised, from one cycle after the detection
    /// on, V: what can still drive a motor (0 V once the enable line is down, even when a hung
    /// LM628 keeps its DAC output).
    pub max_abs_energised_dac_after_v: f64,
    /// The command service's `/irb6/v<i>/commands` message of an injected setpoint is in the
    /// file, marked rejected, with its reason.
    pub command_recorded: bool,
    /// The `foxglove.Log` line "command #… rejected: …" is in the file.
    pub command_logged: bool,
    /// Any non-finite DAC voltage or state-record value after the injection.
    pub any_nan: bool,
    /// Cycles the loop produced.
    pub cycles_total: usize,
    /// State messages read back from the MCAP file.
    pub recorded_cycles: usize,
    /// The MCAP file has every cycle before the injection, in order.
    pub all_cycles_before_fault_recorded: bool,
    /// A `foxglove.Log` message of the injection is in the file.
    pub injection_logged: bool,
    /// A `foxglove.Log` "fault bits" message is in the file (firmware faults).
    pub fault_logged: bool,
    /// A "contact z lost" event is in the MCAP log after the injection.
    pub contact_lost_logged: bool,
    /// The recording's own error, if it failed.
    pub recording_error: Option<String>,
    /// Whether the outcome matches [`Self::expected`] (detection kind and latency ≤ the
    /// allowed cycles, reaction, record).
    pub pass: bool,
    /// Why it does not pass (empty when it does).
    pub notes: String,
}

impl FaultOutcome {
    /// Detection latency, cycles (detected − injected).
    #[must_use]
    pub fn latency_cycles(&self) -> Option<usize> {
        self.detected_cycle.map(|d| d - self.injected_cycle)
    }

    /// Names of every fault new in the detection cycle, `+`-joined (`—` if none).
    #[must_use]
    pub fn detected_names(&self) -> String {
        let v: Vec<&str> = FaultKind::ALL
            .iter()
            .filter(|k| self.detected_bits & k.bit() != 0)
            .map(|k| k.name())
            .collect();
        if v.is_empty() {
            "—".to_owned()
        } else {
            v.join(" + ")
        }
    }

    /// The observed reaction as text.
    #[must_use]
    pub fn reaction_text(&self) -> String {
        match (self.reaction, &self.rejection, &self.recording_error) {
            (Some(r), _, _) => {
                let mut s = reaction_name(r).to_owned();
                if let Some(top) = self.fault_log.iter().map(|e| e.3).max().filter(|&t| t > r) {
                    s.push_str(" → ");
                    s.push_str(reaction_name(top));
                }
                match (self.motors_off_after, self.power_off_latency_cycles) {
                    (true, Some(l)) => s.push_str(&format!(" (motors off, servo power off +{l})")),
                    (false, Some(l)) => s.push_str(&format!(" (servo power off +{l})")),
                    (true, None) => s.push_str(" (motors off)"),
                    (false, None) => {}
                }
                s
            }
            (None, Some(_), _) => "rejected, continued".to_owned(),
            (None, None, Some(_)) => "recording stopped, robot continued".to_owned(),
            _ => format!("continued (mode {})", self.final_mode),
        }
    }
}

/// Options of a fault run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Simulated time after the last injection, s.
    pub post_s: f64,
    /// `sim` executable to spawn a `sim monitor` subscriber process for `subscriber_killed`
    /// (otherwise an in-process subscriber is dropped).
    pub monitor_exe: Option<PathBuf>,
}

/// Allowed detection latency of a kind, cycles: one cycle for everything the firmware sees
/// directly; the stuck window; and the physical build-up of loss of track / following error.
fn allowed_latency(inj: &Injection, post_cycles: usize) -> usize {
    match inj {
        Injection::SensorStuck => STUCK_CYCLES as usize,
        // the filtered force decays through the 5 Hz Butterworth, then the window
        Injection::SurfaceEdge => 2 * CONTACT_LOSS_CYCLES as usize,
        // the garbage read during the reset trips first; the motor-off status follows
        Injection::Lm628Reset { .. } => 1,
        Injection::ResolverExcitationLoss { .. }
        | Injection::ResolverAmplitudeMismatch { .. }
        | Injection::ResolverSignalLoss { .. }
        | Injection::JointBlocked { .. } => post_cycles,
        _ => 1,
    }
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
    for m in stream {
        let Ok(m) = m else { break };
        let Ok(v) = serde_json::from_slice::<serde_json::Value>(&m.data) else {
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

/// The command-service request of an injected setpoint: `SET_FORCE_AXES` with the reference
/// `(0, 0, fz_n)`, sequence number `seq` (the run cycle of the injection).
#[must_use]
pub fn setpoint_request(seq: u64, fz_n: f64) -> crate::command::Irb6CommandV1 {
    let mut values = [0.0; 10];
    values[2] = fz_n;
    crate::command::Irb6CommandV1 {
        seq,
        kind: crate::command::kind::SET_FORCE_AXES,
        arg: 0,
        values,
    }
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
    InProcess(crate::live::LiveSubscriber),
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
    let mut b = base.clone();
    let dt = b.sc.controller_dt_s;
    let last_t = specs.iter().map(|s| s.time_s).fold(b.time_s(), f64::max);
    let end_cycle = ((last_t + opts.post_s) / dt).round() as usize;
    let path = dir.join("run.mcap");
    std::fs::create_dir_all(dir).map_err(|e| SimError::Output {
        path: dir.to_path_buf(),
        message: e.to_string(),
    })?;
    let fail = Arc::new(AtomicBool::new(false));
    let rec_fault = specs.iter().find(|s| s.injection.is_recording());
    let mut recorder = match rec_fault {
        Some(s) => {
            let f = std::fs::File::create(&path).map_err(|e| SimError::Output {
                path: path.clone(),
                message: e.to_string(),
            })?;
            let disk_full = matches!(s.injection, Injection::RecordingDiskFull);
            Recorder::start_with_sink(
                &path,
                Box::new(FailingFile::new(f, Arc::clone(&fail), disk_full)),
                &b.sc,
                1,
                RecordConfig::default(),
            )?
        }
        None => Recorder::start(&path, &b.sc, 1, RecordConfig::default())?,
    };
    let wants_live = specs
        .iter()
        .any(|s| matches!(s.injection, Injection::SubscriberKilled));
    let service = unique_service("sub");
    let mut publisher = if wants_live {
        Some(crate::live::LivePublisher::new(&service)?)
    } else {
        None
    };
    let mut subscriber = if wants_live {
        Some(match &opts.monitor_exe {
            Some(exe) => Subscriber::Process(
                std::process::Command::new(exe)
                    .args(["monitor", &service, "--idle-exit", "30"])
                    .stdout(std::process::Stdio::null())
                    .stderr(std::process::Stdio::null())
                    .spawn()
                    .map_err(|e| fw_err(format!("spawning the monitor: {e}")))?,
            ),
            None => Subscriber::InProcess(crate::live::LiveSubscriber::new(&service)?),
        })
    } else {
        None
    };
    recorder.begin_variant(0, &b.variant);
    if let Some(p) = publisher.as_mut() {
        p.begin_variant(0, &b.variant);
    }
    for (r, c) in &b.history {
        recorder.cycle(r, *c);
        if let Some(p) = publisher.as_mut() {
            p.cycle(r, *c);
        }
    }
    let mut pending: Vec<FaultSpec> = specs.to_vec();
    pending.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    let mut active: Vec<Active> = Vec::new();
    let mut outcomes: Vec<FaultOutcome> = Vec::new();
    let mut restore_io: Option<usize> = None;
    let mut k = b.history.len();
    let mut live_failed_at_kill = 0;
    let mut fault_logged_any = false;
    // the last record before the cycle boundary (what the command service sees)
    let mut last_rec = b.history.last().map_or_else(|| *b.rig.fw.record(), |h| h.0);
    while k < end_cycle {
        let t = k as f64 * dt;
        b.rig.advance_to_cycle(k)?;
        // ---- the cycle boundary: new injections
        while pending.first().is_some_and(|s| s.time_s <= t + 1e-9) {
            let spec = pending.remove(0);
            let mut command_event: Option<crate::command::CommandEvent> = None;
            let mut frozen_v = [0.0; 4];
            for (ch, v) in frozen_v.iter_mut().enumerate() {
                *v = b.rig.twin.bus().adc().input_v(ch);
            }
            let mut out = FaultOutcome {
                spec,
                expected: spec.injection.expected(),
                injected_cycle: k,
                injected_at_s: t,
                detected_cycle: None,
                detected_kind: None,
                detected_bits: 0,
                reaction: None,
                fault_log: Vec::new(),
                rejection: None,
                final_mode: 0,
                window_end_cycle: pending.first().map_or(end_cycle, |s| {
                    ((s.time_s / dt) - 1e-9).ceil().max(0.0) as usize
                }),
                motors_off_after: false,
                max_abs_dac_v: 0.0,
                max_abs_dac_after_reaction_v: 0.0,
                power_off_latency_cycles: None,
                max_abs_energised_dac_after_v: 0.0,
                command_recorded: false,
                command_logged: false,
                any_nan: false,
                cycles_total: 0,
                recorded_cycles: 0,
                all_cycles_before_fault_recorded: false,
                injection_logged: false,
                fault_logged: false,
                contact_lost_logged: false,
                recording_error: None,
                pass: false,
                notes: String::new(),
            };
            let mut msg = format!(
                "fault injected: {} {:?}",
                spec.injection.name(),
                spec.injection
            );
            match spec.injection {
                Injection::AdcBusyStuck => b.rig.twin.bus_mut().adc_mut().set_stuck_busy(true),
                Injection::ResolverSignalLoss { motor } => {
                    b.rig
                        .twin
                        .set_resolver_signal_gain(motor - 1, Some((0.0, 1.0)));
                }
                Injection::ResolverExcitationLoss { motor } => {
                    b.rig
                        .twin
                        .set_resolver_signal_gain(motor - 1, Some((0.0, 0.0)));
                }
                Injection::ResolverAmplitudeMismatch { motor, mismatch } => {
                    let g = Some((1.0 + 0.5 * mismatch, 1.0 - 0.5 * mismatch));
                    b.rig.twin.set_resolver_signal_gain(motor - 1, g);
                }
                Injection::EncoderLostEdges { motor, edges } => {
                    let ch = usize::from(b.rig.fw.config().channel_of_motor[motor - 1]);
                    if let Some(c) = b.rig.twin.bus_mut().chip_mut(ch) {
                        c.add_counts(-edges);
                    }
                }
                Injection::EncoderDuplicatedEdges { motor, edges } => {
                    let ch = usize::from(b.rig.fw.config().channel_of_motor[motor - 1]);
                    if let Some(c) = b.rig.twin.bus_mut().chip_mut(ch) {
                        c.add_counts(edges);
                    }
                }
                Injection::JointBlocked { motor } => {
                    b.rig.twin.axes_mut()[motor - 1].set_blocked(true);
                }
                Injection::Lm628CommandError { motor } => {
                    let ch = usize::from(b.rig.fw.config().channel_of_motor[motor - 1]);
                    if let Some(p) = b.rig.twin.bus().channel_ports(ch) {
                        hal_isreg::IoBus::write_u8(b.rig.twin.bus_mut(), p.data, 0x00);
                    }
                }
                Injection::Lm628Reset { motor } => {
                    let ch = usize::from(b.rig.fw.config().channel_of_motor[motor - 1]);
                    let now = b.rig.twin.bus().now_ns();
                    if let Some(c) = b.rig.twin.bus_mut().chip_mut(ch) {
                        c.hardware_reset(now);
                    }
                }
                Injection::Lm628BusyStuck { motor } => {
                    let ch = usize::from(b.rig.fw.config().channel_of_motor[motor - 1]);
                    if let Some(c) = b.rig.twin.bus_mut().chip_mut(ch) {
                        c.set_busy_ns(u32::MAX);
                    }
                }
                Injection::CycleOverrun {
                    io_cycle_ns,
                    cycles,
                } => {
                    b.rig.twin.bus_mut().set_io_cycle_ns(io_cycle_ns);
                    restore_io = Some(k + cycles as usize);
                }
                Injection::SetpointNan | Injection::SetpointOutOfRange { .. } => {
                    let fz = match spec.injection {
                        Injection::SetpointOutOfRange { force_n } => force_n,
                        _ => f64::NAN,
                    };
                    // exactly what a remote process's request meets: the command service's
                    // `handle` (validate against the limits, then apply) at the cycle
                    // boundary, recorded like the server records it
                    let request = setpoint_request(k as u64, fz);
                    let limits = crate::command::CommandLimits::from_firmware(b.rig.fw.config());
                    let outcome =
                        crate::command::handle(&mut b.rig.fw, &last_rec, &limits, &request);
                    match &outcome {
                        Ok(c) => msg.push_str(&format!(
                            ": ACCEPTED by the command service: {}",
                            crate::command::Describe(c)
                        )),
                        Err(e) => {
                            out.rejection = Some(e.to_string());
                            out.detected_cycle = Some(k);
                            msg.push_str(&format!(": rejected by the command service: {e}"));
                        }
                    }
                    command_event = Some(crate::command::CommandEvent {
                        request,
                        received_run_seq: (k as u64).saturating_sub(1),
                        time_s: last_rec.time_s,
                        outcome,
                    });
                }
                Injection::SurfaceEdge => *b.rig.twin.surface_mut() = None,
                Injection::StiffnessChange { factor } => {
                    if let Some(s) = b.rig.twin.surface_mut().as_mut() {
                        s.stiffness_n_per_mm *= factor;
                    }
                }
                Injection::RecordingDiskFull | Injection::RecordingWriteError => {
                    // the event goes in first: it is the last thing the healthy sink takes
                    // the disk fills up right after the injection event reached it: the
                    // writer is synced first so the campaign is deterministic (a disk that
                    // fills at an arbitrary moment also loses the open chunk and the write
                    // buffer, ≤ chunk + 64 KiB: docs/errata/sim.md)
                    recorder.log_event(t, true, &msg);
                    recorder.sync();
                    fail.store(true, Ordering::Relaxed);
                }
                Injection::SubscriberKilled => {
                    if let Some(p) = publisher.as_ref() {
                        live_failed_at_kill = p.stats().failed;
                    }
                    match subscriber.take() {
                        Some(Subscriber::Process(mut c)) => {
                            let _ = c.kill();
                            let _ = c.wait();
                        }
                        Some(Subscriber::InProcess(s)) => drop(s),
                        None => {}
                    }
                }
                Injection::SensorNan { .. }
                | Injection::SensorSpike { .. }
                | Injection::SensorSaturation { .. }
                | Injection::SensorStuck
                | Injection::SensorBiasDrift { .. } => {}
            }
            if !spec.injection.is_recording() {
                recorder.log_event(
                    t,
                    !matches!(spec.injection.expected(), Expected::Continue),
                    &msg,
                );
            }
            if let Some(ev) = command_event.take() {
                recorder.command(&ev);
            }
            active.push(Active {
                spec,
                cycle: k,
                frozen_v,
            });
            outcomes.push(out);
        }
        if restore_io == Some(k) {
            b.rig
                .twin
                .bus_mut()
                .set_io_cycle_ns(hal_isreg::xtbus::DEFAULT_IO_CYCLE_NS);
            restore_io = None;
        }
        // ---- persistent A/D overrides (the JR3 refreshes the inputs at 2 kHz)
        for a in &active {
            let adc = b.rig.twin.bus_mut().adc_mut();
            let age = k - a.cycle;
            match a.spec.injection {
                Injection::SensorNan { channel } => {
                    // the emulated card refuses a non-finite input (as no code can carry it);
                    // a real card with an open input reads the rail
                    let _ = adc
                        .set_input_v(channel, f64::NAN)
                        .or_else(|_| adc.set_input_v(channel, 10.0));
                }
                Injection::SensorSpike {
                    channel,
                    volts,
                    cycles,
                } if age < cycles as usize => {
                    let v = adc.input_v(channel) + volts;
                    let _ = adc.set_input_v(channel, v);
                }
                Injection::SensorSaturation { channel, volts } => {
                    let _ = adc.set_input_v(channel, volts);
                }
                Injection::SensorStuck => {
                    for (ch, &v) in a.frozen_v.iter().enumerate() {
                        let _ = adc.set_input_v(ch, v);
                    }
                }
                Injection::SensorBiasDrift {
                    channel,
                    volts_per_s,
                } => {
                    let v = adc.input_v(channel) + volts_per_s * age as f64 * dt;
                    let _ = adc.set_input_v(channel, v);
                }
                _ => {}
            }
        }
        // ---- the firmware cycle
        let rec = b.rig.firmware_cycle();
        last_rec = rec;
        let plant = b.rig.twin.state();
        let contact = plant.contact.normal_n;
        recorder.cycle(&rec, contact);
        if let Some(p) = publisher.as_mut() {
            p.cycle(&rec, contact);
        }
        if rec.new_fault_bits != 0 {
            fault_logged_any = true;
        }
        let dac: [f64; 5] =
            core::array::from_fn(|i| b.rig.twin.bus().dac_output_v(i).unwrap_or(0.0));
        let rec_finite = rec.force_filtered_n.iter().all(|v| v.is_finite())
            && rec.xc_mm.iter().all(|v| v.is_finite())
            && rec.motor_rate_cmd_deg_s.iter().all(|v| v.is_finite());
        for o in outcomes.iter_mut().filter(|o| k < o.window_end_cycle) {
            o.final_mode = rec.mode;
            if o.detected_cycle.is_none() {
                if rec.new_fault_bits != 0 {
                    o.detected_cycle = Some(k);
                    let kind = FaultKind::ALL
                        .into_iter()
                        .find(|f| rec.new_fault_bits & f.bit() != 0);
                    o.detected_kind = kind;
                    o.detected_bits = rec.new_fault_bits;
                    o.reaction = b
                        .rig
                        .fw
                        .fault_log()
                        .iter()
                        .filter(|e| e.cycle == rec.cycle)
                        .map(|e| e.reaction)
                        .max();
                } else if o.spec.injection.is_recording() && recorder.writer_failed() {
                    o.detected_cycle = Some(k);
                }
            }
            for (i, &v) in dac.iter().enumerate() {
                o.max_abs_dac_v = o.max_abs_dac_v.max(v.abs());
                if o.detected_cycle.is_some_and(|d| k >= d + 2) {
                    o.max_abs_dac_after_reaction_v = o.max_abs_dac_after_reaction_v.max(v.abs());
                }
                if plant.servo_on[i] && o.detected_cycle.is_some_and(|d| k > d) {
                    o.max_abs_energised_dac_after_v = o.max_abs_energised_dac_after_v.max(v.abs());
                }
            }
            if let Some(d) = o.detected_cycle {
                if o.power_off_latency_cycles.is_none() && plant.servo_on.iter().all(|&on| !on) {
                    o.power_off_latency_cycles = Some(k - d);
                }
            }
            if o.detected_cycle.is_some_and(|d| k == d + 2) {
                o.motors_off_after = rec.flags & flags::MOTORS_OFF != 0;
            }
            if dac.iter().any(|v| !v.is_finite()) || !rec_finite {
                o.any_nan = true;
            }
        }
        k += 1;
    }
    let live_failed = publisher.as_ref().map(|p| p.stats().failed);
    if let Some(p) = publisher.as_mut() {
        p.end_variant(0, Ok(k));
    }
    drop(subscriber);
    recorder.end_variant(0, Ok(k));
    let rec_result = recorder.finish();
    let (seqs, logs, commands) = read_back(&path);
    let post_cycles =
        end_cycle.saturating_sub(outcomes.iter().map(|o| o.injected_cycle).max().unwrap_or(0));
    let first_fw_cycle = b.history.first().map_or(0, |(r, _)| r.cycle);
    for o in &mut outcomes {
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
        o.fault_logged = fault_logged_any && logs.iter().any(|l| l.starts_with("fault bits"));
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
    Ok(outcomes)
}

/// Sets `pass` and `notes` against the specified outcome.
fn judge(o: &mut FaultOutcome, post_cycles: usize, live_failures_after_kill: Option<u64>) {
    let mut notes: Vec<String> = Vec::new();
    if o.any_nan {
        notes.push("non-finite DAC or record value".into());
    }
    if !o.all_cycles_before_fault_recorded {
        notes.push("cycles before the fault missing from the MCAP".into());
    }
    if !o.injection_logged {
        notes.push("injection not in the MCAP log".into());
    }
    let lat = o.latency_cycles();
    match o.expected {
        Expected::Fault(kind) => {
            let allowed = allowed_latency(&o.spec.injection, post_cycles);
            let inj = o.injected_cycle as u64;
            let hit = o
                .fault_log
                .iter()
                .find(|e| e.1 == kind)
                .map(|e| e.0.saturating_sub(inj) as usize);
            if hit.is_none_or(|l| l > allowed) {
                notes.push(format!(
                    "{kind:?} logged after {hit:?} cycles (allowed {allowed}); first detection {}",
                    o.detected_names()
                ));
            }
            if lat.is_none_or(|l| l > allowed) {
                notes.push(format!("latency {lat:?} > {allowed} cycles"));
            }
            let strongest = o.fault_log.iter().map(|e| e.3).max();
            if strongest.is_none_or(|r| r < kind.reaction()) {
                notes.push(format!(
                    "reaction {strongest:?}, expected {:?}",
                    kind.reaction()
                ));
            }
            if o.final_mode != Mode::Fault.code() {
                notes.push("mode is not Fault at the end".into());
            }
            if !o.fault_logged {
                notes.push("no fault-bits event in the MCAP".into());
            }
            if kind.reaction() == Reaction::MotorOff && !o.motors_off_after {
                notes.push("motors not flagged off".into());
            }
            // an abrupt stop or motor off drops the servo-power enable in the detecting
            // cycle: every stage is de-energised at the next cycle, nothing drives a motor
            if o.reaction.is_some_and(|r| r >= Reaction::AbruptStop) {
                if o.power_off_latency_cycles.is_none_or(|l| l > 1) {
                    notes.push(format!(
                        "servo power off after {:?} cycles (allowed 1)",
                        o.power_off_latency_cycles
                    ));
                }
                if o.max_abs_energised_dac_after_v > 0.0 {
                    notes.push(format!(
                        "an energised stage still sees {:.3} V",
                        o.max_abs_energised_dac_after_v
                    ));
                }
            }
        }
        Expected::Rejected => {
            if o.rejection.is_none() || lat != Some(0) {
                notes.push("the command was not rejected at once".into());
            }
            if !o.command_recorded || !o.command_logged {
                notes.push("the rejected command is not in the MCAP (/commands + log)".into());
            }
            if o.final_mode == Mode::Fault.code() {
                notes.push("ended in Fault".into());
            }
        }
        Expected::Continue => {
            if o.final_mode == Mode::Fault.code() {
                notes.push(format!("ended in Fault ({:?})", o.detected_kind));
            }
            if live_failures_after_kill.is_some_and(|f| f > 0) {
                notes.push("the publisher failed after the subscriber was killed".into());
            }
        }
        Expected::RecordingError => {
            // the writer is asynchronous: the loop notices its failure at the next batch it
            // sends after the writer stopped (`detected_cycle`), at the latest in `finish`
            if o.recording_error.is_none() {
                notes.push("the recording did not report the failure".into());
            }
            if o.final_mode == Mode::Fault.code() {
                notes.push("the robot stopped on a recording failure".into());
            }
        }
    }
    o.pass = notes.is_empty();
    o.notes = notes.join("; ");
}

// ---------------------------------------------------------------------------- campaign

/// Experiment time of the campaign's injections: the circle of fig5_8 is running
/// (contact ≈ 0.3 s, path from ≈ 1.8 s), s.
pub const CAMPAIGN_FAULT_S: f64 = 2.5;
/// Simulated time after each injection, s.
pub const CAMPAIGN_POST_S: f64 = 1.0;

/// The campaign: every kind once with its default parameters (motor 1, the Fz channel).
#[must_use]
pub fn campaign() -> Vec<FaultSpec> {
    crate::scenario::faults::every_kind_at(CAMPAIGN_FAULT_S)
}

type Slot = std::sync::Mutex<Option<Result<Vec<FaultOutcome>, SimError>>>;

/// Runs every spec on its own clone of `base` (in parallel over the available cores), each
/// recorded into `dir/<kind>/run.mcap`.
///
/// # Errors
/// The first run error.
pub fn run_campaign(
    base: &Base,
    specs: &[FaultSpec],
    dir: &Path,
    opts: &RunOptions,
) -> Result<Vec<FaultOutcome>, SimError> {
    let threads = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    let mut results: Vec<Option<Result<Vec<FaultOutcome>, SimError>>> =
        (0..specs.len()).map(|_| None).collect();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let slots: Vec<Slot> = (0..specs.len())
        .map(|_| std::sync::Mutex::new(None))
        .collect();
    std::thread::scope(|s| {
        for _ in 0..threads.min(specs.len()) {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(spec) = specs.get(i) else { break };
                    let sub = dir.join(spec.injection.name());
                    let r = run_faults(base, &[*spec], &sub, opts);
                    if let Ok(mut g) = slots[i].lock() {
                        *g = Some(r);
                    }
                }
            });
        }
    });
    for (i, m) in slots.into_iter().enumerate() {
        results[i] = m.into_inner().ok().flatten();
    }
    let mut out = Vec::new();
    for r in results.into_iter().flatten() {
        out.extend(r?);
    }
    Ok(out)
}

fn fmt_opt<T: std::fmt::Display>(x: Option<T>) -> String {
    x.map_or_else(|| "—".to_owned(), |v| v.to_string())
}

/// The campaign table as markdown.
#[must_use]
pub fn report_markdown(outcomes: &[FaultOutcome], dt_s: f64) -> String {
    use std::fmt::Write as _;
    let mut s = String::from(
        "| fault | injected at s | detected at s | latency cycles | detected | expected | reaction | recorded | data lost before fault | max abs DAC V | after reaction V | energised after V | NaN | pass |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for o in outcomes {
        let _ = writeln!(
            s,
            "| {} | {:.4} | {} | {} | {} | {} | {} | {}/{} cycles{}{}{} | {} | {:.3} | {:.3} | {:.3} | {} | {} |",
            o.spec.injection.name(),
            o.injected_at_s,
            fmt_opt(o.detected_cycle.map(|c| format!("{:.4}", c as f64 * dt_s))),
            fmt_opt(o.latency_cycles()),
            o.rejection
                .clone()
                .map_or_else(|| o.detected_names(), |r| format!("rejected: {r}")),
            o.expected.text(),
            o.reaction_text(),
            o.recorded_cycles,
            o.cycles_total,
            if o.injection_logged {
                ", injection logged"
            } else {
                ""
            },
            if o.fault_logged { ", fault logged" } else { "" },
            if o.command_recorded && o.command_logged {
                ", command + log"
            } else {
                ""
            },
            if o.all_cycles_before_fault_recorded {
                "no"
            } else {
                "YES"
            },
            o.max_abs_dac_v,
            o.max_abs_dac_after_reaction_v,
            o.max_abs_energised_dac_after_v,
            if o.any_nan { "YES" } else { "no" },
            if o.pass {
                "yes".to_owned()
            } else {
                format!("NO: {}", o.notes)
            },
        );
    }
    s
}

/// The campaign table as CSV.
#[must_use]
pub fn report_csv(outcomes: &[FaultOutcome], dt_s: f64) -> String {
    use std::fmt::Write as _;
    let mut s = String::from(
        "fault,injected_at_s,detected_at_s,latency_cycles,detected,expected,reaction,recorded_cycles,cycles_total,injection_logged,fault_logged,data_lost_before_fault,max_abs_dac_v,max_abs_dac_after_reaction_v,max_abs_energised_dac_after_v,power_off_latency_cycles,command_recorded,any_nan,recording_error,pass,notes\n",
    );
    let q = |x: &str| format!("\"{}\"", x.replace('"', "'"));
    for o in outcomes {
        let _ = writeln!(
            s,
            "{},{:.6},{},{},{},{},{},{},{},{},{},{},{:.6},{:.6},{:.6},{},{},{},{},{},{}",
            o.spec.injection.name(),
            o.injected_at_s,
            o.detected_cycle
                .map_or(String::new(), |c| format!("{:.6}", c as f64 * dt_s)),
            o.latency_cycles().map_or(String::new(), |l| l.to_string()),
            q(&o.rejection.clone().unwrap_or_else(|| o.detected_names())),
            q(&o.expected.text()),
            q(&o.reaction_text()),
            o.recorded_cycles,
            o.cycles_total,
            o.injection_logged,
            o.fault_logged,
            !o.all_cycles_before_fault_recorded,
            o.max_abs_dac_v,
            o.max_abs_dac_after_reaction_v,
            o.max_abs_energised_dac_after_v,
            o.power_off_latency_cycles
                .map_or(String::new(), |l| l.to_string()),
            o.command_recorded && o.command_logged,
            o.any_nan,
            q(o.recording_error.as_deref().unwrap_or("")),
            o.pass,
            q(&o.notes),
        );
    }
    s
}

/// `sim faults`: the campaign on `fig5_8` (or the `[[faults]]` of `scenario`), the table into
/// `dir/faults.md` and `dir/faults.csv`; returns the outcomes.
///
/// # Errors
/// Scenario, run or output errors.
pub fn run_cli(
    scenario: Option<&str>,
    seed: u64,
    dir: &Path,
    monitor_exe: Option<PathBuf>,
) -> Result<(Vec<FaultOutcome>, f64), SimError> {
    let (sc, specs) = match scenario {
        Some(s) => {
            let sc = Scenario::load(s)?;
            let specs = sc.faults.clone();
            if specs.is_empty() {
                return Err(fw_err(format!("scenario {s} has no [[faults]]")));
            }
            (sc, specs)
        }
        None => (Scenario::load("fig5_8")?, campaign()),
    };
    let first = specs.iter().map(|s| s.time_s).fold(f64::INFINITY, f64::min);
    let base = Base::new(&sc, seed, first)?;
    let opts = RunOptions {
        post_s: CAMPAIGN_POST_S,
        monitor_exe,
    };
    let out = if scenario.is_some() {
        run_faults(&base, &specs, dir, &opts)?
    } else {
        run_campaign(&base, &specs, dir, &opts)?
    };
    let werr = |p: &Path, e: std::io::Error| SimError::Output {
        path: p.to_path_buf(),
        message: e.to_string(),
    };
    let md = dir.join("faults.md");
    std::fs::write(&md, report_markdown(&out, sc.controller_dt_s)).map_err(|e| werr(&md, e))?;
    let csv = dir.join("faults.csv");
    std::fs::write(&csv, report_csv(&out, sc.controller_dt_s)).map_err(|e| werr(&csv, e))?;
    Ok((out, sc.controller_dt_s))
}
