//! What happened to the commands of one cycle boundary (for the recorder and the observers).

use super::protocol::Irb6CommandV1;
use super::validate::{Rejection, RemoteCommand};

/// One command the server handled (recorded in `run.mcap`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandEvent {
    /// The request as received.
    pub request: Irb6CommandV1,
    /// `run_seq` of the last record before it was read.
    pub received_run_seq: u64,
    /// `time_s` of that record, s.
    pub time_s: f64,
    /// The validated command, or why it was rejected.
    pub outcome: Result<RemoteCommand, Rejection>,
}

/// Capacity of [`CommandEvents`] (one cycle's commands).
pub const EVENTS_CAPACITY: usize = 8;

/// The commands handled in one cycle boundary (fixed capacity, no allocation).
#[derive(Debug, Clone, Copy, Default)]
pub struct CommandEvents {
    events: [Option<CommandEvent>; EVENTS_CAPACITY],
    len: usize,
}

impl CommandEvents {
    /// Adds `ev`; `false` (not stored) when full.
    pub fn push(&mut self, ev: CommandEvent) -> bool {
        if self.len < EVENTS_CAPACITY {
            self.events[self.len] = Some(ev);
            self.len += 1;
            true
        } else {
            false
        }
    }

    /// The stored events, in order.
    pub fn iter(&self) -> impl Iterator<Item = &CommandEvent> {
        self.events[..self.len].iter().flatten()
    }

    /// `true` if none.
    #[must_use]
    pub const fn is_empty(&self) -> bool {
        self.len == 0
    }
}
