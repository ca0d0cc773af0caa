//! The command API of a running experiment: change the force reference (1-DOF or per axis),
//! the impedance `M, B, K`, the adaptation gains and the reference model, or request a stop,
//! between two firmware cycles. One path for every command source: a remote process over
//! iceoryx2 (`sim command SERVICE …`, the server in `crate::live`) and the fault campaign's
//! injected setpoints meet the same [`validate`] and [`apply`] ([`handle`]).
//!
//! | file | what |
//! |---|---|
//! | `protocol.rs` | the wire types [`Irb6CommandV1`] / [`Irb6CommandReplyV1`], the [`kind`] and [`reason`] codes |
//! | `validate.rs` | [`RemoteCommand`], [`Rejection`], [`CommandLimits`], [`validate`], [`apply`], [`handle`], [`Describe`] |
//! | `events.rs` | [`CommandEvent`] / [`CommandEvents`]: what one cycle boundary handled (recorded) |
//! | `words.rs` | [`parse_command`]: the words of `sim command` as a request |
//!
//! # Life of a command
//! The run loop polls the server once per firmware cycle, **between** cycles
//! (`CycleObserver::between_cycles`), without blocking (at most `live::MAX_PER_CYCLE` = 4
//! requests per cycle). Each request is checked by [`validate`] (non-finite values, documented ranges [`CommandLimits`], the Lyapunov condition (3.31) `wp/wd < 2ζω`)
//! and then [`apply`]-ed to the firmware (which may still refuse it, e.g. an impedance change
//! outside force control). A rejected command is never applied; the reply carries a typed
//! reason ([`reason`] code, the value and its allowed interval, a UTF-8 text). An accepted
//! command takes effect at the start of the next firmware cycle: the record with
//! `run_seq = reply.effective_run_seq` is the first one that shows it. Every command (accepted
//! or not) is recorded in `run.mcap` (`/irb6/v<i>/commands` + a `foxglove.Log` line).
//!
//! Only the firmware scenarios (`firmware_1dof`, `firmware_3axis`) poll commands; the
//! chapter-4 scenarios have no firmware (a client gets no reply and times out).
//!
//! # Layout (little-endian, `#[repr(C)]`, alignment 8, no padding; pinned by tests)
//! [`Irb6CommandV1`] (96 bytes): `seq: u64` (chosen by the sender, echoed), `kind: u32`
//! ([`kind`]), `arg: u32` (axis 0 = x, 1 = y, 2 = z, or the stop kind 0 smooth / 1 abrupt /
//! 2 motor off), `values: [f64; 10]` (by kind, units below).
//!
//! | kind | code | `arg` | `values` |
//! |---|---|---|---|
//! | `SET_FORCE` | 1 | – | `[0]` pressing force along −z, N (1-DOF and 3-axis: x, y kept) |
//! | `SET_FORCE_AXES` | 2 | – | `[0..3]` reference `fR` (x, y, z) base axes, N |
//! | `SET_IMPEDANCE` | 3 | axis | `[0..3]` `M` N·s²/mm, `B` N·s/mm, `K` N/mm |
//! | `SET_GAINS` | 4 | axis | `[0..10]` `a1 a2 b1 b2 c1 c2 wp wd ζ ω` (rad/s) |
//! | `STOP` | 5 | stop kind | – |
//!
//! [`Irb6CommandReplyV1`] (248 bytes): `seq: u64`, `received_run_seq: u64` (the last record
//! before the command was read), `effective_run_seq: u64` (first record showing it),
//! `effective_index: u64` (that record's index in the variant's trace), `value: f64`,
//! `min: f64`, `max: f64` (the offending value and its interval, NaN if not applicable),
//! `status: u32` (0 accepted, 1 rejected), `reason: u32` ([`reason`]), `kind: u32`,
//! `variant: u32`, `message: [u8; 176]` (UTF-8, NUL-padded).

mod events;
mod protocol;
mod validate;
mod words;

pub use events::{CommandEvent, CommandEvents, EVENTS_CAPACITY};
pub use protocol::{Irb6CommandReplyV1, Irb6CommandV1, MESSAGE_LEN, kind, reason, set_message};
pub use validate::{CommandLimits, Describe, Rejection, RemoteCommand, apply, handle, validate};
pub use words::parse_command;
