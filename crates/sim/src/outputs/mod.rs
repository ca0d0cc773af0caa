//! What a run leaves behind: its folder ([`run_to_dir`]: `metrics.json`, CSV traces, PNG
//! plots, `run.mcap`), the plots ([`plot`]), the MCAP recording ([`record`], a
//! [`crate::experiments::CycleObserver`] with its `mcap-io` thread) and its Foxglove 3-D channels
//! ([`scene3d`]), the live Foxglove server (`foxglove_live`, feature `foxglove-live`), and
//! the run's text summary (`RunResult::summary`).
//!
//! A new output of every run: a file written in `RunResult::write` (`run_dir.rs`), or a
//! channel of the recorder. Kind-specific behaviour (3-D channels, table pose, summary note)
//! comes from the experiment ([`crate::experiments::Experiment`]), not from a `match` on the
//! kind.

#[cfg(feature = "foxglove-live")]
pub mod foxglove_live;
pub mod plot;
pub mod record;
mod run_dir;
pub mod scene3d;
mod staging;

pub use run_dir::{
    FULL_DISK_HOOK, RecordedRun, RunEnds, run_to_dir, run_to_dir_bus, run_to_dir_unrecorded,
    run_to_dir_with,
};
pub use staging::{check_output_folder, is_run_output};
