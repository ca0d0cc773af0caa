//! Cartesian path (line, circle) by velocity control: the path point one period ahead is the
//! control trajectory `XC`; the output stage turns it into `du` and the velocity resolution
//! (2.69). The path is done once its profile ended and the tool point is within
//! [`PATH_DONE_MM`] of the end point, or [`PATH_SETTLE_S`] later at the latest.

use crate::modes::{ModeInputs, ModeOutput, ModeTrace, Setpoint};
use crate::path::{Path, PathRun};

/// A path counts as finished this long after its profile ended at the latest, s.
pub(crate) const PATH_SETTLE_S: f64 = 1.0;
/// … or earlier, once the tool point is this close to the end point, mm.
pub(crate) const PATH_DONE_MM: f64 = 0.05;

/// A running Cartesian path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CartesianPath {
    /// The path from its start point.
    run: PathRun,
    /// Its end point, mm.
    end_mm: [f64; 3],
}

impl CartesianPath {
    /// `path` from the tool point `x_mm`, with the path acceleration `accel_mm_s2`.
    pub(crate) fn new(path: Path, x_mm: [f64; 3], accel_mm_s2: f64) -> Self {
        Self {
            run: PathRun::new(path, x_mm, accel_mm_s2),
            end_mm: path.end_point_mm(x_mm),
        }
    }

    /// `XC` = the path point at the end of this cycle's command interval.
    pub(crate) fn step(&self, inp: &ModeInputs<'_>) -> ModeOutput<'static> {
        let t = inp.t_s;
        let xc = self.run.point_at(t + inp.dt_s);
        let err = dist(inp.measured.x_mm, self.end_mm);
        let dur = self.run.duration_s();
        let done = t >= dur && (err < PATH_DONE_MM || t >= dur + PATH_SETTLE_S);
        ModeOutput {
            trace: ModeTrace::PathPoint(xc),
            flags: 0,
            result: Ok(if done {
                Setpoint::PathFinished
            } else {
                Setpoint::Cartesian(xc)
            }),
        }
    }
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    libm::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
}
