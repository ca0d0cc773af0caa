//! The scenario TOML as written (serde, `deny_unknown_fields`, spans for error locations);
//! validated into a [`super::Scenario`] by `parse`.

use serde::Deserialize;
use toml::Spanned;

use super::exact::Exact;
use super::{ForceFilter, ForceLaw, Joint, Kind, Plot};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScenario {
    pub(super) title: Spanned<String>,
    pub(super) kind: Kind,
    pub(super) duration_s: Spanned<f64>,
    #[serde(default)]
    pub(super) seed: Option<u64>,
    #[serde(default)]
    pub(super) plots: Option<Vec<Plot>>,
    pub(super) controller: RawController,
    pub(super) approach: RawApproach,
    pub(super) surface: RawSurface,
    #[serde(default)]
    pub(super) joint: Option<RawJoint>,
    #[serde(default)]
    pub(super) firmware: Option<RawFirmware>,
    #[serde(default)]
    pub(super) task: Option<RawTask>,
    #[serde(default)]
    pub(super) impact: Option<Spanned<RawImpact>>,
    #[serde(default)]
    pub(super) variant: Vec<RawVariant>,
    #[serde(default)]
    pub(super) faults: Vec<super::faults::RawFault>,
}

/// `[impact]`: impact compensation (beyond the thesis; `sim::studies::impact`, `mrac::impact`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawImpact {
    pub(super) b: Exact<3>,
    pub(super) a: Exact<2>,
    pub(super) window_s: f64,
    #[serde(default)]
    pub(super) fade_s: f64,
    #[serde(default = "one")]
    pub(super) gain: f64,
}

fn one() -> f64 {
    1.0
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTask {
    pub(super) reference_n: Spanned<Exact<3>>,
    #[serde(default)]
    pub(super) line_mm: Option<Spanned<Exact<3>>>,
    #[serde(default)]
    pub(super) circle_center_offset_mm: Option<Spanned<Exact<2>>>,
    #[serde(default)]
    pub(super) circle_sweep_deg: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) path_speed_mm_s: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) path_delay_s: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) gains: Option<Spanned<Exact<8>>>,
    #[serde(default)]
    pub(super) lateral_impedance: Option<Spanned<Exact<3>>>,
    #[serde(default)]
    pub(super) pid: Option<Spanned<Exact<5>>>,
    #[serde(default)]
    pub(super) pid_contact_threshold_n: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawFirmware {
    pub(super) plant_dt_s: Spanned<f64>,
    pub(super) lm628_kp: Spanned<f64>,
    pub(super) lm628_kd: Spanned<f64>,
    #[serde(default)]
    pub(super) filter: Option<ForceFilter>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawController {
    pub(super) impedance: Spanned<Exact<3>>,
    pub(super) zeta: Spanned<f64>,
    pub(super) omega_rad_s: Spanned<f64>,
    pub(super) reference_force_n: Spanned<f64>,
    pub(super) dt_s: Spanned<f64>,
    #[serde(default)]
    pub(super) force_steps: Vec<Spanned<Exact<2>>>,
    #[serde(default)]
    pub(super) force_noise_n_rms: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) leakage_per_s: Option<Spanned<Exact<3>>>,
    #[serde(default)]
    pub(super) integrator_limits: Option<Spanned<Exact<3>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawApproach {
    pub(super) start_mm: Spanned<f64>,
    pub(super) speed_mm_s: Spanned<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSurface {
    pub(super) position_mm: Spanned<f64>,
    pub(super) stiffness_n_per_mm: Spanned<f64>,
    #[serde(default)]
    pub(super) damping_n_s_per_mm: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) tilt_deg: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) friction_coefficient: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) viscous_n_s_per_mm: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) stick_speed_mm_s: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) stick_stiffness_n_per_mm: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawJoint {
    pub(super) model: Joint,
    pub(super) plant_dt_s: Spanned<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawVariant {
    pub(super) label: String,
    #[serde(default)]
    pub(super) joint: Option<Spanned<Joint>>,
    #[serde(default)]
    pub(super) speed_mm_s: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) impedance: Option<Spanned<Exact<3>>>,
    #[serde(default)]
    pub(super) zeta: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) omega_rad_s: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) law: Option<Spanned<ForceLaw>>,
}
