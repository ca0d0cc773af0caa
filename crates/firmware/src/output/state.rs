//! The output stage's state and its pure steps (history of `XC`, the report, words and checks).

use crate::config::MOTORS;
use crate::readback::state::{IDENTITY, Rot};

pub(super) const DEG_PER_RAD: f64 = 180.0 / core::f64::consts::PI;

/// What the output stage commanded before the last step: the reference of the next `du`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct OutputHistory {
    /// The orientation held during the motion (at its start).
    pub(crate) hold_rotation: Rot,
    /// The last `XC` sent, mm.
    pub(crate) xc_prev_mm: [f64; 3],
    /// The `XC` of two cycles back: the target for the time the read-back `X` was taken, mm.
    pub(crate) xc_prev2_mm: [f64; 3],
}

impl OutputHistory {
    /// Nothing sent yet.
    pub(crate) const fn new() -> Self {
        Self {
            hold_rotation: IDENTITY,
            xc_prev_mm: [0.0; 3],
            xc_prev2_mm: [0.0; 3],
        }
    }

    /// A motion starts at the tool point `x_mm` with orientation `rotation`.
    pub(crate) fn restart(&mut self, x_mm: [f64; 3], rotation: Rot) {
        self.hold_rotation = rotation;
        self.xc_prev_mm = x_mm;
        self.xc_prev2_mm = x_mm;
    }
}

/// What the output stage sent this cycle (for the record).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct OutputReport {
    /// Normalised manipulability μ, when a velocity resolution ran.
    pub(crate) manipulability: Option<f64>,
    /// The velocity resolution used the damped fallback.
    pub(crate) damped: bool,
    /// Velocity words sent (0 for a channel not sent).
    pub(crate) velocity_word: [u32; MOTORS],
    /// The motor rates of those words, motor deg/s.
    pub(crate) motor_rate_cmd_deg_s: [f64; MOTORS],
    /// The position targets of a §5.1 output, motor degrees.
    pub(crate) motor_target_deg: Option<[f64; MOTORS]>,
}

/// Velocity words (magnitude, forward) and motor rates of one velocity output.
pub(super) type Words = ([(u32, bool); MOTORS], [f64; MOTORS]);

/// Orientation error as a rotation vector (small-angle form): `½ Σ rᵢ × rᵢ,d` over the
/// columns of the current `r` and the held `rd` rotation, rad, base axes.
pub(crate) fn orientation_error(rd: &Rot, r: &Rot) -> [f64; 3] {
    let mut w = [0.0; 3];
    for c in 0..3 {
        let a = [r[0][c], r[1][c], r[2][c]];
        let b = [rd[0][c], rd[1][c], rd[2][c]];
        w[0] += a[1] * b[2] - a[2] * b[1];
        w[1] += a[2] * b[0] - a[0] * b[2];
        w[2] += a[0] * b[1] - a[1] * b[0];
    }
    [0.5 * w[0], 0.5 * w[1], 0.5 * w[2]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sense::tests::rot_y;

    #[test]
    fn orientation_error_is_the_rotation_vector_for_small_angles() {
        let a = 1e-3;
        let w = orientation_error(&rot_y(a), &IDENTITY);
        assert!(
            (w[1] - a).abs() < 1e-9 && w[0].abs() < 1e-12 && w[2].abs() < 1e-12,
            "{w:?}"
        );
        assert_eq!(orientation_error(&IDENTITY, &IDENTITY), [0.0; 3]);
    }
}
