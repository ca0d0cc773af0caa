//! # sim — the host simulator of the IRb 6 digital twin
//!
//! The plant (power stage, DC motors, transmission elasticity, surfaces with friction, the JR3
//! sensor), the multi-rate clock, scenarios (TOML), the chapter-4 experiments of the thesis,
//! metrics, CSV traces and PNG plots, and the `sim` command-line program
//! (`cargo run --release` runs the default scenario and prints its summary).
//!
//! Main types: [`robot::RobotFile`] (all plant parameters, `robots/irb6.toml`),
//! [`plant::MotorAxis`] / [`plant::JointModel`], [`environment::Surface`], [`jr3::Jr3`],
//! [`clock::Clock`], [`scenario::Scenario`], [`fig5`] (§5.1) and [`fig52`] (§5.2: the real
//! firmware's 3-axis force control and the PID baseline), [`run::run`] → [`run::RunResult`]
//! (`write`, `summary`, `metrics_json`), [`metrics::Metrics`] / [`metrics::Metrics3`]; [`run::run_observed`] with a
//! [`observe::CycleObserver`]: [`record::Recorder`] (`run.mcap`), [`live::LivePublisher`]
//! (iceoryx2), [`observe::Pacer`] (`--realtime`).
//!
//! ```
//! let sc = sim::scenario::Scenario::load("fig4_4").unwrap();
//! let res = sim::experiments::run(&sc, 1, &mut |_| {}).unwrap();
//! let m = &res.variants[0].metrics;
//! assert!(m.contact_time_s.is_some());
//! assert!((m.final_f_mm - sc.expected_f_mm()).abs() < 0.05); // (3.7)
//! ```
//!
//! This is a host crate: it always links `std` (the `std` feature exists only for the workspace
//! convention and changes nothing).
#![deny(unsafe_code)]
// `live` allows the `ZeroCopySend` derive's `unsafe impl`, nothing else
// index loops mirror the matrix formulas (Jᵀ F, ∂p/∂M = J ∂q/∂M)
#![allow(clippy::needless_range_loop)]

pub mod cli;
pub mod command;

pub mod error;
pub mod experiments;

pub mod fuzz;

pub mod live;
pub mod outputs;

pub mod scenario;
pub mod studies;

pub use error::SimError;
