//! Joint and Cartesian point-to-point moves: every motor runs an LM628 position-mode trapezoid
//! to the motor angles of the target joints (joint → motor (2.58)–(2.62); a Cartesian target is
//! resolved by the IK (2.33)–(2.56) when the command is given). The cruise speeds are scaled by
//! distance so that all motors arrive together.

use hal_isreg::units::{SamplePeriod, counts_to_deg, deg_to_counts, velocity_word_from_deg_s};
use kinematics::Irb6;

use crate::config::{MOTORS, ServoConfig};
use crate::fault::FaultKind;
use crate::modes::{ModeInputs, ModeOutput, Setpoint};
use crate::supervisor::state::Fault;

/// A running point-to-point move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Ptp {
    /// LM628 target positions, counts.
    pub(crate) target_counts: [i32; MOTORS],
}

/// The LM628 loads of a move: targets and cruise speeds per motor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PtpPlan {
    /// Target motor angles, motor degrees.
    pub(crate) target_deg: [f64; MOTORS],
    /// Target positions, counts.
    pub(crate) target_counts: [i32; MOTORS],
    /// Cruise velocity words (16.16 counts/sample).
    pub(crate) velocity_word: [u32; MOTORS],
}

/// Plans a move from the motor positions `counts` to the joints `q_rad` at `speed_fraction` of
/// the configured speeds.
pub(crate) fn plan(
    robot: &Irb6,
    servo: &ServoConfig,
    sample_period: SamplePeriod,
    counts: &[i32; MOTORS],
    q_rad: [f64; 5],
    speed_fraction: f64,
) -> Result<PtpPlan, Fault> {
    let Ok(m) = robot.joint_rad_to_motor_deg(&q_rad) else {
        return Err(Fault::new(FaultKind::Kinematics, 0.0));
    };
    let mut target = [0i32; MOTORS];
    for i in 0..MOTORS {
        match deg_to_counts(m[i]) {
            Ok(c) => target[i] = c,
            Err(_) => return Err(Fault::new(FaultKind::Kinematics, m[i])),
        }
    }
    // scale the cruise speeds by distance so that all motors arrive together
    let mut dur_max = 0.0f64;
    for i in 0..MOTORS {
        let dist = counts_to_deg(target[i].wrapping_sub(counts[i])).abs();
        dur_max = dur_max.max(dist / (servo.ptp_speed_deg_s[i] * speed_fraction));
    }
    let mut words = [0u32; MOTORS];
    for i in 0..MOTORS {
        let dist = counts_to_deg(target[i].wrapping_sub(counts[i])).abs();
        let v = if dur_max > 0.0 { dist / dur_max } else { 0.0 };
        let v = v.max(1e-3);
        words[i] = velocity_word_from_deg_s(v, sample_period)
            .unwrap_or(1)
            .max(1);
    }
    Ok(PtpPlan {
        target_deg: m,
        target_counts: target,
        velocity_word: words,
    })
}

impl Ptp {
    /// Arrived when every motor is within the done tolerance of its target.
    pub(crate) fn step(&self, inp: &ModeInputs<'_>) -> ModeOutput<'static> {
        let tol = i64::from(inp.cfg.servo.ptp_done_tolerance_counts);
        let done = self
            .target_counts
            .iter()
            .zip(inp.measured.motor_counts.iter())
            .all(|(&a, &b)| (i64::from(a) - i64::from(b)).abs() <= tol);
        ModeOutput::setpoint(if done {
            Setpoint::PtpArrived
        } else {
            Setpoint::Hold
        })
    }
}
