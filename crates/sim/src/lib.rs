//! # sim — the host simulator of the IRb 6 digital twin
//!
//! Scenarios (TOML), the experiments of the thesis run against the physical twin (the
//! [`twin`] crate: plant, emulated PC, clock, robot file), their outputs (metrics JSON, CSV
//! traces, PNG plots, `run.mcap`), live state and commands over iceoryx2, the studies (sweeps,
//! identification, impact, fault campaign, soak, reproduction report) and the `sim` command
//! line (`cargo run --release` runs the default scenario and prints its summary).
//!
//! # The wings, in import order (each imports only the ones before it)
//!
//! | wing | what | where a new … goes |
//! |---|---|---|
//! | [`twin`] (crate) | plant, environment, JR3, emulated PC, clock, robot file, drive, URDF, PRNG | plant model, device |
//! | [`scenario`] | TOML parsing and validation, dotted-path edits, the `[[faults]]` specs | scenario field, fault kind (spec) |
//! | [`command`] | what may change a running experiment between cycles: wire types, validation, apply | remote command |
//! | [`experiments`] | one [`experiments::Experiment`] per scenario kind (chapter-4 model, firmware 1-DOF, firmware 3-axis + PID baseline), their shared set-up, the run loop, [`experiments::CycleObserver`], traces, metrics | experiment, metric |
//! | [`outputs`] | a run's folder, plots, the MCAP recorder, the 3-D scene | output of every run, plot |
//! | [`live`] | iceoryx2 state publisher/subscriber, command server/client, real-time pacing | live channel |
//! | [`studies`] | sweep, identify, impact, fault campaign, soak, reproduction report | study |
//! | [`replay`] | `sim replay`: the firmware against a recorded bus trace (`docs/bus-trace.md`) | — |
//! | [`cli`] | the `sim` commands | CLI command |
//!
//! [`outputs`] and [`live`] are siblings (neither imports the other); [`error`] ([`SimError`])
//! is below every wing. The fuzz invariants are test support and live outside the library
//! (`tests/support/scenario_fuzz.rs`, `testkit::fuzz`).
//!
//! ```
//! let sc = sim::scenario::Scenario::load("fig4_4").unwrap();
//! let res = sim::experiments::run(&sc, 1, &mut |_| {}).unwrap();
//! let m = &res.variants[0].metrics;
//! assert!(m.contact_time_s.is_some());
//! assert!((m.final_f_mm - sc.expected_f_mm()).abs() < 0.05); // (3.7)
//! ```
//!
//! [`experiments::run_observed`] with a [`experiments::CycleObserver`]:
//! [`outputs::record::Recorder`] (`run.mcap`), [`live::LivePublisher`] (iceoryx2),
//! [`live::Pacer`] (`--realtime`); [`outputs::run_to_dir`] does what `sim run` does.
//!
//! This is a host crate: it always links `std` (the `std` feature exists only for the workspace
//! convention and changes nothing).
#![deny(unsafe_code)]
// the `ZeroCopySend` derives of `live` (state payload) and `command` (request/reply payloads)
// emit an `unsafe impl`; their modules allow exactly that, nothing else does (but
// `cli/signals.rs`: `sigaction` and `_exit` for SIGINT/SIGTERM)
// index loops mirror the matrix formulas (Jᵀ F, ∂p/∂M = J ∂q/∂M)
#![allow(clippy::needless_range_loop)]

pub mod cli;
pub mod command;
pub mod error;
pub mod experiments;
pub mod live;
pub mod outputs;
pub mod replay;
pub mod scenario;
pub mod studies;

pub use error::SimError;
