//! Commands to the firmware: motions and force-control tasks. Validated when given, applied at
//! the next cycle boundary.

use kinematics::Pose;
use mrac::{AxisConfig, ImpedanceParams, PidGains};

use crate::error::CommandError;
use crate::path::Path;

/// A motion or force-control task, given with [`crate::Firmware::command`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(clippy::large_enum_variant)] // plain data, passed by value once per command
pub enum Command {
    /// Joint point-to-point: every motor runs an LM628 position-mode trapezoid to the motor
    /// angles of `q_rad`; the cruise speeds are scaled by distance so that all motors arrive
    /// together.
    JointPtp {
        /// Target joint angles, rad (within the joint ranges).
        q_rad: [f64; 5],
        /// Fraction (0, 1] of the configured point-to-point motor speeds.
        speed_fraction: f64,
    },
    /// Cartesian point-to-point: the IK branch nearest to the current joints, then as
    /// [`Command::JointPtp`].
    CartesianPtp {
        /// Target pose (position mm, RPY rad).
        pose: Pose,
        /// Fraction (0, 1] of the configured point-to-point motor speeds.
        speed_fraction: f64,
    },
    /// Cartesian path (line, circle) by velocity control through the pseudo-inverse (LM628
    /// velocity mode), orientation held at the start orientation.
    Path(Path),
    /// §5.1: 1-DOF force control along z through joint 3 (LM628 position mode).
    ForceZ1Dof(Force1Dof),
    /// §5.2: three adaptive impedance axes, optionally moving along a path after contact.
    Force3Axis(Force3Axis),
    /// The PID external force control baseline (Fig. 5.10) along z.
    PidForce(PidForce),
    /// External setpoints: the control point `XC` of each next cycle comes from outside
    /// ([`crate::Firmware::set_external_setpoint`]); sensing, kinematics, the output stage
    /// and the whole supervisor run as in the force modes.
    External(External),
}

/// Parameters of the §5.1 1-DOF force control (thesis convention: `X` downwards from the
/// `q3 = 0` height, force positive = pressing).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Force1Dof {
    /// The axis controller (impedance, MRAC gains, reference model, contact detector, `fR` =
    /// `reference_force_n` as the pressing force, N). Its `force_filter` is ignored: the
    /// firmware filters the force itself (configured Butterworth). Its `impact` setting
    /// (`mrac::ImpactCompensation`, off in every preset) subtracts a predicted impact transient
    /// from the filtered force after contact (beyond the thesis).
    pub axis: AxisConfig,
    /// Approach speed along `X` (downwards) before contact, mm/s (thesis: 20, Fig. 5.4: 40).
    pub approach_speed_mm_s: f64,
}

impl Force1Dof {
    /// §5.1: [`AxisConfig::thesis_sec5_1`] (impedance 1, 6.32, 10; §4 gains; ζ = 1, ω = 20),
    /// `fR = 10 N`, approach at 20 mm/s.
    #[must_use]
    pub fn thesis_5_1() -> Self {
        Self {
            axis: AxisConfig::thesis_sec5_1(),
            approach_speed_mm_s: 20.0,
        }
    }
}

/// Parameters of the §5.2 3-axis force control.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Force3Axis {
    /// The x, y, z axis controllers (their `reference_force_n` and `force_filter` are ignored:
    /// see `reference_n` and the firmware's Butterworth). Contact is decided by the z axis's
    /// detector for all three ("CommonZ").
    pub axes: [AxisConfig; 3],
    /// Reference force `fR` in base axes (force the tool exerts on the environment), N; e.g.
    /// `(0, 0, −40)` presses 40 N down, Fig. 5.6 holds `(10, 10, −40)`.
    pub reference_n: [f64; 3],
    /// Approach velocity before contact, mm/s, base axes (thesis: `(0, 0, −20)`).
    pub approach_velocity_mm_s: [f64; 3],
    /// A path for x, y once in contact (slide along y, circle); `None` = hold and regulate all
    /// three forces. Along a path the lateral axes run the impedance (3.1) around the moving
    /// path point: `XC = path + XP` (§3: `XC = XR + XP`), the z axis stays adaptive.
    pub path: Option<Path>,
    /// Time in contact before the path starts, s.
    pub path_delay_s: f64,
    /// Impedance of the lateral axes along a path.
    pub lateral_impedance: ImpedanceParams,
}

impl Force3Axis {
    /// §5.2: [`AxisConfig::thesis_sec5_2`] on all axes, approach at 20 mm/s downwards, the
    /// given reference, no path, thesis impedance.
    #[must_use]
    pub fn thesis_5_2(reference_n: [f64; 3]) -> Self {
        Self {
            axes: [AxisConfig::thesis_sec5_2(); 3],
            reference_n,
            approach_velocity_mm_s: [0.0, 0.0, -20.0],
            path: None,
            path_delay_s: 1.0,
            lateral_impedance: ImpedanceParams::THESIS,
        }
    }
}

/// Parameters of the PID external force control baseline (z only, x and y held).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidForce {
    /// PID gains (mm per N); the correction `XP` is added to the desired `z`.
    pub gains: PidGains,
    /// Reference force along base z, N (e.g. −40 = press 40 N down).
    pub reference_z_n: f64,
    /// Approach velocity along z before contact, mm/s (negative = down).
    pub approach_velocity_mm_s: f64,
    /// `|F_z|` above which the approach ramp stops, N.
    pub contact_threshold_n: f64,
}

/// Which output an external setpoint drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExternalAxes {
    /// §5.1: `xc_mm[2]` is the 1-DOF axis `X` (thesis convention, downwards from the
    /// `q3 = 0` height), through (4.1)–(4.2) to joint 3's motor (LM628 position mode); x, y
    /// are ignored.
    OneDofZ,
    /// `XC` in base axes, by velocity control (2.69) with the orientation held.
    Cartesian,
}

/// Parameters of the external-setpoint mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct External {
    /// The output the setpoints drive.
    pub axes: ExternalAxes,
    /// Largest accepted change of `XC` per axis from one cycle to the next, mm (> 0): a
    /// larger step is a [`crate::FaultKind::SpeedLimit`] fault.
    pub max_step_mm: f64,
}

/// Per-axis selector for online changes.
pub use mrac::Axis;

pub(crate) fn finite(field: &'static str, v: f64) -> Result<f64, CommandError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(CommandError::NonFinite { field })
    }
}

pub(crate) fn fraction(v: f64) -> Result<f64, CommandError> {
    if v.is_finite() && v > 0.0 && v <= 1.0 {
        Ok(v)
    } else {
        Err(CommandError::OutOfRange {
            field: "speed_fraction",
            value: v,
            min: 0.0,
            max: 1.0,
        })
    }
}
