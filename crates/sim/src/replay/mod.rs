//! Replay at the bus: the firmware of a `sim run --record-bus` recording re-executed from its
//! recorded start-up against the recorded port reads, without the plant, its writes and its
//! `StateRecord`s checked bit for bit (`sim replay RUN.mcap`).
//!
//! The firmware sees the world only through `hal_isreg::IoBus`; the recording
//! (`/irb6/v<i>/bus`, `crate::outputs::record`, layout in `docs/bus-trace.md`) is therefore a
//! complete input log of the controller. What is not on the bus comes from the scenario, as
//! the experiment gave it: the firmware configuration, the set-up move, the experiment's
//! command and its Fr steps ([`crate::experiments::rig::FirmwareRun`]). Firmware scenarios
//! only: the chapter-4 experiments run a model without the firmware, and a run that handled
//! remote commands (`--live`) is refused (its commands are not in the trace).
//!
//! | file | what |
//! |---|---|
//! | `csv.rs` | the trace as CSV (a format a real PC's driver shim can write): [`trace_to_csv`], [`trace_from_csv`] |
//! | `read.rs` | [`read_recording`]: the scenario name, the trace segments and state messages per variant |
//! | `suspect.rs` | which recorded read (a JR3 A/D result byte) the recorded state contradicts |
//! | `run.rs` | [`replay`]: the firmware against [`hal_isreg::trace::ReplayBus`]; [`Verdict`], [`Divergence`] |
//! | `whatif.rs` | [`what_if`]: a changed firmware open loop against the recorded reads; [`write_what_if`] (CSV, PNG, summary) |

mod csv;
mod read;
mod run;
mod suspect;
mod whatif;

pub use csv::{CSV_HEADER, trace_from_csv, trace_to_csv};
pub use read::{
    Recording, Segment, VariantRecording, raw_field, raw_numbers, read_recording, state_value,
};
pub use run::{AccessDiff, Divergence, Verdict, replay};
pub use whatif::{
    PLOT_PANEL_HEIGHT_PX, PLOT_WIDTH_PX, WhatIf, WhatIfCycle, what_if, write_what_if,
};
