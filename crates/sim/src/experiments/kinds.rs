//! The one dispatch over [`Kind`]: the experiment of each scenario kind.

use super::experiment::Experiment;
use super::{chapter4_model, firmware_1dof, firmware_3axis};
use crate::scenario::{Kind, Scenario};

/// The experiment of a scenario kind (the one dispatch over [`Kind`]).
#[must_use]
pub fn of(kind: Kind) -> &'static dyn Experiment {
    match kind {
        Kind::Chapter4 => &chapter4_model::Chapter4Model,
        Kind::Firmware1dof => &firmware_1dof::Firmware1Dof,
        Kind::Firmware3axis => &firmware_3axis::Firmware3Axis,
    }
}

/// The table of `sc` as (point, unit normal) in base coordinates, mm, for the start pose of
/// `robot` (the 3-D scene's table); `None` for an experiment without an arm.
#[must_use]
pub fn table_pose(sc: &Scenario, robot: &kinematics::Irb6) -> Option<([f64; 3], [f64; 3])> {
    let e = of(sc.kind);
    let h = robot.fk(&e.start_pose_rad()?).ok()?.position_mm;
    e.table(sc, h).map(|s| (s.point_mm, s.normal))
}
