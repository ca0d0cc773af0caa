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

use crate::clock::CycleClock;
use crate::cycle::values::CycleValues;
use crate::fault::Reaction;
use crate::firmware::Firmware;
use crate::modes::Motion;
use crate::record::{Mode, flags};
use hal_isreg::IoBus;
use hal_isreg::lm628::{StopKind, TrajMode};

pub(crate) mod state;

use self::state::Fault;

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

/// The LM628 trajectory mode a stop is written in: that of the motion being stopped.
fn stop_mode(motion: &Motion) -> TrajMode {
    match motion {
        Motion::Path(_) | Motion::Force3(_) | Motion::Pid(_) => {
            TrajMode::Velocity { forward: true }
        }
        _ => TrajMode::Position,
    }
}
