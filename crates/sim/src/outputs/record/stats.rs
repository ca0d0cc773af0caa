//! What a finished recording wrote ([`RecordStats`]): the writer thread's result, shown by
//! `sim run` after the run.

use std::path::PathBuf;

/// What a finished recording wrote.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RecordStats {
    /// The file.
    pub path: PathBuf,
    /// State messages (one per cycle, all variants).
    pub state_messages: u64,
    /// `foxglove.Log` messages.
    pub log_messages: u64,
    /// `/irb6/v<i>/commands` messages (remote commands, accepted or rejected).
    pub command_messages: u64,
    /// `foxglove.FrameTransforms` messages (`/irb6/v<i>/tf`).
    pub transform_messages: u64,
    /// `foxglove.SceneUpdate` messages (`/irb6/v<i>/scene`).
    pub scene_messages: u64,
    /// `irb6.Wrench` messages (`/irb6/v<i>/wrench`, one per cycle).
    pub wrench_messages: u64,
    /// `foxglove.JointStates` messages (`/irb6/v<i>/joints`, one per cycle of an arm).
    pub joint_messages: u64,
    /// Force-arrow `foxglove.SceneUpdate` messages (`/irb6/v<i>/force`).
    pub force_messages: u64,
    /// Bus trace segments (`/irb6/v<i>/bus`, recorded with `--record-bus`).
    pub bus_messages: u64,
    /// Times the loop found the queue full and waited for the writer (one per batch of
    /// [`super::batch_cycles`] cycles; 0 = the writer always kept up).
    pub queue_full_waits: u64,
}

impl std::fmt::Display for RecordStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "recorded {} state + {} log messages to {}; ",
            self.state_messages,
            self.log_messages,
            self.path.display()
        )?;
        if self.queue_full_waits == 0 {
            write!(f, "the writer kept up (no waits)")
        } else {
            write!(
                f,
                "WRITER FELL BEHIND: the loop waited for it {} times (nothing dropped)",
                self.queue_full_waits
            )
        }
    }
}
