//! What a finished recording wrote ([`RecordStats`]): [`super::Recorder::finish`]'s result,
//! shown by `sim run` after the run.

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
    /// Times the loop found the queue to the `mcap-io` thread full and waited for the disk
    /// (0 = the disk always kept up).
    pub queue_full_waits: u64,
    /// CPU time the `mcap-io` thread used, ns (writing the file; the encoding runs on the
    /// loop's thread; Linux: `/proc/thread-self/schedstat`, `None` elsewhere). Like
    /// `queue_full_waits` it depends on the machine, so it is reported, never written into
    /// the file.
    pub io_cpu_ns: Option<u64>,
}

/// CPU time the calling thread has used so far, ns (Linux: the scheduler's own account in
/// `/proc/thread-self/schedstat`; `None` where that cannot be read).
#[must_use]
pub fn thread_cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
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
            write!(f, "the disk kept up (no waits)")?;
        } else {
            write!(
                f,
                "DISK FELL BEHIND: the loop waited for the I/O thread {} times (nothing dropped)",
                self.queue_full_waits
            )?;
        }
        match self.io_cpu_ns {
            Some(ns) => write!(f, "; I/O thread CPU {:.1} ms", ns as f64 / 1e6),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The summary line names the I/O thread's CPU time in ms when it is known, and nothing
    /// otherwise; on Linux a thread's CPU time is read and grows with work.
    #[test]
    fn the_summary_line_gives_the_io_thread_cpu_time_when_known() {
        let mut s = RecordStats {
            path: PathBuf::from("r.mcap"),
            state_messages: 3,
            ..RecordStats::default()
        };
        assert!(s.to_string().ends_with("the disk kept up (no waits)"));
        s.io_cpu_ns = Some(23_750_000);
        assert!(
            s.to_string()
                .ends_with("(no waits); I/O thread CPU 23.8 ms"),
            "{s}"
        );
        if cfg!(target_os = "linux") {
            let a = thread_cpu_ns().unwrap();
            let mut x = 0u64;
            for i in 0..3_000_000u64 {
                x = std::hint::black_box(x.wrapping_mul(31).wrapping_add(i));
            }
            assert!(thread_cpu_ns().unwrap() > a, "{x}");
        }
    }
}
