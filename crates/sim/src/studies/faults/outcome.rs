//! What happened to one injected fault (a row of the campaign table), observed cycle by
//! cycle, and the verdict against its specified outcome.

use firmware::{FaultKind, Firmware, Mode, Reaction, StateRecord, flags};
use twin::PlantState;

use super::base::{CONTACT_LOSS_CYCLES, STUCK_CYCLES};
use crate::scenario::faults::{Expected, FaultSpec, Injection, reaction_name};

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
    /// A fault injected at run cycle `k` (experiment time `t`), observed until the cycle
    /// `window_end_cycle` (the next injection or the run's end): nothing seen yet.
    pub(super) fn injected(spec: FaultSpec, k: usize, t: f64, window_end_cycle: usize) -> Self {
        Self {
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
            window_end_cycle,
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
        }
    }

    /// What run cycle `k` (inside this fault's window) shows: the detection (a new fault
    /// bit, or the recorder's writer failing for a recording fault), the DAC voltages before
    /// and after the reaction, the servo power, the motors-off flag, non-finite values.
    pub(super) fn observe(&mut self, k: usize, cycle: &Observed<'_>) {
        let (rec, plant, dac) = (cycle.rec, cycle.plant, cycle.dac);
        self.final_mode = rec.mode;
        if self.detected_cycle.is_none() {
            if rec.new_fault_bits != 0 {
                self.detected_cycle = Some(k);
                let kind = FaultKind::ALL
                    .into_iter()
                    .find(|f| rec.new_fault_bits & f.bit() != 0);
                self.detected_kind = kind;
                self.detected_bits = rec.new_fault_bits;
                self.reaction = cycle
                    .fw
                    .fault_log()
                    .iter()
                    .filter(|e| e.cycle == rec.cycle)
                    .map(|e| e.reaction)
                    .max();
            } else if self.spec.injection.is_recording() && cycle.writer_failed {
                self.detected_cycle = Some(k);
            }
        }
        for (i, &v) in dac.iter().enumerate() {
            self.max_abs_dac_v = self.max_abs_dac_v.max(v.abs());
            if self.detected_cycle.is_some_and(|d| k >= d + 2) {
                self.max_abs_dac_after_reaction_v = self.max_abs_dac_after_reaction_v.max(v.abs());
            }
            if plant.servo_on[i] && self.detected_cycle.is_some_and(|d| k > d) {
                self.max_abs_energised_dac_after_v =
                    self.max_abs_energised_dac_after_v.max(v.abs());
            }
        }
        if let Some(d) = self.detected_cycle
            && self.power_off_latency_cycles.is_none()
            && plant.servo_on.iter().all(|&on| !on)
        {
            self.power_off_latency_cycles = Some(k - d);
        }
        if self.detected_cycle.is_some_and(|d| k == d + 2) {
            self.motors_off_after = rec.flags & flags::MOTORS_OFF != 0;
        }
        if dac.iter().any(|v| !v.is_finite()) || !cycle.rec_finite {
            self.any_nan = true;
        }
    }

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

/// One run cycle as the outcomes see it.
pub(super) struct Observed<'a> {
    /// The cycle's record.
    pub(super) rec: &'a StateRecord,
    /// The plant after it.
    pub(super) plant: &'a PlantState,
    /// The DAC voltages after it, V.
    pub(super) dac: &'a [f64; 5],
    /// Every checked record value finite.
    pub(super) rec_finite: bool,
    /// The firmware (its fault log).
    pub(super) fw: &'a Firmware,
    /// The recorder's writer has stopped on an error.
    pub(super) writer_failed: bool,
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

/// Sets `pass` and `notes` against the specified outcome.
pub(super) fn judge(
    o: &mut FaultOutcome,
    post_cycles: usize,
    live_failures_after_kill: Option<u64>,
) {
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
