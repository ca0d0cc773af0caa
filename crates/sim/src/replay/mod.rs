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
//! | `read.rs` | [`read_recording`]: the scenario name, the trace segments and state messages per variant |
//! | `run.rs` | [`replay`]: the firmware against [`hal_isreg::trace::ReplayBus`]; [`Verdict`], [`Divergence`] |

mod read;
mod run;

pub use read::{Recording, Segment, VariantRecording, read_recording};
pub use run::{AccessDiff, Divergence, Verdict, replay};
