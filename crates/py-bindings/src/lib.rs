#![forbid(unsafe_code)]
//! # py-bindings — the IRb 6 twin from Python (`import irb6`)
//!
//! A thin PyO3 skin over the Rust crates: no kinematics or control math lives here, only
//! argument checking, numpy conversion and batching. Built by maturin into the wheel `irb6`
//! (extension module `irb6._irb6`, re-exported by `python/irb6/__init__.py`, with `.pyi`
//! stubs and `py.typed`).
//!
//! Host-only (Python needs `std`): unlike the core crates there is no `no_std` mode; the
//! `std` feature exists only for uniformity.
//!
//! ## Python API (see `python/irb6/_irb6.pyi` for the signatures)
//! - [`kin::Robot`]: `fk`, `fk_matrix`, `jacobian`, `fk_jacobian`, `ik` (all four branches),
//!   `ik_nearest`, `joint_to_motor`, `motor_to_joint`, `motor_rates`, `resolve_velocity`,
//!   `resolve_joint_velocity`, `manipulability`, `check_joint_limits`, `within_limits`:
//!   each on one vector or on an `(N, ·)` float64 batch; batches release the GIL and are
//!   split over all cores ([`par`]).
//! - [`kin::VelocityConfig`], [`kin::VelocityStep`].
//! - [`force::AxisConfig`], [`force::AxisController`], [`force::CartesianForceController`],
//!   [`force::AxisState`], [`force::butterworth`].
//! - [`simpy::Scenario`]: the simulator (`crates/sim`): load by name or path, change any
//!   field (re-validated), `run()` with the GIL released → traces as numpy arrays, the CLI's
//!   metrics JSON and the files the CLI writes (CSV traces, PNG plots, `metrics.json`).
//! - [`replaypy`]: `irb6.sim.replay`, the bus replay of a `sim run --record-bus` recording
//!   (`sim::replay`): the verdict, or the open-loop what-if comparison as numpy arrays.
//! - [`ident`]: `identify_arx` (ARX least squares of `sim::studies::identify`) and `excite_joint`
//!   (a step or chirp experiment on one LM628 channel of the twin), as `sim identify` runs.
//! - [`lawpy`]: `irb6.sim.run(scenario, controller=...)`, a Python force law in the
//!   firmware's external-setpoint mode (`sim::experiments::stepping::run_with_law`), and the
//!   built-in §5.1 law's configuration (`law_config`).
//! - [`envs`] and [`stepperpy`]: the environments of `irb6.sim.ContactEnv` / `ContactVectorEnv`
//!   (`sim::experiments::stepping::Stepper` on `firmware_1dof` scenarios,
//!   `sim::experiments::stepping3::Stepper3` on `firmware_3axis` ones; the vector version
//!   steps N twins in one call, GIL released, over the cores).
//! - One exception class per error family ([`errors`]).
//!
//! The batch engine [`par::par_rows`] is plain Rust and is what the criterion bench measures:
//!
//! ```
//! use irb6_py::par::{arr, par_rows};
//! use kinematics::Irb6;
//! let q = vec![0.1; 5 * 3]; // three configurations
//! let mut pos = vec![0.0; 3 * 3];
//! let robot = Irb6::DEFAULT;
//! par_rows(3, [(&q, 5, 5)], [(&mut pos, 3)], |[q], [p]| {
//!     p.copy_from_slice(&robot.fk(&arr(q))?.position_mm);
//!     Ok::<(), kinematics::KinematicsError>(())
//! })
//! .unwrap();
//! assert_eq!(pos[0..3], pos[6..9]);
//! ```

pub mod array;
pub mod envs;
pub mod errors;
pub mod force;
pub mod ident;
pub mod kin;
pub mod lawpy;
pub mod par;
pub mod pool;
pub mod record;
pub mod replaypy;
pub mod simpy;
pub mod stepperpy;

use pyo3::prelude::*;

/// The extension module `irb6._irb6`.
#[pymodule]
fn _irb6(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    m.add_class::<kin::Robot>()?;
    m.add_class::<kin::VelocityConfig>()?;
    m.add_class::<kin::VelocityStep>()?;
    m.add("IK_BRANCHES", kin::IK_BRANCHES)?;
    m.add_function(wrap_pyfunction!(kin::_robot_from_params, m)?)?;
    m.add_function(wrap_pyfunction!(kin::rpy_to_rotation, m)?)?;
    m.add_function(wrap_pyfunction!(kin::rotation_to_rpy, m)?)?;
    force::register(m)?;
    simpy::register(m)?;
    record::register(m)?;
    replaypy::register(m)?;
    ident::register(m)?;
    lawpy::register(m)?;
    stepperpy::register(m)?;
    Ok(())
}
