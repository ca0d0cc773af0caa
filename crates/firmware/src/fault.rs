//! Supervisor faults, their reactions, and the fixed-capacity fault log.

use core::fmt;

/// What the supervisor does about a fault. Ordered by severity: a more severe reaction
/// replaces a milder one that is already in effect.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Reaction {
    /// LTRJ "stop smoothly" (bit 10) + STT on every channel: decelerate with the programmed
    /// acceleration, then hold.
    SmoothStop = 1,
    /// LTRJ "stop abruptly" (bit 9) + STT: target = current position at maximum deceleration.
    AbruptStop = 2,
    /// LTRJ "motor off" (bit 8) + STT: zero-code DAC output on every channel.
    MotorOff = 3,
}

/// Every fault the supervisor detects. The discriminant is the bit index in
/// [`crate::StateRecord::fault_bits`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum FaultKind {
    /// A measured joint angle is outside its range, or the next commanded step would leave it
    /// (value: joint number 1…5). Abrupt stop.
    JointLimit = 0,
    /// The tool point (measured or commanded) is outside the workspace box (value: the
    /// offending coordinate, mm). Abrupt stop.
    Workspace = 1,
    /// A commanded motor speed or tool speed exceeds its limit (value: the speed, motor deg/s
    /// or mm/s); the command is not sent. Smooth stop.
    SpeedLimit = 2,
    /// A tared force component exceeds the force limit (value: N). Protective (abrupt) stop.
    ForceLimit = 3,
    /// The processed force is NaN or ±∞ (value: axis). Abrupt stop.
    SensorNonFinite = 4,
    /// An A/D force channel is at a range end (value: axis 0…3). Abrupt stop.
    SensorSaturated = 5,
    /// The four A/D readings stayed bit-identical for `stuck_cycles` cycles during force
    /// control (value: cycles). Abrupt stop.
    SensorStuck = 6,
    /// The A/D card did not finish a conversion (value: channel). Abrupt stop.
    SensorTimeout = 7,
    /// LM628 status bit 5, excessive position error (value: motor 1…5). Motor off.
    PositionError = 8,
    /// LM628 status bit 1, command error (value: motor 1…5). Abrupt stop.
    CommandError = 9,
    /// LM628 status bit 7 set while the firmware had not turned the motor off (value: motor
    /// 1…5). Motor off.
    UnexpectedMotorOff = 10,
    /// The cycle's compute time, measured with the 8253, exceeds the budget (value: s). Smooth
    /// stop.
    CycleOverrun = 11,
    /// A resolver module's loss-of-track/servo-off line is active on the DIO inputs (value:
    /// motor 1…5). Motor off (the module already cut the servo amplifier).
    LossOfTrack = 12,
    /// An LM628 stayed busy beyond the driver's retry budget (value: channel). Motor off.
    BusTimeout = 13,
    /// A kinematic transform failed in the cycle (unreachable, dead point, non-finite; value:
    /// 0). Smooth stop.
    Kinematics = 14,
    /// The force controller rejected a step or latched a fault (value: the mrac fault bits).
    /// Abrupt stop.
    Controller = 15,
    /// During 3-axis force control, after the contact was established (held for
    /// [`crate::CONTACT_LOSS_ARM_S`]), `|F_z|` stayed below
    /// `limits.contact_loss_n` for `limits.contact_loss_cycles` cycles: the tool slid off
    /// the surface or the surface gave way (value: the filtered `F_z`, N). Smooth stop.
    ContactLost = 16,
}

/// Number of fault kinds.
pub const FAULT_KINDS: usize = 17;

impl FaultKind {
    /// All kinds, in bit order.
    pub const ALL: [Self; FAULT_KINDS] = [
        Self::JointLimit,
        Self::Workspace,
        Self::SpeedLimit,
        Self::ForceLimit,
        Self::SensorNonFinite,
        Self::SensorSaturated,
        Self::SensorStuck,
        Self::SensorTimeout,
        Self::PositionError,
        Self::CommandError,
        Self::UnexpectedMotorOff,
        Self::CycleOverrun,
        Self::LossOfTrack,
        Self::BusTimeout,
        Self::Kinematics,
        Self::Controller,
        Self::ContactLost,
    ];

    /// The defined reaction.
    #[must_use]
    pub const fn reaction(self) -> Reaction {
        match self {
            Self::SpeedLimit | Self::CycleOverrun | Self::Kinematics | Self::ContactLost => {
                Reaction::SmoothStop
            }
            Self::PositionError
            | Self::UnexpectedMotorOff
            | Self::LossOfTrack
            | Self::BusTimeout => Reaction::MotorOff,
            _ => Reaction::AbruptStop,
        }
    }

    /// The bit in [`crate::StateRecord::fault_bits`].
    #[must_use]
    pub const fn bit(self) -> u32 {
        1 << (self as u8)
    }

    /// Short name.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::JointLimit => "joint limit",
            Self::Workspace => "workspace",
            Self::SpeedLimit => "speed limit",
            Self::ForceLimit => "force limit",
            Self::SensorNonFinite => "sensor non-finite",
            Self::SensorSaturated => "sensor saturated",
            Self::SensorStuck => "sensor stuck",
            Self::SensorTimeout => "sensor timeout",
            Self::PositionError => "LM628 excessive position error",
            Self::CommandError => "LM628 command error",
            Self::UnexpectedMotorOff => "LM628 unexpected motor off",
            Self::CycleOverrun => "cycle overrun",
            Self::LossOfTrack => "resolver loss of track",
            Self::BusTimeout => "LM628 busy timeout",
            Self::Kinematics => "kinematics",
            Self::Controller => "force controller",
            Self::ContactLost => "contact lost",
        }
    }
}

impl fmt::Display for FaultKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One fault-log entry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaultEntry {
    /// Firmware time of the cycle that detected it, s.
    pub time_s: f64,
    /// The cycle number.
    pub cycle: u64,
    /// What.
    pub kind: FaultKind,
    /// The offending value (unit per [`FaultKind`]).
    pub value: f64,
    /// The reaction that was applied.
    pub reaction: Reaction,
}

/// Capacity of the fault log.
pub const FAULT_LOG_CAPACITY: usize = 32;

/// A fixed-capacity ring of the most recent faults (oldest overwritten).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaultLog {
    entries: [Option<FaultEntry>; FAULT_LOG_CAPACITY],
    next: usize,
    total: u64,
}

impl Default for FaultLog {
    fn default() -> Self {
        Self::new()
    }
}

impl FaultLog {
    /// An empty log.
    #[must_use]
    pub const fn new() -> Self {
        Self {
            entries: [None; FAULT_LOG_CAPACITY],
            next: 0,
            total: 0,
        }
    }

    /// Appends an entry (overwrites the oldest when full).
    pub fn push(&mut self, e: FaultEntry) {
        if let Some(slot) = self.entries.get_mut(self.next) {
            *slot = Some(e);
        }
        self.next = (self.next + 1) % FAULT_LOG_CAPACITY;
        self.total = self.total.saturating_add(1);
    }

    /// Faults logged since start (including overwritten ones).
    #[must_use]
    pub const fn total(&self) -> u64 {
        self.total
    }

    /// Number of entries held (≤ capacity).
    #[must_use]
    pub fn len(&self) -> usize {
        self.entries.iter().filter(|e| e.is_some()).count()
    }

    /// `true` when nothing was logged.
    #[must_use]
    pub const fn is_empty(&self) -> bool {
        self.total == 0
    }

    /// The entries, oldest first.
    pub fn iter(&self) -> impl Iterator<Item = &FaultEntry> {
        let (a, b) = self.entries.split_at(self.next.min(FAULT_LOG_CAPACITY));
        b.iter().chain(a.iter()).flatten()
    }

    /// The most recent entry.
    #[must_use]
    pub fn last(&self) -> Option<&FaultEntry> {
        let i = (self.next + FAULT_LOG_CAPACITY - 1) % FAULT_LOG_CAPACITY;
        self.entries.get(i).and_then(Option::as_ref)
    }

    /// Empties the log.
    pub fn clear(&mut self) {
        *self = Self::new();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(i: u64) -> FaultEntry {
        FaultEntry {
            time_s: i as f64,
            cycle: i,
            kind: FaultKind::ForceLimit,
            value: 0.0,
            reaction: Reaction::AbruptStop,
        }
    }

    #[test]
    fn ring_keeps_the_newest_in_order() {
        let mut log = FaultLog::new();
        assert!(log.is_empty());
        for i in 0..(FAULT_LOG_CAPACITY as u64 + 5) {
            log.push(entry(i));
        }
        assert_eq!(log.len(), FAULT_LOG_CAPACITY);
        assert_eq!(log.total(), FAULT_LOG_CAPACITY as u64 + 5);
        let cycles: Vec<u64> = log.iter().map(|e| e.cycle).collect();
        assert_eq!(cycles.first(), Some(&5));
        assert_eq!(cycles.last(), Some(&(FAULT_LOG_CAPACITY as u64 + 4)));
        assert!(cycles.windows(2).all(|w| w[1] == w[0] + 1));
        assert_eq!(
            log.last().map(|e| e.cycle),
            Some(FAULT_LOG_CAPACITY as u64 + 4)
        );
    }

    #[test]
    fn reactions_are_ordered_and_bits_distinct() {
        assert!(Reaction::MotorOff > Reaction::AbruptStop);
        assert!(Reaction::AbruptStop > Reaction::SmoothStop);
        let mut all = 0u32;
        for k in FaultKind::ALL {
            assert_eq!(all & k.bit(), 0);
            all |= k.bit();
        }
        assert_eq!(all, 0x1_FFFF);
        assert_eq!(FaultKind::LossOfTrack.reaction(), Reaction::MotorOff);
        assert_eq!(FaultKind::ForceLimit.reaction(), Reaction::AbruptStop);
        assert_eq!(FaultKind::CycleOverrun.reaction(), Reaction::SmoothStop);
    }
}
