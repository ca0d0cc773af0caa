//! §5.1 experiments (Figs. 5.2–5.4) through the **real firmware**: `firmware::Firmware` in
//! mode `ForceZ1Dof` (joint 3 in LM628 position mode, 4.9 ms cycle, 5 Hz Butterworth (5.1))
//! runs against the emulated PC and the full plant ([`twin::Twin`]): LM628s → DAC volts → power
//! stages → motors → elastic transmissions → mechanism → the table → JR3 → A/D; resolver
//! modules → encoder counts → LM628s. The simulator only starts the firmware, gives it the
//! commands of the experiment (approach + force control, the Fr steps of Fig. 5.4) and
//! records; all force control is the firmware's.
//!
//! Scenario kind `firmware_1dof` ([`Firmware1Dof`]); set-up by [`super::rig::start`] with
//! [`RIG`] (home pose, table `surface_mm` below the home tool point, §5.1 preset).

use firmware::{Command, FirmwareConfig, Force1Dof, Mode, StateRecord};
use mrac::Iir;
use twin::PlantState;
use twin::environment::Surface;
use twin::robot::RobotFile;

use super::chapter4_model::axis_config;
use super::experiment::{Experiment, Traces};
use super::external_law::{LawFault, LawObservation, LawRun, external_command, reference_force_at};
use super::observe::{CycleObserver, between_cycles};
use super::rig::{self, RigSpec, fw_err};
use super::trace::Row;
use crate::error::SimError;
use crate::scenario::{Kind, Scenario, Variant};

/// The set-up of the §5.1 runs: the firmware starts at its home pose (no set-up move), the
/// §5.1 preset, the flat table [`table`].
pub const RIG: RigSpec = RigSpec {
    start_pose_rad: [0.0; 5],
    pose_name: "home pose",
    preset: FirmwareConfig::thesis_5_1,
    printed_filter: Iir::thesis_5_1,
    table,
    set_up_move: false,
};

/// The table of a `firmware_1dof` scenario: `surface_mm` below the home tool point
/// `home_mm` (thesis X is downwards), horizontal, with the scenario's stiffness and damping,
/// no friction.
#[must_use]
pub fn table(sc: &Scenario, home_mm: [f64; 3]) -> Surface {
    let mut surface = Surface::new(
        [home_mm[0], home_mm[1], home_mm[2] - sc.surface_mm],
        [0.0, 0.0, 1.0],
        sc.surface_stiffness_n_per_mm,
    );
    surface.damping_n_s_per_mm = sc.surface_damping_n_s_per_mm;
    surface
}

/// The firmware command of a variant: `ForceZ1Dof` with the chapter-4 axis configuration in
/// the thesis's §5 form (Euler integration), impact compensation if the scenario has it.
///
/// # Errors
/// [`SimError::Config`] if `mrac` rejects the variant's values.
pub fn command(sc: &Scenario, v: &Variant) -> Result<Command, SimError> {
    let mut axis = axis_config(sc, v)?;
    axis.impedance_method = mrac::Discretisation::Euler; // §5: Euler integration
    axis.reference_method = mrac::Discretisation::Euler;
    if let Some(ic) = sc.impact {
        axis.impact = mrac::ImpactCompensation::On(ic); // beyond the thesis (sim::studies::impact)
    }
    Ok(Command::ForceZ1Dof(Force1Dof {
        axis,
        approach_speed_mm_s: v.speed_mm_s,
    }))
}

/// The Fr steps of the scenario due at experiment time `t_s` (from step `*next_step` on), given
/// to the firmware before the cycle (also by the replay, `crate::replay`).
///
/// # Errors
/// The firmware refusing a reference force.
pub fn apply_force_steps(
    fw: &mut firmware::Firmware,
    sc: &Scenario,
    t_s: f64,
    next_step: &mut usize,
) -> Result<(), SimError> {
    while *next_step < sc.force_steps.len() && t_s >= sc.force_steps[*next_step].0 {
        fw.set_force_reference_n([0.0, 0.0, -sc.force_steps[*next_step].1])
            .map_err(fw_err)?;
        *next_step += 1;
    }
    Ok(())
}

/// Runs one variant of a `firmware_1dof` scenario.
///
/// # Errors
/// Configuration errors of the firmware or the twin, start-up errors, plant errors, or a
/// firmware fault (reported with the fault log's last entry).
pub fn run_variant(
    sc: &Scenario,
    v: &Variant,
    robot: &RobotFile,
    seed: u64,
    progress: &mut dyn FnMut(f64),
) -> Result<Vec<Row>, SimError> {
    run_variant_observed(sc, v, robot, seed, progress, &mut ())
}

/// [`run_variant`] with an observer that sees every cycle's state record.
///
/// # Errors
/// As [`run_variant`].
pub fn run_variant_observed(
    sc: &Scenario,
    v: &Variant,
    robot: &RobotFile,
    seed: u64,
    progress: &mut dyn FnMut(f64),
    obs: &mut dyn CycleObserver,
) -> Result<Vec<Row>, SimError> {
    run_variant_with(sc, v, robot, seed, progress, obs, None)
}

/// [`run_variant_observed`], with `law` (if given) in place of the firmware's own §5.1 law:
/// the firmware runs `Command::External` on the 1-DOF axis and calls the law inside each cycle
/// (`firmware::Firmware::cycle_with_law`); everything else — the loop, the `Fr` steps, the
/// rows — is the same. A law run's rows carry the contact flag of the variant's threshold, and
/// a firmware fault ends it with the fault in [`LawRun::fault`] (rows up to the fault's cycle)
/// instead of an error.
///
/// # Errors
/// As [`run_variant`] (for a law run: not a firmware fault).
pub fn run_variant_with(
    sc: &Scenario,
    v: &Variant,
    robot: &RobotFile,
    seed: u64,
    progress: &mut dyn FnMut(f64),
    obs: &mut dyn CycleObserver,
    mut law: Option<&mut LawRun<'_, '_>>,
) -> Result<Vec<Row>, SimError> {
    let (mut rig, _) = rig::start_recorded(sc, robot, seed, &RIG, |_| {}, obs.wants_bus())?;
    let (cmd, contact_on_n) = match &law {
        Some(l) => (
            external_command(l.max_step_mm),
            axis_config(sc, v)?.contact.on_threshold_n(),
        ),
        None => (command(sc, v)?, f64::NAN),
    };
    rig.fw.command(cmd).map_err(fw_err)?;
    // --- run: one firmware cycle per period, the plant in between
    let n_cycles = (sc.duration_s / sc.controller_dt_s).round() as usize;
    let mut rows = Vec::with_capacity(n_cycles);
    let mut next_step = 0;
    let report_every = (n_cycles / 100).max(1);
    let z_home = rig.start_tool_mm[2];
    let mut prev: Option<(f64, f64, f64)> = None;
    for n in 0..n_cycles {
        let t = n as f64 * sc.controller_dt_s;
        apply_force_steps(&mut rig.fw, sc, t, &mut next_step)?;
        let rec = match law.as_deref_mut() {
            Some(l) => {
                let reference_force_n = reference_force_at(sc, t);
                let mut inner = |inputs: &firmware::ExternalInputs| {
                    (l.law)(&LawObservation {
                        inputs: *inputs,
                        reference_force_n,
                        tool_mm: z_home - inputs.x_mm[2],
                        in_contact: -inputs.force_filtered_n[2] >= contact_on_n,
                    })
                };
                rig.cycle_with_law(n, &mut inner)?
            }
            None => rig.cycle(n)?,
        };
        obs.cycle(&rec, rig.twin.state().contact.normal_n);
        rig.flush_bus(obs, t)?;
        between_cycles(obs, &mut rig.fw, &rec);
        let faulted = rec.mode == Mode::Fault.code();
        if faulted && law.is_none() {
            return Err(rig.fault_error(t));
        }
        let mut r = row(
            t,
            &rec,
            &rig.twin.state(),
            z_home,
            sc.controller_dt_s,
            &mut prev,
        );
        if let Some(l) = law.as_deref_mut() {
            r.in_contact = -rec.force_filtered_n[2] >= contact_on_n;
            if faulted {
                rows.push(r);
                l.fault = Some(law_fault(&rig, t));
                break;
            }
        }
        rows.push(r);
        if rec.mode == Mode::Stopped.code() || super::interrupt::requested() {
            // a `stop` command (the variant ends cleanly) or an interrupt, after a whole cycle
            break;
        }
        if n % report_every == 0 {
            progress(n as f64 / n_cycles as f64);
        }
    }
    Ok(rows)
}

fn law_fault(rig: &rig::Rig, t_s: f64) -> LawFault {
    let (kind, value) = rig
        .fw
        .fault_log()
        .last()
        .map_or((firmware::FaultKind::Controller, f64::NAN), |e| {
            (e.kind, e.value)
        });
    LawFault {
        t_s,
        kind,
        value,
        message: rig.fault_error(t_s).to_string(),
    }
}

/// The trace row of one cycle (z axis, thesis X downwards from the home height); `prev` holds
/// the last (F, em, Fr) for the derivatives.
pub(crate) fn row(
    t: f64,
    rec: &StateRecord,
    st: &PlantState,
    z_home: f64,
    dt: f64,
    prev: &mut Option<(f64, f64, f64)>,
) -> Row {
    let (e, em) = (rec.e_n[2], rec.em_n[2]);
    let (ff, fr) = (rec.force_filtered_n[2], rec.force_ref_n[2]);
    // the record holds no derivatives: ė = −Ḟ (as the controller forms it, no kick at an
    // Fr step) and ėm with the model's shift at an Fr step removed, by backward differences
    let (e_dot, em_dot) = prev.map_or((0.0, 0.0), |(pf, pem, pfr)| {
        (-(ff - pf) / dt, (em - pem - (fr - pfr)) / dt)
    });
    *prev = Some((ff, em, fr));
    Row {
        t_s: t,
        fr_n: rec.force_ref_n[2],
        force_n: st.contact.normal_n,
        force_filtered_n: rec.force_filtered_n[2],
        fr_minus_em_n: rec.force_ref_n[2] - em,
        e_n: e,
        em_n: em,
        e_dot_n_s: e_dot,
        em_dot_n_s: em_dot,
        f_mm: rec.f_mm[2],
        kp_mm_per_n: rec.kp_mm_per_n[2],
        kd_mm_s_per_n: rec.kd_mm_s_per_n[2],
        xr_mm: rec.x_ref_mm[2],
        xc_mm: rec.xc_mm[2],
        xm_mm: z_home - st.tool_mm[2],
        in_contact: rec.flags & firmware::flags::CONTACT_Z != 0,
    }
}

/// Kind `firmware_1dof`: the real firmware's §5.1 force control against the twin.
#[derive(Debug, Clone, Copy)]
pub struct Firmware1Dof;

impl Experiment for Firmware1Dof {
    fn kind(&self) -> Kind {
        Kind::Firmware1dof
    }

    fn run_variant(
        &self,
        sc: &Scenario,
        v: &Variant,
        robot: &RobotFile,
        seed: u64,
        progress: &mut dyn FnMut(f64),
        obs: &mut dyn CycleObserver,
    ) -> Result<Traces, SimError> {
        run_variant_observed(sc, v, robot, seed, progress, obs).map(|rows| Traces {
            rows,
            axes: Vec::new(),
        })
    }

    fn start_pose_rad(&self) -> Option<[f64; 5]> {
        Some(RIG.start_pose_rad)
    }

    fn firmware(&self) -> Option<super::rig::FirmwareRun> {
        Some(super::rig::FirmwareRun {
            rig: RIG,
            command,
            force_steps: true,
        })
    }

    fn table(&self, sc: &Scenario, start_tool_mm: [f64; 3]) -> Option<Surface> {
        Some(table(sc, start_tool_mm))
    }

    fn expected_f_note(&self) -> &'static str {
        " (rigid-arm value; the arm's compliance and sag shift f)"
    }
}
