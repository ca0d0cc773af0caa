#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]
//! # mrac — adaptive impedance force control of the ASEA IRb 6 twin
//!
//! The force-control contribution of R. Kamnik's 1995 thesis (§3–§5): a position-based
//! impedance filter (3.1) whose reference trajectory `xR = f + kp e + kd ė` (3.8) is adapted
//! by model-reference adaptive control (3.38) so that the contact force follows a prescribed
//! course to `fR` on a surface of **unknown position `xE` and stiffness `kE`**
//! (`f → xE + fR/kE`, (3.7)). `no_std`, `f64`, no allocation, no panic on input.
//!
//! Units everywhere: mm, N, N/mm, s (in names: `_mm`, `_n`, `_s`, `_hz`, `_rad_s`).
//!
//! ## Main types
//! - [`ImpedanceFilter`] (3.1), thesis Euler or exact ZOH ([`Discretisation`]), velocity reset at
//!   contact, bumpless online M, B, K change ([`ImpedanceParams`]).
//! - [`ReferenceModel`] (3.10)–(3.11) with free-motion following and contact start
//!   `em = fR, ėm = 0`.
//! - [`AdaptiveLaw`] (3.38) configured by [`MracConfig::builder`] ([`MracGains`], integrator
//!   [`Bounds`], [`FLawSign`], σ-modification [`Leakage`] — off by default, the thesis law
//!   drifts under noise, see [`adaptive`]); validation checks positivity and (3.31) `wp/wd < 2ζω`.
//! - [`ContactDetector`]: threshold + hysteresis, latched or re-armed.
//! - [`Butterworth::lowpass`] → [`Iir`] (DF-II transposed), and the printed (5.1)/(5.2) filters
//!   [`Iir::thesis_5_1`], [`Iir::thesis_5_2`].
//! - [`PidForceController`]: the Fig. 5.10 PID external force control baseline.
//! - [`ForceLaw`]: the interface of a law along one axis ((filtered force, `fR`, desired point,
//!   dt) → `XC`, contact events); implemented by [`AxisController`], [`PidLaw`], [`ImpedanceLaw`].
//! - [`ImpactCompensation`] (beyond the thesis, off by default): subtract an identified impact
//!   transient ([`ImpactModel`], [`ImpactCompensator`]) from the force the laws see after contact.
//! - [`AxisController`] (one axis, snapshot [`AxisState`]) and [`CartesianForceController`]
//!   (three axes, §5.2, with the lateral law [`LateralLaw`]: x, y adaptive, or the impedance
//!   around a path point with the hold at first contact) — the firmware's 3-axis mode runs it.
//!
//! ## The sign of the `f(t)` law (erratum of (3.32))
//!
//! From (3.9), `β0 = k (fR + kE xE − kE f)/m`, so `β̇0 = −(k kE/m) ḟ`, not `+` as (3.32) prints.
//! Condition (3.28) `β̇0 = −γ0 q − γ0' q̇` then gives `f = f(0) + a1 ∫q dt + a2 q`: the opposite of
//! the printed (3.38). With the printed sign the robot backs away from the surface
//! ([`FLawSign::AsPrinted`] exists to prove that in tests). Details: [`adaptive`] and
//! `docs/errata/mrac.md`.
//!
//! ## ω is rad/s
//!
//! The thesis's "ω = 20 Hz" (and 100 Hz, 5 Hz, 10 Hz) are entered as gains of its Simulink
//! blocks; this crate takes `omega_rad_s` and the thesis presets use the printed numbers as
//! rad/s (see `docs/errata/mrac.md` for the evidence and the test that pins it).
//!
//! ## Faults and numerics
//!
//! A non-finite force or time step (or `dt ≤ 0`) latches a [`Fault`] in [`FaultFlags`], integrates
//! nothing and returns the previous snapshot marked `rejected`; a step that would produce a
//! non-finite value is rolled back the same way ([`Fault::NonFiniteState`]), so `XC` is always
//! finite. Configuration errors are [`ConfigError`]s naming the [`Param`]. Decaying states are
//! flushed to zero below 1e-200 so a long contact never computes on slow subnormal numbers.
//!
//! ## Example
//!
//! ```
//! use mrac::{AxisConfig, AxisController};
//! // §4: approach a 64 N/mm surface at 30 mm with 20 mm/s, ideal position loop, fR = 10 N
//! let mut axis = AxisController::new(AxisConfig::thesis_sec4(), 25.0).unwrap();
//! let dt = 1.0 / 204.0;
//! let mut x = 25.0;
//! for n in 0..(20.0 / dt) as u32 {
//!     let force = if x > 30.0 { 64.0 * (x - 30.0) } else { 0.0 };
//!     x = axis.step_tracking(force, 25.0 + 20.0 * dt * f64::from(n), dt).xc_mm;
//! }
//! let s = axis.state();
//! assert!(s.in_contact);
//! assert!((s.force_n - 10.0).abs() < 0.05);
//! assert!((s.f_mm - (30.0 + 10.0 / 64.0)).abs() < 0.01);
//! ```

pub mod adaptive;
pub mod axis;
pub mod cartesian;
pub mod contact;
pub mod error;
pub mod iir;
pub mod impact;
pub mod impedance;
pub mod law;
mod math;
pub mod pid;
pub mod reference;

pub use adaptive::{
    AdaptiveIntegrals, AdaptiveLaw, AdaptiveOutput, Bounds, FLawSign, Leakage, MracConfig,
    MracConfigBuilder, MracGains,
};
pub use axis::{
    AdaptationMode, AxisConfig, AxisController, AxisState, FreeMotion, ReferenceChange,
};
pub use cartesian::{Axis, CartesianContact, CartesianForceController, CartesianState, LateralLaw};
pub use contact::{ContactConfig, ContactDetector, ContactEvent, ContactLatch, ContactPolarity};
pub use error::{ConfigError, Fault, FaultFlags, Param};
pub use iir::{Butterworth, Iir, MAX_ORDER};
pub use impact::{ImpactCompensation, ImpactCompensator, ImpactConfig, ImpactModel};
pub use impedance::{Discretisation, ImpedanceFilter, ImpedanceParams};
pub use law::{ForceLaw, ImpedanceLaw, LawInput, LawStep, PidLaw};
pub use pid::{PidForceController, PidGains};
pub use reference::ReferenceModel;
