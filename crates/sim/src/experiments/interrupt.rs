//! The run's interrupt request: one process-global flag that the run loops poll at every
//! cycle boundary (after the cycle's record was observed), so an interrupted run ends
//! after a whole control cycle, never inside one. `sim run` and `sim sweep` set it from
//! their SIGINT/SIGTERM handler (`cli/signals.rs`); nothing else does, so a library caller
//! (Python, tests) that never calls [`request`] never sees an interrupted run.
//!
//! What an interrupted run is: the variant that was running ends after its current cycle
//! (its trace so far is kept), the later variants do not start, and
//! [`super::run_observed`] returns the variants run so far; the caller asks [`requested`]
//! to tell it from a finished run (`sim run` writes `"interrupted": true` into
//! `metrics.json`, exit 130).
//!
//! Only atomics: [`request`] is async-signal-safe.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Asks every running loop of this process to stop after its current cycle; returns
/// whether it had been asked before (the second Ctrl-C). Async-signal-safe.
pub fn request() -> bool {
    REQUESTED.swap(true, Ordering::SeqCst)
}

/// Whether an interrupt was requested (polled by the run loops once per cycle).
#[must_use]
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}
