//! The log lines of a recording, shared by both profiles (`foxglove.Log` on
//! `/irb6/v<i>/log`, `rcl_interfaces/msg/Log` on `/rosout`): the variant's start, mode
//! changes, contact made/lost per axis, new fault bits, the handled remote commands and the
//! variant's end; and the time axis of a recording ([`TimeBase`]).

use firmware::{Mode, StateRecord, flags};

use super::schema::mode_name;

/// A record's time as the file's log time, ns (rounded; 0 for a negative or non-finite time).
#[must_use]
pub fn time_ns(t_s: f64) -> u64 {
    if t_s.is_finite() && t_s > 0.0 {
        (t_s * 1e9).round() as u64
    } else {
        0
    }
}

/// The time axis of a recording, shared with the CSV traces and the plots: **experiment
/// time**, s since the variant's first controller cycle (the CSV's `t_s`). The firmware's own
/// clock (the record's `time_s`, counted from its start-up) is ahead of it by the start-up
/// and the set-up move (3.667 s in `fig5_8`); the first record of a variant fixes the offset.
#[derive(Debug, Clone, Copy, Default)]
pub struct TimeBase {
    t0_s: Option<f64>,
}

impl TimeBase {
    /// A new variant: its first record sets the origin again.
    pub fn reset(&mut self) {
        self.t0_s = None;
    }

    /// The experiment time of a record at firmware time `time_s`, s (its variant's first
    /// finite record is 0).
    pub fn record_s(&mut self, time_s: f64) -> f64 {
        if self.t0_s.is_none() && time_s.is_finite() {
            self.t0_s = Some(time_s);
        }
        time_s - self.t0_s.unwrap_or(0.0)
    }

    /// The log time of an event at firmware time `time_s`, ns.
    #[must_use]
    pub fn event_ns(&self, time_s: f64) -> u64 {
        time_ns(time_s - self.t0_s.unwrap_or(0.0))
    }
}

/// Log levels (the `foxglove.Log` codes; [`Level::ros`] gives the `rcl_interfaces` ones).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Level {
    Info = 2,
    Warning = 3,
    Error = 4,
}

impl Level {
    /// The `rcl_interfaces/msg/Log` level (`INFO` 20, `WARN` 30, `ERROR` 40).
    pub(super) const fn ros(self) -> u8 {
        match self {
            Self::Info => 20,
            Self::Warning => 30,
            Self::Error => 40,
        }
    }
}

/// The z contact as the metrics see it (`contact_lost`): made at the first cycle of the
/// detector's z flag; after that in contact while the flag is on and the plant's contact force
/// is > 0 (a bounce the detector rides through is a loss). `(in contact, touched once)`.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct ZContact(bool, bool);

impl ZContact {
    /// The new state after `rec`; `Some(made)` when it changed.
    fn step(&mut self, rec: &StateRecord, contact_n: f64) -> Option<bool> {
        let flag = rec.flags & flags::CONTACT_Z != 0;
        let Self(was, touched) = *self;
        let is = flag && (!touched || contact_n > 0.0);
        *self = Self(is, touched || flag);
        (is != was).then_some(is)
    }
}

fn contact_line(axis: char, made: bool, t_s: f64, contact_n: f64) -> (Level, String) {
    let m = format!(
        "contact {axis} {} at {t_s:.4} s (F = {contact_n:.3} N)",
        if made { "made" } else { "lost" },
    );
    (if made { Level::Info } else { Level::Warning }, m)
}

/// What [`cycle_events`] compares of the variant's previous cycle (a few words, not the
/// whole record: the writer keeps it every cycle).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct PrevCycle {
    pub(super) mode: u32,
    pub(super) flags: u32,
    pub(super) fault_bits: u32,
    pub(super) new_fault_bits: u32,
}

impl PrevCycle {
    /// The fields of `r` the events compare.
    pub(super) const fn of(r: &StateRecord) -> Self {
        Self {
            mode: r.mode,
            flags: r.flags,
            fault_bits: r.fault_bits,
            new_fault_bits: r.new_fault_bits,
        }
    }
}

/// The log lines of one cycle at experiment time `t_s` ([`TimeBase`]; `prev`: the variant's
/// previous cycle, `None` at its first; `z`: the variant's z contact so far); empty (no
/// allocation) for most cycles. Fault bits are logged when they change, not every cycle a
/// fault persists.
pub(super) fn cycle_events(
    prev: Option<PrevCycle>,
    rec: &StateRecord,
    (variant, t_s): (usize, f64),
    contact_n: f64,
    z: &mut ZContact,
) -> Vec<(Level, String)> {
    let mut out = Vec::new();
    match prev {
        None => out.push((
            Level::Info,
            format!(
                "variant {variant} starts in mode {} (t = 0 s is firmware time {:.4} s)",
                mode_name(rec.mode),
                rec.time_s
            ),
        )),
        Some(p) => {
            if p.mode != rec.mode {
                let m = format!("mode {} -> {}", mode_name(p.mode), mode_name(rec.mode));
                let lvl = if rec.mode == Mode::Fault.code() {
                    Level::Error
                } else {
                    Level::Info
                };
                out.push((lvl, m));
            }
            for (bit, axis) in [(flags::CONTACT_X, 'x'), (flags::CONTACT_Y, 'y')] {
                let (was, is) = (p.flags & bit != 0, rec.flags & bit != 0);
                if was != is {
                    out.push(contact_line(axis, is, t_s, contact_n));
                }
            }
        }
    }
    if let Some(made) = z.step(rec, contact_n) {
        out.push(contact_line('z', made, t_s, contact_n));
    }
    let (was_bits, was_new) = prev.map_or((0, 0), |p| (p.fault_bits, p.new_fault_bits));
    if rec.new_fault_bits != 0 && (rec.fault_bits != was_bits || rec.new_fault_bits != was_new) {
        out.push((
            Level::Error,
            format!(
                "fault bits 0x{:08x} (latched 0x{:08x}, {} faults in total)",
                rec.new_fault_bits, rec.fault_bits, rec.faults_total
            ),
        ));
    }
    out
}

/// The log line of a handled remote command.
pub(super) fn command_line(ev: &crate::command::CommandEvent) -> (Level, String) {
    match &ev.outcome {
        Ok(c) => (
            Level::Info,
            format!(
                "command #{} accepted: {} (effective from run_seq {})",
                ev.request.seq,
                crate::command::Describe(c),
                ev.received_run_seq + 1
            ),
        ),
        Err(r) => (
            Level::Warning,
            format!("command #{} rejected: {r}", ev.request.seq),
        ),
    }
}

/// The log line of a variant's end (`error`: what stopped it).
pub(super) fn end_line(variant: usize, error: Option<&str>) -> (Level, String) {
    match error {
        None => (Level::Info, format!("variant {variant} finished")),
        Some(e) => (Level::Error, format!("variant {variant} stopped: {e}")),
    }
}
