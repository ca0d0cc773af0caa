//! Scenarios: TOML files in `crates/sim/scenarios/` (compiled in) or any path.
//!
//! Unknown fields are rejected, and every error names the file, the line, the field, the value
//! and its unit ([`SimError::Parse`], [`SimError::Invalid`]).

use std::ops::Range;
use std::path::Path;

use serde::Deserialize;
use toml::Spanned;

use crate::error::SimError;

/// The built-in scenarios (name, TOML text).
pub const BUILTIN: &[(&str, &str)] = &[
    ("fig4_4", include_str!("../scenarios/fig4_4.toml")),
    ("fig4_5", include_str!("../scenarios/fig4_5.toml")),
    ("fig4_6", include_str!("../scenarios/fig4_6.toml")),
    ("fig4_7", include_str!("../scenarios/fig4_7.toml")),
    ("fig4_8", include_str!("../scenarios/fig4_8.toml")),
    ("fig4_9", include_str!("../scenarios/fig4_9.toml")),
    ("fig4_10", include_str!("../scenarios/fig4_10.toml")),
    ("fig5_2", include_str!("../scenarios/fig5_2.toml")),
    ("fig5_3", include_str!("../scenarios/fig5_3.toml")),
    ("fig5_4", include_str!("../scenarios/fig5_4.toml")),
    ("fig5_5", include_str!("../scenarios/fig5_5.toml")),
    ("fig5_6", include_str!("../scenarios/fig5_6.toml")),
    ("fig5_7", include_str!("../scenarios/fig5_7.toml")),
    ("fig5_8", include_str!("../scenarios/fig5_8.toml")),
    ("fig5_10", include_str!("../scenarios/fig5_10.toml")),
];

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

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    title: String,
    kind: Kind,
    duration_s: Spanned<f64>,
    #[serde(default)]
    seed: Option<u64>,
    #[serde(default)]
    plots: Option<Vec<Plot>>,
    controller: RawController,
    approach: RawApproach,
    surface: RawSurface,
    #[serde(default)]
    joint: Option<RawJoint>,
    #[serde(default)]
    firmware: Option<RawFirmware>,
    #[serde(default)]
    task: Option<RawTask>,
    #[serde(default)]
    impact: Option<Spanned<RawImpact>>,
    #[serde(default)]
    variant: Vec<RawVariant>,
    #[serde(default)]
    faults: Vec<crate::faults::RawFault>,
}

/// `[impact]`: impact compensation (beyond the thesis; `crate::impact`, `mrac::impact`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawImpact {
    b: [f64; 3],
    a: [f64; 2],
    window_s: f64,
    #[serde(default)]
    fade_s: f64,
    #[serde(default = "one")]
    gain: f64,
}

fn one() -> f64 {
    1.0
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTask {
    reference_n: Spanned<[f64; 3]>,
    #[serde(default)]
    line_mm: Option<Spanned<[f64; 3]>>,
    #[serde(default)]
    circle_center_offset_mm: Option<Spanned<[f64; 2]>>,
    #[serde(default)]
    circle_sweep_deg: Option<Spanned<f64>>,
    #[serde(default)]
    path_speed_mm_s: Option<Spanned<f64>>,
    #[serde(default)]
    path_delay_s: Option<Spanned<f64>>,
    #[serde(default)]
    gains: Option<Spanned<[f64; 8]>>,
    #[serde(default)]
    lateral_impedance: Option<Spanned<[f64; 3]>>,
    #[serde(default)]
    pid: Option<Spanned<[f64; 5]>>,
    #[serde(default)]
    pid_contact_threshold_n: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFirmware {
    plant_dt_s: Spanned<f64>,
    lm628_kp: Spanned<f64>,
    lm628_kd: Spanned<f64>,
    #[serde(default)]
    filter: Option<ForceFilter>,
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

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawController {
    impedance: Spanned<[f64; 3]>,
    zeta: Spanned<f64>,
    omega_rad_s: Spanned<f64>,
    reference_force_n: Spanned<f64>,
    dt_s: Spanned<f64>,
    #[serde(default)]
    force_steps: Vec<Spanned<[f64; 2]>>,
    #[serde(default)]
    force_noise_n_rms: Option<Spanned<f64>>,
    #[serde(default)]
    leakage_per_s: Option<Spanned<[f64; 3]>>,
    #[serde(default)]
    integrator_limits: Option<Spanned<[f64; 3]>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawApproach {
    start_mm: Spanned<f64>,
    speed_mm_s: Spanned<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSurface {
    position_mm: Spanned<f64>,
    stiffness_n_per_mm: Spanned<f64>,
    #[serde(default)]
    damping_n_s_per_mm: Option<Spanned<f64>>,
    #[serde(default)]
    tilt_deg: Option<Spanned<f64>>,
    #[serde(default)]
    friction_coefficient: Option<Spanned<f64>>,
    #[serde(default)]
    viscous_n_s_per_mm: Option<Spanned<f64>>,
    #[serde(default)]
    stick_speed_mm_s: Option<Spanned<f64>>,
    #[serde(default)]
    stick_stiffness_n_per_mm: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawJoint {
    model: Joint,
    plant_dt_s: Spanned<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVariant {
    label: String,
    #[serde(default)]
    joint: Option<Joint>,
    #[serde(default)]
    speed_mm_s: Option<Spanned<f64>>,
    #[serde(default)]
    impedance: Option<Spanned<[f64; 3]>>,
    #[serde(default)]
    zeta: Option<Spanned<f64>>,
    #[serde(default)]
    omega_rad_s: Option<Spanned<f64>>,
    #[serde(default)]
    law: Option<ForceLaw>,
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
    /// Injected faults (`[[faults]]`, [`crate::faults`]; run by `sim faults --scenario`).
    pub faults: Vec<crate::faults::FaultSpec>,
}

struct Ctx<'a> {
    file: &'a str,
    text: &'a str,
}

impl Ctx<'_> {
    fn line(&self, span: &Range<usize>) -> usize {
        let end = span.start.min(self.text.len());
        self.text.as_bytes()[..end]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1
    }

    fn check(
        &self,
        v: &Spanned<f64>,
        field: &str,
        unit: &'static str,
        ok: impl Fn(f64) -> bool,
        reason: &'static str,
    ) -> Result<f64, SimError> {
        let x = *v.get_ref();
        if x.is_finite() && ok(x) {
            Ok(x)
        } else {
            Err(SimError::Invalid {
                file: self.file.to_owned(),
                line: self.line(&v.span()),
                field: field.to_owned(),
                value: format!("{x}"),
                unit,
                reason,
            })
        }
    }

    fn check3(&self, v: &Spanned<[f64; 3]>, field: &str) -> Result<[f64; 3], SimError> {
        let x = *v.get_ref();
        if x.iter().all(|a| a.is_finite() && *a > 0.0) {
            Ok(x)
        } else {
            Err(SimError::Invalid {
                file: self.file.to_owned(),
                line: self.line(&v.span()),
                field: field.to_owned(),
                value: format!("{x:?}"),
                unit: "[N·s²/mm, N·s/mm, N/mm]",
                reason: "impedance m, b, k must all be finite and > 0",
            })
        }
    }
}

fn pos(x: f64) -> bool {
    x > 0.0
}

fn parse_task(cx: &Ctx<'_>, t: &RawTask) -> Result<Task3, SimError> {
    let bad = |span: Range<usize>, field: &str, value: String, unit, reason| SimError::Invalid {
        file: cx.file.to_owned(),
        line: cx.line(&span),
        field: format!("task.{field}"),
        value,
        unit,
        reason,
    };
    let r = *t.reference_n.get_ref();
    if !r.iter().all(|x| x.is_finite() && x.abs() <= 220.0) {
        return Err(bad(
            t.reference_n.span(),
            "reference_n",
            format!("{r:?}"),
            "N",
            "components must be finite and within the JR3 range ±220 N",
        ));
    }
    let speed = match &t.path_speed_mm_s {
        Some(v) => Some(cx.check(
            v,
            "task.path_speed_mm_s",
            "mm/s",
            |x| x > 0.0 && x <= 500.0,
            "must be in (0, 500] mm/s",
        )?),
        None => None,
    };
    let path = match (&t.line_mm, &t.circle_center_offset_mm) {
        (Some(_), Some(c)) => {
            return Err(bad(
                c.span(),
                "circle_center_offset_mm",
                format!("{:?}", c.get_ref()),
                "mm",
                "give either line_mm or a circle, not both",
            ));
        }
        (Some(l), None) => {
            let d = *l.get_ref();
            if !d.iter().all(|x| x.is_finite() && x.abs() <= 500.0) {
                return Err(bad(
                    l.span(),
                    "line_mm",
                    format!("{d:?}"),
                    "mm",
                    "components must be finite and within ±500 mm",
                ));
            }
            Some(firmware::Path::Line {
                delta_mm: d,
                speed_mm_s: speed.unwrap_or(100.0),
            })
        }
        (None, Some(c)) => {
            let o = *c.get_ref();
            if !o.iter().all(|x| x.is_finite() && x.abs() <= 300.0) || o[0].hypot(o[1]) < 1.0 {
                return Err(bad(
                    c.span(),
                    "circle_center_offset_mm",
                    format!("{o:?}"),
                    "mm",
                    "must be finite, within ±300 mm, radius ≥ 1 mm",
                ));
            }
            let sweep = match &t.circle_sweep_deg {
                Some(v) => cx.check(
                    v,
                    "task.circle_sweep_deg",
                    "deg",
                    |x| x != 0.0 && x.abs() <= 3600.0,
                    "must be non-zero and within ±3600°",
                )?,
                None => 360.0,
            };
            Some(firmware::Path::Circle {
                center_offset_mm: o,
                sweep_rad: sweep.to_radians(),
                speed_mm_s: speed.unwrap_or(30.0),
            })
        }
        (None, None) => None,
    };
    let delay = match &t.path_delay_s {
        Some(v) => cx.check(v, "task.path_delay_s", "s", |x| x >= 0.0, "must be ≥ 0")?,
        None => 1.0,
    };
    let gains = match &t.gains {
        Some(g) => {
            let a = *g.get_ref();
            if !a.iter().all(|x| x.is_finite() && *x > 0.0) {
                return Err(bad(
                    g.span(),
                    "gains",
                    format!("{a:?}"),
                    "[a1, a2, b1, b2, c1, c2, wp, wd]",
                    "all gains must be finite and > 0",
                ));
            }
            mrac::MracGains {
                a1: a[0],
                a2: a[1],
                b1: a[2],
                b2: a[3],
                c1: a[4],
                c2: a[5],
                wp: a[6],
                wd: a[7],
            }
        }
        None => mrac::MracGains::THESIS_SEC5_2,
    };
    let lateral = match &t.lateral_impedance {
        Some(v) => cx.check3(v, "task.lateral_impedance")?,
        None => [1.0, 6.32, 10.0],
    };
    let pid = match &t.pid {
        Some(v) => {
            let a = *v.get_ref();
            if !a.iter().all(|x| x.is_finite() && *x >= 0.0) || a[3] <= 0.0 {
                return Err(bad(
                    v.span(),
                    "pid",
                    format!("{a:?}"),
                    "[mm/N, mm/(N·s), mm·s/N, mm, s]",
                    "gains must be finite and ≥ 0, the output limit > 0",
                ));
            }
            a
        }
        None => [0.05, 0.5, 0.0, 50.0, 0.0],
    };
    let thr = match &t.pid_contact_threshold_n {
        Some(v) => cx.check(v, "task.pid_contact_threshold_n", "N", pos, "must be > 0")?,
        None => 1.0,
    };
    Ok(Task3 {
        reference_n: r,
        path,
        path_delay_s: delay,
        gains,
        lateral_impedance: lateral,
        pid,
        pid_contact_threshold_n: thr,
    })
}

/// `[controller] leakage_per_s = [σ_f, σ_kp, σ_kd]` (finite, ≥ 0, ≤ 1000 1/s) and
/// `integrator_limits = [f mm, kp mm/N, kd mm·s/N]` (> 0, `inf` allowed).
fn parse_robustness(cx: &Ctx<'_>, c: &RawController) -> Result<AdaptiveRobustness, SimError> {
    let mut r = AdaptiveRobustness::default();
    if let Some(v) = &c.leakage_per_s {
        let a = *v.get_ref();
        if !a
            .iter()
            .all(|x| x.is_finite() && (0.0..=1000.0).contains(x))
        {
            return Err(SimError::Invalid {
                file: cx.file.to_owned(),
                line: cx.line(&v.span()),
                field: "controller.leakage_per_s".to_owned(),
                value: format!("{a:?}"),
                unit: "[1/s, 1/s, 1/s] (f, kp, kd)",
                reason: "leakage rates must be finite and in [0, 1000] 1/s",
            });
        }
        r.leakage = mrac::Leakage {
            f_per_s: a[0],
            kp_per_s: a[1],
            kd_per_s: a[2],
        };
    }
    if let Some(v) = &c.integrator_limits {
        let a = *v.get_ref();
        if !a.iter().all(|x| !x.is_nan() && *x > 0.0) {
            return Err(SimError::Invalid {
                file: cx.file.to_owned(),
                line: cx.line(&v.span()),
                field: "controller.integrator_limits".to_owned(),
                value: format!("{a:?}"),
                unit: "[mm, mm/N, mm·s/N] (f, kp, kd)",
                reason: "integrator limits must be > 0 (inf: unbounded)",
            });
        }
        r.integrator_bounds = a.map(mrac::Bounds::symmetric);
    }
    Ok(r)
}

impl Scenario {
    /// Parses scenario text; `file` names it in errors, `name` is the scenario name.
    ///
    /// # Errors
    /// [`SimError::Parse`] for TOML/schema errors, [`SimError::Invalid`] for bad values.
    pub fn parse(text: &str, file: &str, name: &str) -> Result<Self, SimError> {
        let cx = Ctx { file, text };
        let raw: RawScenario = toml::from_str(text).map_err(|e| {
            let (line, column) = e.span().map_or((1, 1), |s| {
                let line = cx.line(&s);
                let start = s.start.min(text.len());
                let col = start - text[..start].rfind('\n').map_or(0, |p| p + 1) + 1;
                (line, col)
            });
            SimError::Parse {
                file: file.to_owned(),
                line,
                column,
                message: e.message().to_owned(),
            }
        })?;
        let duration_s = cx.check(
            &raw.duration_s,
            "duration_s",
            "s",
            |x| x > 0.0 && x <= 600.0,
            "must be in (0, 600] s",
        )?;
        let c = &raw.controller;
        let impedance = cx.check3(&c.impedance, "controller.impedance")?;
        let zeta = cx.check(&c.zeta, "controller.zeta", "1", pos, "must be > 0")?;
        let omega = cx.check(
            &c.omega_rad_s,
            "controller.omega_rad_s",
            "rad/s",
            pos,
            "must be > 0",
        )?;
        let fr = cx.check(
            &c.reference_force_n,
            "controller.reference_force_n",
            "N",
            |x| x.abs() <= 220.0,
            "must be within the JR3 range ±220 N",
        )?;
        let dt = cx.check(
            &c.dt_s,
            "controller.dt_s",
            "s",
            |x| (1e-5..=0.05).contains(&x),
            "must be in [1e-5, 0.05] s",
        )?;
        let mut steps = Vec::new();
        let mut last_t = 0.0;
        for (i, s) in c.force_steps.iter().enumerate() {
            let [t, f] = *s.get_ref();
            let bad = |reason| SimError::Invalid {
                file: file.to_owned(),
                line: cx.line(&s.span()),
                field: format!("controller.force_steps[{i}]"),
                value: format!("[{t}, {f}]"),
                unit: "[s, N]",
                reason,
            };
            if !(t.is_finite() && f.is_finite()) || t <= last_t || t >= duration_s {
                return Err(bad("times must be finite, increasing and inside the run"));
            }
            if f.abs() > 220.0 {
                return Err(bad("force must be within the JR3 range ±220 N"));
            }
            last_t = t;
            steps.push((t, f));
        }
        let noise = match &c.force_noise_n_rms {
            Some(v) => cx.check(
                v,
                "controller.force_noise_n_rms",
                "N",
                |x| x >= 0.0,
                "must be ≥ 0",
            )?,
            None => 0.0,
        };
        let robustness = parse_robustness(&cx, c)?;
        let start = cx.check(
            &raw.approach.start_mm,
            "approach.start_mm",
            "mm",
            |x| x.abs() < 600.0,
            "must be inside the 1-DOF stroke (|x| < 600 mm)",
        )?;
        let speed = cx.check(
            &raw.approach.speed_mm_s,
            "approach.speed_mm_s",
            "mm/s",
            |x| x > 0.0 && x <= 500.0,
            "must be in (0, 500] mm/s",
        )?;
        let xe = cx.check(
            &raw.surface.position_mm,
            "surface.position_mm",
            "mm",
            |x| x.abs() < 600.0,
            "must be inside the 1-DOF stroke (|x| < 600 mm)",
        )?;
        if xe <= start {
            return Err(SimError::Invalid {
                file: file.to_owned(),
                line: cx.line(&raw.surface.position_mm.span()),
                field: "surface.position_mm".into(),
                value: format!("{xe}"),
                unit: "mm",
                reason: "the surface must lie ahead of approach.start_mm (contact at X > XE)",
            });
        }
        let ke = cx.check(
            &raw.surface.stiffness_n_per_mm,
            "surface.stiffness_n_per_mm",
            "N/mm",
            pos,
            "must be > 0",
        )?;
        let de = match &raw.surface.damping_n_s_per_mm {
            Some(v) => cx.check(
                v,
                "surface.damping_n_s_per_mm",
                "N·s/mm",
                |x| x >= 0.0,
                "must be ≥ 0",
            )?,
            None => 0.0,
        };
        let missing = |table: &str, why: &'static str| SimError::Invalid {
            file: file.to_owned(),
            line: 1,
            field: table.to_owned(),
            value: "(missing)".into(),
            unit: "table",
            reason: why,
        };
        let (joint, plant_dt, firmware) = match raw.kind {
            Kind::Chapter4 => {
                let j = raw
                    .joint
                    .as_ref()
                    .ok_or_else(|| missing("joint", "chapter4 scenarios need a [joint] table"))?;
                let plant_dt = cx.check(
                    &j.plant_dt_s,
                    "joint.plant_dt_s",
                    "s",
                    |x| x > 0.0 && x <= dt,
                    "must be in (0, controller.dt_s]",
                )?;
                let ratio = dt / plant_dt;
                if (ratio - ratio.round()).abs() > 1e-9 * ratio {
                    return Err(SimError::Invalid {
                        file: file.to_owned(),
                        line: cx.line(&j.plant_dt_s.span()),
                        field: "joint.plant_dt_s".into(),
                        value: format!("{plant_dt}"),
                        unit: "s",
                        reason: "must divide controller.dt_s into an integer number of steps",
                    });
                }
                (j.model, plant_dt, None)
            }
            Kind::Firmware1dof | Kind::Firmware3axis => {
                if start != 0.0 {
                    return Err(SimError::Invalid {
                        file: file.to_owned(),
                        line: cx.line(&raw.approach.start_mm.span()),
                        field: "approach.start_mm".into(),
                        value: format!("{start}"),
                        unit: "mm",
                        reason: "the firmware starts at its home pose, X = 0 (thesis X downwards)",
                    });
                }
                let f = raw.firmware.as_ref().ok_or_else(|| {
                    missing("firmware", "firmware scenarios need a [firmware] table")
                })?;
                let plant_dt = cx.check(
                    &f.plant_dt_s,
                    "firmware.plant_dt_s",
                    "s",
                    |x| (1e-6..=50e-6).contains(&x),
                    "must be in [1, 50] µs (AD2S90 emulation step)",
                )?;
                let gain = |v: &Spanned<f64>, field: &str| {
                    cx.check(
                        v,
                        field,
                        "LM628 units",
                        |x| (0.0..=65535.0).contains(&x) && x.fract() == 0.0,
                        "must be an integer in 0..=65535",
                    )
                    .map(|x| x as u16)
                };
                let settings = FirmwareSettings {
                    plant_dt_s: plant_dt,
                    lm628_kp: gain(&f.lm628_kp, "firmware.lm628_kp")?,
                    lm628_kd: gain(&f.lm628_kd, "firmware.lm628_kd")?,
                    filter: f.filter.unwrap_or(ForceFilter::Designed),
                };
                (Joint::Model, plant_dt, Some(settings))
            }
        };
        let base = Variant {
            label: String::from("run"),
            joint,
            speed_mm_s: speed,
            impedance,
            zeta,
            omega_rad_s: omega,
            law: ForceLaw::Adaptive,
        };
        let mut variants = Vec::new();
        for (i, v) in raw.variant.iter().enumerate() {
            let p = |f: &str| format!("variant[{i}].{f}");
            let mut x = base.clone();
            x.label.clone_from(&v.label);
            if let Some(j) = v.joint {
                x.joint = j;
            }
            if let Some(s) = &v.speed_mm_s {
                x.speed_mm_s = cx.check(
                    s,
                    &p("speed_mm_s"),
                    "mm/s",
                    |x| x > 0.0 && x <= 500.0,
                    "must be in (0, 500] mm/s",
                )?;
            }
            if let Some(s) = &v.impedance {
                x.impedance = cx.check3(s, &p("impedance"))?;
            }
            if let Some(s) = &v.zeta {
                x.zeta = cx.check(s, &p("zeta"), "1", pos, "must be > 0")?;
            }
            if let Some(s) = &v.omega_rad_s {
                x.omega_rad_s = cx.check(s, &p("omega_rad_s"), "rad/s", pos, "must be > 0")?;
            }
            if let Some(l) = v.law {
                x.law = l;
            }
            variants.push(x);
        }
        if variants.is_empty() {
            variants.push(base);
        }
        let opt = |v: &Option<Spanned<f64>>,
                   field: &str,
                   unit: &'static str,
                   ok: fn(f64) -> bool,
                   reason: &'static str,
                   default: f64| match v {
            Some(v) => cx.check(v, field, unit, ok, reason),
            None => Ok(default),
        };
        let sf = &raw.surface;
        let tilt = opt(
            &sf.tilt_deg,
            "surface.tilt_deg",
            "deg",
            |x| x.abs() <= 30.0,
            "must be within ±30°",
            0.0,
        )?;
        let mu = opt(
            &sf.friction_coefficient,
            "surface.friction_coefficient",
            "1",
            |x| (0.0..=2.0).contains(&x),
            "must be in [0, 2]",
            0.0,
        )?;
        let visc = opt(
            &sf.viscous_n_s_per_mm,
            "surface.viscous_n_s_per_mm",
            "N·s/mm",
            |x| x >= 0.0,
            "must be ≥ 0",
            0.0,
        )?;
        let stick = opt(
            &sf.stick_speed_mm_s,
            "surface.stick_speed_mm_s",
            "mm/s",
            pos,
            "must be > 0",
            1.0,
        )?;
        let kt = opt(
            &sf.stick_stiffness_n_per_mm,
            "surface.stick_stiffness_n_per_mm",
            "N/mm",
            |x| (0.0..=1000.0).contains(&x),
            "must be in [0, 1000] N/mm",
            0.0,
        )?;
        let task = match (raw.kind, &raw.task) {
            (Kind::Firmware3axis, Some(t)) => Some(parse_task(&cx, t)?),
            (Kind::Firmware3axis, None) => {
                return Err(missing(
                    "task",
                    "firmware_3axis scenarios need a [task] table",
                ));
            }
            (_, Some(t)) => {
                return Err(SimError::Invalid {
                    file: file.to_owned(),
                    line: cx.line(&t.reference_n.span()),
                    field: "task".into(),
                    value: "(table)".into(),
                    unit: "table",
                    reason: "[task] belongs to firmware_3axis scenarios only",
                });
            }
            (_, None) => None,
        };
        let impact = match &raw.impact {
            None => None,
            Some(sp) => {
                let line = cx.line(&sp.span());
                let r = sp.get_ref();
                if raw.kind != Kind::Firmware1dof {
                    return Err(SimError::Invalid {
                        file: file.to_owned(),
                        line,
                        field: "impact".into(),
                        value: "(table)".into(),
                        unit: "table",
                        reason: "[impact] belongs to firmware_1dof scenarios only",
                    });
                }
                let model = mrac::ImpactModel { b: r.b, a: r.a };
                Some(
                    mrac::ImpactConfig::new(model, r.window_s, r.fade_s, r.gain).map_err(|e| {
                        SimError::Invalid {
                            file: file.to_owned(),
                            line,
                            field: "impact".into(),
                            value: format!(
                                "b = {:?}, a = {:?}, window_s = {}, fade_s = {}, gain = {}",
                                r.b, r.a, r.window_s, r.fade_s, r.gain
                            ),
                            unit: "N/(mm/s), s",
                            reason: impact_reason(&e),
                        }
                    })?,
                )
            }
        };
        let faults = crate::faults::parse_faults(file, text, &raw.faults, duration_s)?;
        Ok(Self {
            name: name.to_owned(),
            title: raw.title,
            kind: raw.kind,
            duration_s,
            seed: raw.seed.unwrap_or(1),
            plots: raw
                .plots
                .unwrap_or_else(|| vec![Plot::Force, Plot::Position, Plot::Adaptive, Plot::Error]),
            reference_force_n: fr,
            force_steps: steps,
            controller_dt_s: dt,
            plant_dt_s: plant_dt,
            force_noise_n_rms: noise,
            robustness,
            start_mm: start,
            surface_mm: xe,
            surface_stiffness_n_per_mm: ke,
            surface_damping_n_s_per_mm: de,
            surface_tilt_deg: tilt,
            friction_coefficient: mu,
            viscous_n_s_per_mm: visc,
            stick_speed_mm_s: stick,
            stick_stiffness_n_per_mm: kt,
            variants,
            firmware,
            task,
            impact,
            faults,
        })
    }

    /// A built-in scenario by name, or a file by path.
    ///
    /// # Errors
    /// [`SimError::UnknownScenario`], [`SimError::Io`] or the parse/validation errors.
    pub fn load(name_or_path: &str) -> Result<Self, SimError> {
        if let Some((n, text)) = BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
            return Self::parse(text, &format!("scenarios/{n}.toml"), n);
        }
        let path = Path::new(name_or_path);
        if path.exists() {
            let text = std::fs::read_to_string(path).map_err(|source| SimError::Io {
                path: path.to_path_buf(),
                source,
            })?;
            let name = path.file_stem().map_or_else(
                || "scenario".to_owned(),
                |s| s.to_string_lossy().into_owned(),
            );
            return Self::parse(&text, &path.display().to_string(), &name);
        }
        Err(SimError::UnknownScenario {
            name: name_or_path.to_owned(),
            available: BUILTIN
                .iter()
                .map(|(n, _)| *n)
                .collect::<Vec<_>>()
                .join(", "),
        })
    }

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

fn impact_reason(e: &mrac::ConfigError) -> &'static str {
    use mrac::{ConfigError as E, Param as P};
    match e {
        E::UnstableModel { .. } => "impact model has a pole on or outside the unit circle",
        E::NonFinite { .. } => "all values must be finite",
        E::NotPositive { .. } => "window_s must be > 0",
        E::OutOfRange {
            param: P::ImpactFade,
            ..
        } => "fade_s must be in [0, window_s]",
        E::OutOfRange { .. } => "gain must be in [0, 2]",
        _ => "rejected by mrac::ImpactConfig",
    }
}
