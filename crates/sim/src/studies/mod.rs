//! Studies: many runs, or runs with a question, on top of the experiments and their outputs.
//!
//! | module | `sim` command | what |
//! |---|---|---|
//! | [`sweep`] | `sim sweep` | any scenario field over a grid or a random sample, in parallel; table, best, plots |
//! | [`identify`] | `sim identify` | ARX least squares of a joint loop from a twin experiment or a CSV log |
//! | [`impact`] | (example `impact_series`) | impact compensation: calibration from impact runs, approach-speed series |
//! | [`faults`] | `sim faults` | the fault campaign: every fault kind injected into a running fig5_8, detection, reaction, record |
//! | [`soak`] | (`tests/soak.rs`) | hour-long streaming runs with per-window statistics |
//! | [`report`] | `sim report` | `REPRODUCTION.md` and `docs/figures/`: every thesis figure with a computed verdict |
//!
//! A new study: a module here (a folder when it has parts: its computation, its table or
//! plot), its command in [`crate::cli`].

pub mod faults;
pub mod identify;
pub mod impact;
pub mod report;
pub mod soak;
pub mod sweep;
