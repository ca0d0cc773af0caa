//! The safety supervisor: the one place where a fault becomes a reaction.
//!
//! The stages of the cycle ([`crate::sense`], [`crate::modes`], [`crate::output`],
//! [`crate::readback`], the cycle boundary and the timing) only *detect*: each returns a
//! [`Fault`] value. The code that runs the stages hands each returned fault to
//! [`Firmware::supervise`] right after the step that found it, which
//! 1. logs it (once while latched) and latches its bit,
//! 2. applies its [`Reaction`] when it is more severe than the one in effect: servo-power
//!    enable low first (abrupt stop, motor off), then the LTRJ stop bit + STT on every channel,
//! 3. ends the motion: the mode becomes [`Mode::Fault`].
//!
//! Handing each fault over at once, not at the end of the cycle, is part of the bus protocol:
//! a stop issued mid-read-back reaches the chips before the next read, and a later check in the
//! same cycle sees its effect (e.g. a motor turned off by a position-error fault is no longer an
//! *unexpected* motor off).

use hal_isreg::IoBus;
use hal_isreg::lm628::{StopKind, TrajMode};

use crate::clock::CycleClock;
use crate::cycle::CycleValues;
use crate::fault::{FaultEntry, FaultKind, FaultLog, Reaction};
use crate::firmware::Firmware;
use crate::modes::Motion;
use crate::record::{Mode, flags};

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
    fn latch(&mut self, f: Fault, time_s: f64, cycle: u64) -> Option<Reaction> {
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

/// The LM628 trajectory mode a stop is written in: that of the motion being stopped.
pub(crate) fn stop_mode(motion: &Motion) -> TrajMode {
    match motion {
        Motion::Path(_) | Motion::Force3(_) | Motion::Pid(_) => {
            TrajMode::Velocity { forward: true }
        }
        _ => TrajMode::Position,
    }
}

impl<K: CycleClock> Firmware<K> {
    /// Applies fault `f` found in this cycle: log, latch, reaction (see the module docs).
    pub(crate) fn supervise<B: IoBus + ?Sized>(
        &mut self,
        bus: &mut B,
        cv: &mut CycleValues,
        f: Fault,
    ) {
        cv.new_fault_bits |= f.kind.bit();
        if let Some(reaction) = self.supervisor.latch(f, cv.time_s, self.program.cycle) {
            let stop = match reaction {
                Reaction::SmoothStop => StopKind::Smooth,
                Reaction::AbruptStop => StopKind::Abrupt,
                Reaction::MotorOff => StopKind::MotorOff,
            };
            // the power path first: it does not depend on the LM628s taking the stop
            if stop != StopKind::Smooth {
                self.io.set_servo_power(bus, false);
            }
            self.stop(bus, cv, stop);
        }
        self.program.motion = Motion::None;
        self.program.mode = Mode::Fault;
    }

    /// The stop command on every channel, in the mode of the running motion.
    pub(crate) fn stop<B: IoBus + ?Sized>(
        &mut self,
        bus: &mut B,
        cv: &mut CycleValues,
        kind: StopKind,
    ) {
        let mode = stop_mode(&self.program.motion);
        self.io.issue_stop(bus, mode, kind);
        cv.flags |= flags::STOP_ISSUED;
    }

    /// Hands `r`'s fault, if any, to [`Self::supervise`]; `true` when there was none.
    pub(crate) fn check<B: IoBus + ?Sized>(
        &mut self,
        bus: &mut B,
        cv: &mut CycleValues,
        r: Result<(), Fault>,
    ) -> bool {
        match r {
            Ok(()) => true,
            Err(f) => {
                self.supervise(bus, cv, f);
                false
            }
        }
    }
}
