//! Faults as values ([`Fault`]) and the latch ([`Supervisor`]): which reaction, once.

use crate::fault::{FaultEntry, FaultKind, FaultLog, Reaction};

/// A detected fault: its kind and the offending value (unit per [`FaultKind`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Fault {
    /// What.
    pub(crate) kind: FaultKind,
    /// The offending value.
    pub(crate) value: f64,
}

impl Fault {
    /// A fault of `kind` with `value`.
    pub(crate) const fn new(kind: FaultKind, value: f64) -> Self {
        Self { kind, value }
    }

    /// An LM628 on `channel` stayed busy ([`FaultKind::BusTimeout`]).
    pub(crate) fn bus_timeout(channel: u8) -> Self {
        Self::new(FaultKind::BusTimeout, f64::from(channel))
    }
}

/// The latched faults, the log and the reaction in effect.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Supervisor {
    /// The most severe reaction applied since the last clearing.
    pub(crate) reaction: Option<Reaction>,
    /// Latched fault bits (bit = [`FaultKind`] discriminant).
    pub(crate) fault_bits: u32,
    /// The fault log.
    pub(crate) log: FaultLog,
}

impl Supervisor {
    /// No fault.
    pub(crate) const fn new() -> Self {
        Self {
            reaction: None,
            fault_bits: 0,
            log: FaultLog::new(),
        }
    }

    /// Forgets the latched faults and the reaction (the log is kept).
    pub(crate) fn clear(&mut self) {
        self.fault_bits = 0;
        self.reaction = None;
    }

    /// Latches and logs `f` (once while latched); returns the reaction to apply now: the
    /// fault's, when more severe than the one in effect.
    pub(super) fn latch(&mut self, f: Fault, time_s: f64, cycle: u64) -> Option<Reaction> {
        let bit = f.kind.bit();
        let reaction = f.kind.reaction();
        if self.fault_bits & bit == 0 {
            self.log.push(FaultEntry {
                time_s,
                cycle,
                kind: f.kind,
                value: f.value,
                reaction,
            });
        }
        self.fault_bits |= bit;
        if self.reaction.is_none_or(|r| reaction > r) {
            self.reaction = Some(reaction);
            Some(reaction)
        } else {
            None
        }
    }
}
