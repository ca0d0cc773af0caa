#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]
//! # kinematics — the ASEA IRb 6 model
//!
//! The kinematic model of the ASEA IRb 6 (5 revolute DOF) from R. Kamnik's 1995 thesis, §2.3–2.4,
//! with the thesis's errata resolved (see `docs/errata/kinematics.md`). `no_std`, fixed-size
//! (nalgebra), no allocation, no panics on input: every failure is a small `Copy` error.
//!
//! Units: lengths in **mm**; joint angles `q` in **rad** (the thesis's joint angles, zero at
//! Fig. 2.9: upper arm vertical, forearm and tool horizontal forward; the DH zero corrections
//! (2.20)/(2.57) are applied inside); motor angles in **motor degrees** as in the thesis;
//! rates per second. Names carry the unit (`_mm`, `_rad`, `_deg`, `_deg_s`, `_rad_s`).
//!
//! Main items, all methods of the validated description [`Irb6`] ([`Irb6::DEFAULT`] or
//! [`Irb6::new`] from [`RobotParams`]):
//! - motor ↔ joint (2.5)–(2.19), (2.58)–(2.62): [`Irb6::motor_deg_to_joint_rad`],
//!   [`Irb6::joint_rad_to_motor_deg`], [`Irb6::motor_to_joint_deg`], [`Irb6::joint_to_motor_deg`];
//!   two linkage constant sets, [`LinkageConstants::recomputed`] (default, `M = 0 ⇔ q = 0`) and
//!   [`LinkageConstants::thesis_printed`];
//! - forward kinematics (2.28)–(2.30): [`Irb6::fk`] → [`Pose`], [`Irb6::fk_frame`] → [`Frame`],
//!   [`Irb6::fk_matrix`]; [`rpy_to_rotation`] / [`rotation_to_rpy`] (gimbal-lock convention
//!   documented there; the home pose has pitch −90°);
//! - inverse kinematics (2.33)–(2.57): [`Irb6::ik`] → all four [`Branch`]es in [`IkSolutions`],
//!   [`Irb6::ik_nearest`], [`Irb6::ik_branch`], [`Irb6::check_joint_limits`], with typed
//!   reachability errors;
//! - the 6×5 geometric Jacobian [`Irb6::jacobian`];
//! - velocity resolution [`Irb6::resolve_velocity`] / [`Irb6::resolve_joint_velocity`] (weighted (2.69) by the Doolittle LU
//!   [`Lu5`] (2.70)–(2.71), singularity measure, damped fallback) and motor rates
//!   [`Irb6::motor_rates_deg_s`] (2.72)–(2.76);
//! - the 1-DOF chain (4.1)–(4.4): [`one_dof`].
//!
//! ```
//! use kinematics::{Irb6, VelocityConfig};
//!
//! let robot = Irb6::DEFAULT;
//! let home = robot.fk(&[0.0; 5]).unwrap();
//! assert!((home.position_mm[0] - 765.0).abs() < 1e-9); // a3 + d5 forward
//! assert!((home.position_mm[2] - 1150.0).abs() < 1e-9); // d1 + a2 up
//!
//! // IK: all branches, then the one nearest to the current joint angles.
//! let q = [0.3, 0.1, 0.2, -0.4, 0.5];
//! let pose = robot.fk(&q).unwrap();
//! let sol = robot.ik_nearest(&pose, &q).unwrap();
//! assert!(sol.q_rad.iter().zip(q).all(|(a, b)| (a - b).abs() < 1e-9));
//!
//! // Velocity step: 10 mm/s along z, orientation held.
//! let step = robot.resolve_velocity(&q, &[0.0, 0.0, 10.0, 0.0, 0.0, 0.0],
//!                                   &VelocityConfig::DEFAULT).unwrap();
//! let m = robot.joint_rad_to_motor_deg(&q).unwrap();
//! assert!(step.manipulability > 0.0 && m.iter().all(|x| x.is_finite()));
//! ```

mod description;
mod error;
mod fk;
mod ik;
mod jacobian;
mod math;
pub mod one_dof;
mod transforms;
mod velocity;

pub use description::{
    DhLengths, GearRatios, Irb6, JointLimits, LinkageConstants, LinkagePrimaryDimensions,
    RobotParams, ScrewLinkage,
};
pub use error::{DescriptionError, KinematicsError};
pub use fk::{Frame, Pose, RPY_GIMBAL_LOCK_EPS, rotation_to_rpy, rpy_to_rotation};
pub use ik::{
    Branch, Elbow, IK_BASE_AXIS_TOLERANCE_MM, IK_ORIENTATION_TOLERANCE, IK_ROTATION_TOLERANCE,
    IkSolution, IkSolutions, Shoulder,
};
pub use velocity::{JointVelocity, Lu5, Solver, VelocityConfig, VelocityStep};

/// Re-export of the nalgebra version this crate's API uses.
pub use nalgebra;
