//! Cycle stage 6 (ARCHITECTURE.md), the read-back: RDRP → motor angles → joint angles
//! ((2.5)–(2.19)) → forward kinematics (2.28) for the next cycle; the LM628 status bytes
//! (position error, command error, motor off), the resolver modules' loss-of-track lines (DIO),
//! joint limits and workspace.
//!
//! Each check returns its fault as a value; [`Firmware::read_back`] hands it to the supervisor
//! before the next bus access (a stop must reach the chips before the next read, and a motor
//! turned off by the reaction is not *unexpectedly* off).

use hal_isreg::IoBus;
use hal_isreg::lm628::status;
use hal_isreg::units::counts_to_deg;
use kinematics::Irb6;

use crate::clock::CycleClock;
use crate::config::{MOTORS, SupervisorLimits};
use crate::cycle::CycleValues;
use crate::fault::FaultKind;
use crate::firmware::Firmware;
use crate::supervisor::Fault;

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
fn status_faults(s: u8, m: usize) -> [Option<Fault>; 2] {
    let motor = || (m + 1) as f64;
    [
        (s & status::POSITION_ERROR != 0).then(|| Fault::new(FaultKind::PositionError, motor())),
        (s & status::COMMAND_ERROR != 0).then(|| Fault::new(FaultKind::CommandError, motor())),
    ]
}

impl<K: CycleClock> Firmware<K> {
    /// Stage 6: RDRP → motor → joint → FK; status bytes; loss of track; joint limits and
    /// workspace. Every fault goes to the supervisor before the next bus access.
    pub(crate) fn read_back<B: IoBus + ?Sized>(&mut self, bus: &mut B, cv: &mut CycleValues) {
        for m in 0..MOTORS {
            let r = self.io.drivers[m].read_real_position(bus);
            match r {
                Ok(c) => self.pose.motor_counts[m] = c,
                Err(_) => {
                    let f = self.io.bus_timeout(m);
                    self.supervise(bus, cv, f);
                }
            }
        }
        if self.pose.update(&self.robot).is_err() {
            self.supervise(bus, cv, Fault::new(FaultKind::Kinematics, 0.0));
        }
        for m in 0..MOTORS {
            let s = self.io.drivers[m].read_status(bus);
            cv.lm628_status[m] = u32::from(s);
            for f in status_faults(s, m).into_iter().flatten() {
                self.supervise(bus, cv, f);
            }
            // after the reactions above: a motor their stop turned off is expected to be off
            if let Some(f) = self.unexpected_motor_off(s, m) {
                self.supervise(bus, cv, f);
            }
        }
        if let Some(dio) = self.io.dio {
            // a line reads input OR latch: the firmware's own outputs (the servo-power
            // enable) are masked out of the recorded inputs
            let lines = dio.read_inputs(bus) & !self.io.dio_latch;
            cv.dio_inputs = lines;
            if let Some(m) = loss_of_track(&self.cfg.limits, lines) {
                let f = Fault::new(FaultKind::LossOfTrack, (m + 1) as f64);
                self.supervise(bus, cv, f);
            }
        }
        if !self.robot.within_limits(&self.pose.q_rad) {
            let j = first_violation(&self.robot, &self.pose.q_rad);
            self.supervise(bus, cv, Fault::new(FaultKind::JointLimit, j));
        }
        if let Err(f) = workspace(&self.cfg.limits, &self.pose.x_mm) {
            self.supervise(bus, cv, f);
        }
    }

    /// LM628 status bit 7 (motor off) of motor `m` while the firmware had not turned it off;
    /// judged from the cycle after the STT that turned it on (it takes effect at the chip's
    /// next sample). A missing board (0xFF) is not judged here.
    fn unexpected_motor_off(&self, s: u8, m: usize) -> Option<Fault> {
        let settled = self.program.cycle > self.io.motor_on_cycle;
        (s & status::MOTOR_OFF != 0 && !self.io.motors_off && settled && s != 0xFF)
            .then(|| Fault::new(FaultKind::UnexpectedMotorOff, (m + 1) as f64))
    }
}
