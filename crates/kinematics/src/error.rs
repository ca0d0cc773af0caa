//! Error types. Small `Copy` enums, no allocation; every message names the value and its unit.

use core::fmt;

/// A robot description (or solver configuration) that is not physical.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DescriptionError {
    /// A parameter is NaN or infinite.
    NonFinite {
        /// Name of the parameter, e.g. `"dh.a2_mm"`.
        field: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A parameter that must be strictly positive is zero or negative.
    NotPositive {
        /// Name of the parameter.
        field: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A parameter lies outside its physically meaningful interval.
    OutOfRange {
        /// Name of the parameter.
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// Smallest allowed value (same unit as `value`).
        min: f64,
        /// Largest allowed value (same unit as `value`).
        max: f64,
    },
    /// A joint range with `min_rad > max_rad`.
    EmptyJointRange {
        /// Joint number, 1…5.
        joint: u8,
        /// Lower limit, rad.
        min_rad: f64,
        /// Upper limit, rad.
        max_rad: f64,
    },
}

impl fmt::Display for DescriptionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NonFinite { field, value } => {
                write!(f, "robot parameter `{field}` must be finite, got {value}")
            }
            Self::NotPositive { field, value } => {
                write!(f, "robot parameter `{field}` must be > 0, got {value}")
            }
            Self::OutOfRange {
                field,
                value,
                min,
                max,
            } => write!(
                f,
                "robot parameter `{field}` = {value} is outside its allowed range [{min}, {max}]"
            ),
            Self::EmptyJointRange {
                joint,
                min_rad,
                max_rad,
            } => write!(
                f,
                "joint {joint} range is empty: min {min_rad} rad > max {max_rad} rad"
            ),
        }
    }
}

impl core::error::Error for DescriptionError {}

/// Why a kinematic computation (transform, FK, IK, Jacobian, velocity step) was refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum KinematicsError {
    /// An input element is NaN or infinite.
    NonFinite {
        /// Name of the input, e.g. `"q_rad"` or `"du"`.
        input: &'static str,
        /// Index of the first offending element.
        index: u8,
        /// The offending value.
        value: f64,
    },
    /// A motor angle asks for a screw length the linkage cannot reach (the `acos` argument of
    /// (2.9)/(2.14) would leave [−1, 1]).
    ScrewOutOfReach {
        /// Joint whose screw linkage is concerned (2 or 3).
        joint: u8,
        /// Screw length that the motor angle implies, mm.
        length_mm: f64,
        /// Shortest length the triangle allows, mm.
        min_mm: f64,
        /// Longest length the triangle allows, mm.
        max_mm: f64,
    },
    /// A joint angle puts a screw linkage at or beyond its dead point (linkage angle ψ outside
    /// (0°, 180°)), where joint → motor is no longer invertible.
    LinkageDeadPoint {
        /// Joint whose screw linkage is concerned (2 or 3).
        joint: u8,
        /// The linkage angle ψ that the joint angles imply, degrees.
        psi_deg: f64,
    },
    /// A joint angle lies outside the description's joint range.
    JointLimit {
        /// Joint number, 1…5.
        joint: u8,
        /// The joint angle, rad.
        value_rad: f64,
        /// Lower limit, rad.
        min_rad: f64,
        /// Upper limit, rad.
        max_rad: f64,
    },
    /// The wrist centre is farther than `a2 + a3` or nearer than `|a2 − a3|` from the shoulder.
    OutOfWorkspace {
        /// Distance from the shoulder (joint 2 axis) to the wrist centre, mm.
        wrist_distance_mm: f64,
        /// Smallest reachable distance `|a2 − a3|`, mm.
        min_mm: f64,
        /// Largest reachable distance `a2 + a3`, mm.
        max_mm: f64,
    },
    /// The approach vector is not in the arm's vertical plane: a 5-DOF arm cannot reach this
    /// orientation at this position.
    OrientationNotAchievable {
        /// Component of the approach vector normal to the arm plane (dimensionless, 0 = reachable).
        out_of_plane: f64,
        /// Tolerance that was applied.
        tolerance: f64,
    },
    /// Flange and wrist centre both lie on the base axis (tool point on the base axis with a
    /// vertical approach): joint 1 is undetermined.
    OnBaseAxis {
        /// Horizontal distance of the flange point from the base axis, mm.
        radius_mm: f64,
    },
    /// An IK target rotation is not orthonormal.
    NotARotation {
        /// Largest element of `|RᵀR − I|`.
        deviation: f64,
    },
    /// An LU pivot `u_kk` vanished (or overflowed): the matrix is singular.
    ZeroPivot {
        /// Pivot index, 0…4.
        index: u8,
        /// The pivot value.
        value: f64,
    },
    /// A 1-DOF displacement beyond the forearm's reach (`|X| > a3`, the `asin` of (4.1)).
    OutOfStroke {
        /// Requested displacement, mm.
        x_mm: f64,
        /// Largest `|X|`, mm.
        max_abs_mm: f64,
    },
    /// The pose is reachable but no IK branch respects the joint ranges.
    NoSolutionWithinLimits,
    /// A computation overflowed although its inputs were finite (absurdly large inputs).
    NumericalFailure,
}

impl fmt::Display for KinematicsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NonFinite {
                input,
                index,
                value,
            } => {
                write!(f, "input `{input}[{index}]` must be finite, got {value}")
            }
            Self::ScrewOutOfReach {
                joint,
                length_mm,
                min_mm,
                max_mm,
            } => write!(
                f,
                "joint {joint} screw length {length_mm:.4} mm is outside the linkage's reach \
                 [{min_mm:.4}, {max_mm:.4}] mm"
            ),
            Self::LinkageDeadPoint { joint, psi_deg } => write!(
                f,
                "joint {joint} linkage angle psi = {psi_deg:.4} deg is outside (0, 180) deg \
                 (linkage dead point)"
            ),
            Self::JointLimit {
                joint,
                value_rad,
                min_rad,
                max_rad,
            } => write!(
                f,
                "joint {joint} angle {value_rad:.6} rad is outside its range [{min_rad:.6}, \
                 {max_rad:.6}] rad"
            ),
            Self::OutOfWorkspace {
                wrist_distance_mm,
                min_mm,
                max_mm,
            } => write!(
                f,
                "pose out of workspace: wrist centre {wrist_distance_mm:.3} mm from the shoulder, \
                 reachable [{min_mm:.3}, {max_mm:.3}] mm"
            ),
            Self::OrientationNotAchievable {
                out_of_plane,
                tolerance,
            } => write!(
                f,
                "orientation not achievable by the 5-DOF arm: approach vector leaves the arm \
                 plane by {out_of_plane:.3e} (tolerance {tolerance:.1e})"
            ),
            Self::OnBaseAxis { radius_mm } => write!(
                f,
                "tool point on the base axis with vertical approach ({radius_mm:.3e} mm from the \
                 axis): joint 1 is undetermined"
            ),
            Self::NotARotation { deviation } => write!(
                f,
                "IK target rotation is not orthonormal: max |R^T R - I| = {deviation:.3e}"
            ),
            Self::ZeroPivot { index, value } => {
                write!(
                    f,
                    "LU pivot u[{index}][{index}] = {value:e}: matrix is singular"
                )
            }
            Self::OutOfStroke { x_mm, max_abs_mm } => write!(
                f,
                "1-DOF displacement {x_mm:.3} mm is beyond the forearm's reach +/-{max_abs_mm:.3} mm"
            ),
            Self::NoSolutionWithinLimits => {
                write!(
                    f,
                    "pose reachable, but no IK branch lies within the joint ranges"
                )
            }
            Self::NumericalFailure => {
                write!(
                    f,
                    "numerical overflow on finite inputs (inputs far outside any range)"
                )
            }
        }
    }
}

impl core::error::Error for KinematicsError {}

/// Returns `NonFinite` for the first non-finite element of `v`.
#[inline]
pub(crate) fn check_finite(input: &'static str, v: &[f64]) -> Result<(), KinematicsError> {
    match crate::math::first_non_finite(v) {
        None => Ok(()),
        Some(i) => Err(KinematicsError::NonFinite {
            input,
            index: i as u8,
            value: v[i],
        }),
    }
}
