//! Scenarios: TOML files in `crates/sim/scenarios/` (compiled in) or any path.
//!
//! Unknown fields are rejected, and every error names the file, the line, the field, the value
//! and its unit ([`crate::SimError::Parse`], [`crate::SimError::Invalid`]).
//!
//! | file | what |
//! |---|---|
//! | `mod.rs` | the validated types ([`Scenario`], [`Kind`], [`Variant`], …), [`BUILTIN`], [`Scenario::load`] |
//! | `raw.rs` | the TOML schema as written (serde, spans) |
//! | `parse.rs` | [`Scenario::parse`] (one check function per table), [`Scenario::load`] |
//! | `check.rs` | the located value checks |
//! | `exact.rs` | [`Exact`]: an array field of exactly N numbers (no element silently dropped) |
//! | `fields.rs` | fields a kind does not use, rejected for that kind |
//! | `file.rs` | [`read_scenario_file`], [`read_bounded_file`]: only a regular file below a size limit |
//! | `task.rs` | the §5.2 `[task]` table and the `[controller]` robustness settings |
//! | [`faults`] | the `[[faults]]` tables: every fault kind, its parameters, its specified outcome |
//! | [`edit`] | dotted-path changes of a scenario's TOML (`sim sweep`, Python `Scenario.set`) |
//!
//! A new scenario field: its raw form in `raw.rs`, its check in `parse.rs` (or `task.rs`), its
//! validated form in [`Scenario`]. A new fault kind: [`faults::KINDS`], [`faults::Injection`]
//! and its parser there, its injection in the campaign (`sim::studies::faults`).

use serde::Deserialize;

mod check;
pub mod edit;
mod exact;
pub mod faults;
mod fields;
mod file;
mod parse;
mod raw;
mod task;

/// The built-in scenarios (name, TOML text).
pub const BUILTIN: &[(&str, &str)] = &[
    ("fig4_4", include_str!("../../scenarios/fig4_4.toml")),
    ("fig4_5", include_str!("../../scenarios/fig4_5.toml")),
    ("fig4_6", include_str!("../../scenarios/fig4_6.toml")),
    ("fig4_7", include_str!("../../scenarios/fig4_7.toml")),
    ("fig4_8", include_str!("../../scenarios/fig4_8.toml")),
    ("fig4_9", include_str!("../../scenarios/fig4_9.toml")),
    ("fig4_10", include_str!("../../scenarios/fig4_10.toml")),
    ("fig5_2", include_str!("../../scenarios/fig5_2.toml")),
    ("fig5_3", include_str!("../../scenarios/fig5_3.toml")),
    ("fig5_4", include_str!("../../scenarios/fig5_4.toml")),
    ("fig5_5", include_str!("../../scenarios/fig5_5.toml")),
    ("fig5_6", include_str!("../../scenarios/fig5_6.toml")),
    ("fig5_7", include_str!("../../scenarios/fig5_7.toml")),
    ("fig5_8", include_str!("../../scenarios/fig5_8.toml")),
    ("fig5_10", include_str!("../../scenarios/fig5_10.toml")),
];

pub use exact::Exact;
pub use file::{
    MAX_RECORDING_BYTES, MAX_SCENARIO_BYTES, read_bounded_file, read_scenario_file, read_text_file,
};

/// The scenario `sim` runs without arguments.
pub const DEFAULT_SCENARIO: &str = "fig5_4";

/// Which experiment family a scenario belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// Chapter 4: the controller (`mrac::AxisController`) through the corrected (4.1)–(4.4)
    /// chain with an ideal joint or the joint model (no firmware, no emulated PC).
    Chapter4,
    /// §5.1: the real firmware (`firmware::Firmware`, mode `ForceZ1Dof`, 4.9 ms cycle, filter
    /// (5.1)) against the emulated PC and the full five-axis plant ([`twin::Twin`]).
    #[serde(rename = "firmware_1dof")]
    Firmware1dof,
    /// §5.2: the real firmware in mode `Force3Axis` (or the `PidForce` baseline), 120 Hz,
    /// filter (5.2), velocity control through the pseudo-inverse, LM628 velocity mode, against
    /// the twin with a (tilted, frictional) table.
    #[serde(rename = "firmware_3axis")]
    Firmware3axis,
}

/// The force law of a `firmware_3axis` run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ForceLaw {
    /// Three adaptive impedance axes (`firmware::Command::Force3Axis`).
    Adaptive,
    /// The plain PID force baseline along z (`firmware::Command::PidForce`, Fig. 5.10).
    Pid,
}

/// The §5.2 task of a `firmware_3axis` scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Task3 {
    /// Reference force in base axes (force the tool exerts; pressing down is `F_z < 0`), N.
    pub reference_n: [f64; 3],
    /// Path of x, y once in contact (`None`: hold).
    pub path: Option<firmware::Path>,
    /// Time in contact before the path starts, s.
    pub path_delay_s: f64,
    /// MRAC gains `a1, a2, b1, b2, c1, c2, wp, wd` (default: the §5.2 preset).
    pub gains: mrac::MracGains,
    /// Impedance of the lateral axes along a path, `m, b, k`.
    pub lateral_impedance: [f64; 3],
    /// PID baseline gains `kp mm/N, ki mm/(N·s), kd mm·s/N, output limit mm, derivative τ s`.
    pub pid: [f64; 5],
    /// `|F_z|` above which the PID baseline stops its approach ramp, N.
    pub pid_contact_threshold_n: f64,
}

/// Robustness modifications of the adaptive laws (beyond the thesis; `[controller]`
/// `leakage_per_s`, `integrator_limits`). The default is off: the thesis's (3.38).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveRobustness {
    /// σ-modification rates of the `f`, `kp`, `kd` integrals, 1/s (`mrac::Leakage`).
    pub leakage: mrac::Leakage,
    /// Symmetric clamps of the `f` (mm), `kp` (mm/N), `kd` (mm·s/N) integrals (anti-windup).
    pub integrator_bounds: [mrac::Bounds; 3],
}

impl Default for AdaptiveRobustness {
    fn default() -> Self {
        Self {
            leakage: mrac::Leakage::OFF,
            integrator_bounds: [mrac::Bounds::UNBOUNDED; 3],
        }
    }
}

impl AdaptiveRobustness {
    /// `b` with these leakage rates and integrator bounds.
    #[must_use]
    pub const fn apply(&self, b: mrac::MracConfigBuilder) -> mrac::MracConfigBuilder {
        let [f, kp, kd] = self.integrator_bounds;
        b.leakage(self.leakage).integrator_bounds(f, kp, kd)
    }
}

/// Joint of the chapter-4 chain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Joint {
    /// `Xm = Xc` (ideal position loop).
    Ideal,
    /// Position loop + velocity regulator + motor (robot file `[joint_model]`).
    Model,
}

/// Which plots to draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Plot {
    /// Force with `Fr − em`.
    Force,
    /// `Xr` and `Xm`.
    Position,
    /// `f`, `kp`, `kd`.
    Adaptive,
    /// `e`, `em`, `ė`, `ėm`.
    Error,
    /// Three-axis runs: `Fx`, `Fy`, `Fz` with their references.
    Force3,
    /// Three-axis runs: `x`, `y`, `z` with the commanded point and `XC`.
    Position3,
    /// Three-axis runs: the xy path against the commanded one (equal axis scaling).
    PathXy,
}

/// The force filter of the firmware scenarios.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ForceFilter {
    /// `butter(3, 5 Hz)` designed at the cycle rate (= (5.1) within its printed rounding).
    Designed,
    /// The printed (5.1) coefficients verbatim (DC gain 1.032, docs/errata/mrac.md §5).
    Printed,
}

/// Firmware-scenario settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirmwareSettings {
    /// Plant tick, s.
    pub plant_dt_s: f64,
    /// LM628 proportional gain in force mode (not printed).
    pub lm628_kp: u16,
    /// LM628 derivative gain in force mode (not printed).
    pub lm628_kd: u16,
    /// Force filter.
    pub filter: ForceFilter,
}

/// One run of a scenario (a curve in its figures).
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    /// Legend label.
    pub label: String,
    /// Joint.
    pub joint: Joint,
    /// Approach speed, mm/s.
    pub speed_mm_s: f64,
    /// Impedance `m` (N·s²/mm), `b` (N·s/mm), `k` (N/mm).
    pub impedance: [f64; 3],
    /// Reference-model damping ratio.
    pub zeta: f64,
    /// Reference-model natural frequency, rad/s.
    pub omega_rad_s: f64,
    /// Force law (`firmware_3axis` only; others: adaptive).
    pub law: ForceLaw,
}

/// A validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Name (built-in name or file stem).
    pub name: String,
    /// Title for plots and summaries.
    pub title: String,
    /// Experiment family.
    pub kind: Kind,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Seed of the noise streams (CLI `--seed` overrides).
    pub seed: u64,
    /// Plots to draw.
    pub plots: Vec<Plot>,
    /// Initial reference force, N.
    pub reference_force_n: f64,
    /// Steps of the reference force `(t_s, fr_n)`.
    pub force_steps: Vec<(f64, f64)>,
    /// Controller period, s.
    pub controller_dt_s: f64,
    /// Plant integration step, s.
    pub plant_dt_s: f64,
    /// Measurement noise added to the force, N rms.
    pub force_noise_n_rms: f64,
    /// Leakage and integrator bounds of the adaptive laws (default off = the thesis).
    pub robustness: AdaptiveRobustness,
    /// Start of the approach, mm.
    pub start_mm: f64,
    /// Surface position `xE`, mm.
    pub surface_mm: f64,
    /// Surface stiffness `kE`, N/mm.
    pub surface_stiffness_n_per_mm: f64,
    /// Surface damping, N·s/mm.
    pub surface_damping_n_s_per_mm: f64,
    /// Table tilt about the base x axis, degrees (§5.2: 3°).
    pub surface_tilt_deg: f64,
    /// Coulomb friction coefficient of the surface, 1.
    pub friction_coefficient: f64,
    /// Viscous tangential friction, N·s/mm.
    pub viscous_n_s_per_mm: f64,
    /// Speed below which Coulomb friction is regularised (linear), mm/s.
    pub stick_speed_mm_s: f64,
    /// Tangential stiffness of the sticking contact, N/mm (0: regularised Coulomb only).
    pub stick_stiffness_n_per_mm: f64,
    /// The runs (at least one).
    pub variants: Vec<Variant>,
    /// Firmware settings (kinds `firmware_1dof`, `firmware_3axis`).
    pub firmware: Option<FirmwareSettings>,
    /// Impact compensation of the z axis (`[impact]`, `firmware_1dof` only; `None` = off, the
    /// thesis's scheme).
    pub impact: Option<mrac::ImpactConfig>,
    /// The §5.2 task (kind `firmware_3axis`).
    pub task: Option<Task3>,
    /// Injected faults (`[[faults]]`, [`faults`]; run by `sim faults --scenario`).
    pub faults: Vec<faults::FaultSpec>,
}

impl Scenario {
    /// The expected adaptive position (3.7): `xE + fR/kE` for the final reference, mm.
    #[must_use]
    pub fn expected_f_mm(&self) -> f64 {
        let fr = self
            .force_steps
            .last()
            .map_or(self.reference_force_n, |s| s.1);
        self.surface_mm + fr / self.surface_stiffness_n_per_mm
    }
}
