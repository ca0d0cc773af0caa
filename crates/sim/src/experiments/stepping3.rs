//! Your controller in the loop on the §5.2 scenarios (`firmware_3axis`: Figs. 5.5–5.10): the
//! stepping API of [`super::stepping`] ([`super::stepping::Stepping`]) on the three Cartesian
//! axes. The episode starts as `sim run` does (the rig's set-up move from home to the
//! tool-down start pose, the table under it), then the firmware runs `Command::External` with
//! `ExternalAxes::Cartesian`: the caller's `XC` (base axes, mm) is resolved by velocity control
//! (2.69) with the orientation held, and the firmware keeps sensing, the LU resolution, LM628
//! programming, the workspace, speed and joint limits and the whole supervisor.
//!
//! **Frame:** every vector is in the robot's base axes (x, y, z; z up), as the firmware's
//! state record holds them: positions in mm, the force the tool exerts on the table in N (so a
//! tool pressing down on the table reads `F_z < 0`; the thesis's `(0, 0, −40)` presses 40 N).

use firmware::{Command, ExternalAxes};

use super::firmware_3axis::{RIG, adaptive_command, row3, task};
use super::rig::{Rig, RigSpec, fw_err};
use super::stepping::{CycleView, StepAxes, Stepping, rate};
use super::trace::Row3;
use crate::error::SimError;
use crate::scenario::{Kind, Scenario, Variant};

/// One cycle of a 3-axis episode (base axes; force: the tool's force on the table).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation3 {
    /// Experiment time at the start of the cycle, s.
    pub t_s: f64,
    /// The firmware's Butterworth-filtered force, base axes, N.
    pub force_filtered_n: [f64; 3],
    /// The tared, unfiltered force (JR3 through the A/D), base axes, N.
    pub force_raw_n: [f64; 3],
    /// The scenario's reference force (its `[task] reference_n`), base axes, N.
    pub reference_force_n: [f64; 3],
    /// The last accepted `XC`, base axes, mm.
    pub xc_mm: [f64; 3],
    /// The tool point read back by the firmware, base axes, mm.
    pub tool_mm: [f64; 3],
    /// Its rate over the last cycle, mm/s (0 in the first cycle).
    pub tool_velocity_mm_s: [f64; 3],
    /// Whether the filtered pressing force `−F_z` is at or above the contact threshold of the
    /// variant's z axis (its detector's `contact_on_n`; no hysteresis).
    pub in_contact: bool,
    /// The DAC outputs of the five ISREG-2 channels after the cycle, V.
    pub dac_v: [f64; 5],
    /// The fault that stopped the robot in this cycle (the episode is over), with its value.
    pub fault: Option<(firmware::FaultKind, f64)>,
}

/// The three Cartesian axes of a `firmware_3axis` scenario ([`Stepper3`]).
#[derive(Debug, Clone)]
pub struct ThreeAxis {
    contact_on_n: f64,
    reference_n: [f64; 3],
}

/// A `firmware_3axis` scenario stepped one cycle at a time with external setpoints (`XC` in
/// base axes, mm).
pub type Stepper3 = Stepping<ThreeAxis>;

impl StepAxes for ThreeAxis {
    type Setpoint = [f64; 3];
    type Obs = Observation3;
    type Row = Row3;
    const KIND: Kind = Kind::Firmware3axis;
    const RIG: RigSpec = RIG;
    const AXES: ExternalAxes = ExternalAxes::Cartesian;

    fn new(sc: &Scenario, v: &Variant, _rig: &Rig) -> Result<Self, SimError> {
        let Command::Force3Axis(f) = adaptive_command(sc, v)? else {
            return Err(fw_err("not a §5.2 command"));
        };
        Ok(Self {
            contact_on_n: f.axes[2].contact.on_threshold_n(),
            reference_n: task(sc)?.reference_n,
        })
    }

    fn xc_mm(sp: [f64; 3]) -> [f64; 3] {
        sp
    }

    fn observe(&self, c: &CycleView<'_, Observation3>) -> Observation3 {
        let rec = c.rec;
        let dt = c.sc.controller_dt_s;
        let tool_mm = rec.x_mm;
        Observation3 {
            t_s: c.t_s,
            force_filtered_n: rec.force_filtered_n,
            force_raw_n: [rec.force_n[0], rec.force_n[1], rec.force_n[2]],
            reference_force_n: self.reference_n,
            xc_mm: rec.xc_mm,
            tool_mm,
            tool_velocity_mm_s: core::array::from_fn(|k| {
                rate(tool_mm[k], c.prev.map(|p| p.tool_mm[k]), dt)
            }),
            in_contact: -rec.force_filtered_n[2] >= self.contact_on_n,
            dac_v: c.st.dac_v,
            fault: c.fault,
        }
    }

    fn row(&mut self, c: &CycleView<'_, Observation3>) -> Row3 {
        row3(c.t_s, c.rec, c.st)
    }

    fn empty() -> Observation3 {
        Observation3 {
            t_s: 0.0,
            force_filtered_n: [0.0; 3],
            force_raw_n: [0.0; 3],
            reference_force_n: [0.0; 3],
            xc_mm: [0.0; 3],
            tool_mm: [0.0; 3],
            tool_velocity_mm_s: [0.0; 3],
            in_contact: false,
            dac_v: [0.0; 5],
            fault: None,
        }
    }
}
