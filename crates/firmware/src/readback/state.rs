//! The read-back pose ([`Measured`]), rotations and the read-back checks as pure functions.
use hal_isreg::lm628::status;
use hal_isreg::units::counts_to_deg;
use kinematics::Irb6;

use crate::config::{MOTORS, SupervisorLimits};
use crate::fault::FaultKind;
use crate::supervisor::state::Fault;

/// A rotation matrix, row-major.
pub(crate) type Rot = [[f64; 3]; 3];
/// The identity rotation.
pub(crate) const IDENTITY: Rot = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// The robot as last read back.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Measured {
    /// The LM628 real positions (RDRP), counts.
    pub(crate) motor_counts: [i32; MOTORS],
    /// Motor angles `M`, motor degrees.
    pub(crate) motor_deg: [f64; MOTORS],
    /// Joint angles `q`, rad.
    pub(crate) q_rad: [f64; 5],
    /// Tool point `X`, mm, base axes.
    pub(crate) x_mm: [f64; 3],
    /// Flange orientation, base axes.
    pub(crate) rotation: Rot,
}

impl Measured {
    /// Everything zero, orientation the identity.
    pub(crate) const fn new() -> Self {
        Self {
            motor_counts: [0; MOTORS],
            motor_deg: [0.0; MOTORS],
            q_rad: [0.0; 5],
            x_mm: [0.0; 3],
            rotation: IDENTITY,
        }
    }

    /// Motor counts → motor degrees → joints (2.5)–(2.19) → FK (2.28). On an error the motor
    /// degrees are updated, the joints and pose kept.
    pub(crate) fn update(&mut self, robot: &Irb6) -> Result<(), kinematics::KinematicsError> {
        for m in 0..MOTORS {
            self.motor_deg[m] = counts_to_deg(self.motor_counts[m]);
        }
        let q = robot.motor_deg_to_joint_rad(&self.motor_deg)?;
        let fr = robot.fk_frame(&q)?;
        self.q_rad = q;
        for k in 0..3 {
            self.x_mm[k] = fr.position_mm[k];
            for j in 0..3 {
                self.rotation[k][j] = fr.rotation[(k, j)];
            }
        }
        Ok(())
    }

    /// Roll–pitch–yaw (2.30) of the orientation, rad.
    pub(crate) fn rpy_rad(&self) -> [f64; 3] {
        let mut m = kinematics::nalgebra::Matrix3::zeros();
        for k in 0..3 {
            for j in 0..3 {
                m[(k, j)] = self.rotation[k][j];
            }
        }
        kinematics::rotation_to_rpy(&m)
    }
}

/// The first motor whose resolver loss-of-track line is active in `lines`.
pub(crate) fn loss_of_track(l: &SupervisorLimits, lines: u32) -> Option<usize> {
    (0..MOTORS).find(|&m| {
        let bit = lines >> (l.loss_of_track_bits[m] & 31) & 1 == 1;
        bit == l.loss_of_track_active_high
    })
}

/// First joint (1…5) outside its range, as f64 for the fault log.
pub(crate) fn first_violation(robot: &Irb6, q: &[f64; 5]) -> f64 {
    let l = robot.limits();
    (0..5)
        .find(|&i| !(q[i] >= l.min_rad[i] && q[i] <= l.max_rad[i]))
        .map_or(0.0, |i| (i + 1) as f64)
}

/// The workspace check of the tool point `x_mm` (the first axis outside the box).
pub(crate) fn workspace(l: &SupervisorLimits, x_mm: &[f64; 3]) -> Result<(), Fault> {
    for k in 0..3 {
        if !(x_mm[k] >= l.workspace_min_mm[k] && x_mm[k] <= l.workspace_max_mm[k]) {
            return Err(Fault::new(FaultKind::Workspace, x_mm[k]));
        }
    }
    Ok(())
}

/// The faults a status byte `s` of motor `m` (0…4) flags by itself: excessive position error,
/// command error.
pub(super) fn status_faults(s: u8, m: usize) -> [Option<Fault>; 2] {
    let motor = || (m + 1) as f64;
    [
        (s & status::POSITION_ERROR != 0).then(|| Fault::new(FaultKind::PositionError, motor())),
        (s & status::COMMAND_ERROR != 0).then(|| Fault::new(FaultKind::CommandError, motor())),
    ]
}
