//! §5.2 experiments (Figs. 5.5–5.10) through the **real firmware**: `firmware::Firmware` in
//! mode `Force3Axis` (three adaptive impedance axes; Cartesian reference velocity → the
//! pseudo-inverse → motor rates → LM628 velocity mode; 120 Hz; 5 Hz Butterworth (5.2)) or the
//! `PidForce` baseline (Fig. 5.10, a variant with `law = "pid"`), against the emulated PC and
//! the full plant ([`twin::Twin`]) with a flat or tilted table with Coulomb + viscous friction.
//! As in [`super::firmware_1dof`], the simulator only starts the firmware, gives it the
//! experiment's command (approach, reference force, path) and records; all force control is
//! the firmware's.
//!
//! Scenario kind `firmware_3axis` ([`Firmware3Axis`]); set-up by [`super::rig::start`] with
//! [`RIG`] (a joint move to [`TOOL_DOWN_RAD`], the table [`table`] below it, §5.2 preset).

use firmware::{Command, FirmwareConfig, Force3Axis, Mode, PidForce, StateRecord, flags};
use mrac::{AxisConfig, Discretisation, Iir, ImpedanceParams, MracConfig, PidGains};
use twin::PlantState;
use twin::environment::Surface;
use twin::robot::RobotFile;

use super::experiment::{Experiment, Traces};
use super::metrics::{self, Metrics};
use super::observe::{CycleObserver, between_cycles};
use super::rig::{self, RigSpec, fw_err};
use super::trace::{Row, Row3};
use crate::error::SimError;
use crate::scenario::{ForceLaw, Kind, Scenario, Task3, Variant};

/// The start pose of the §5.2 runs: tool pointing down (`q2 + q3 + q4 = 90°`), so that the
/// wrist roll can hold the tool's yaw while joint 1 moves it along y (at the home pose, tool
/// horizontal, the five-axis arm cannot move along y and hold the orientation), rad.
pub const TOOL_DOWN_RAD: [f64; 5] = [0.0, 0.1, 0.1, core::f64::consts::FRAC_PI_2 - 0.2, 0.0];

/// The set-up of the §5.2 runs (also the fault campaign's and the soak's): a joint move from
/// home to [`TOOL_DOWN_RAD`], the §5.2 preset (120 Hz, velocity mode), the table [`table`].
pub const RIG: RigSpec = RigSpec {
    start_pose_rad: TOOL_DOWN_RAD,
    pose_name: "start pose",
    preset: FirmwareConfig::thesis_5_2,
    printed_filter: Iir::thesis_5_2,
    table,
    set_up_move: true,
};

/// The `[task]` table of a `firmware_3axis` scenario.
pub(crate) fn task(sc: &Scenario) -> Result<Task3, SimError> {
    sc.task
        .ok_or_else(|| fw_err("scenario has no [task] table"))
}

/// The `PidForce` baseline command (Fig. 5.10) of a `law = "pid"` variant.
///
/// # Errors
/// [`SimError::Config`] if the scenario has no task or the gains are rejected.
pub fn pid_command(sc: &Scenario, v: &Variant) -> Result<Command, SimError> {
    let task = task(sc)?;
    let p = task.pid;
    Ok(Command::PidForce(PidForce {
        gains: PidGains::new(p[0], p[1], p[2], p[3], p[4]).map_err(fw_err)?,
        reference_z_n: task.reference_n[2],
        approach_velocity_mm_s: -v.speed_mm_s,
        contact_threshold_n: task.pid_contact_threshold_n,
    }))
}

/// The `Force3Axis` command (three adaptive impedance axes) of a `law = "adaptive"` variant.
///
/// # Errors
/// [`SimError::Config`] if the scenario has no task or the parameters are rejected.
pub fn adaptive_command(sc: &Scenario, v: &Variant) -> Result<Command, SimError> {
    let task = task(sc)?;
    let mut axis = AxisConfig::thesis_sec5_2();
    axis.impedance =
        ImpedanceParams::new(v.impedance[0], v.impedance[1], v.impedance[2]).map_err(fw_err)?;
    axis.mrac = sc
        .robustness
        .apply(MracConfig::builder())
        .gains(task.gains)
        .reference_model(v.zeta, v.omega_rad_s)
        .build()
        .map_err(fw_err)?;
    axis.impedance_method = Discretisation::Euler; // §5: Euler integration
    axis.reference_method = Discretisation::Euler;
    let l = task.lateral_impedance;
    Ok(Command::Force3Axis(Force3Axis {
        axes: [axis; 3],
        reference_n: task.reference_n,
        approach_velocity_mm_s: [0.0, 0.0, -v.speed_mm_s],
        path: task.path,
        path_delay_s: task.path_delay_s,
        lateral_impedance: ImpedanceParams::new(l[0], l[1], l[2]).map_err(fw_err)?,
    }))
}

/// The firmware command of a variant of a `firmware_3axis` scenario (by its force law).
///
/// # Errors
/// [`SimError::Config`] if the scenario has no task or the parameters are rejected.
pub fn command(sc: &Scenario, v: &Variant) -> Result<Command, SimError> {
    match v.law {
        ForceLaw::Pid => pid_command(sc, v),
        ForceLaw::Adaptive => adaptive_command(sc, v),
    }
}

/// The table of a `firmware_3axis` scenario: `surface_mm` below the tool point of the start
/// pose `home_mm` (its rigid forward kinematics), tilted
/// by `surface_tilt_deg` about the base x axis (rising towards +y), with its friction.
#[must_use]
pub fn table(sc: &Scenario, home_mm: [f64; 3]) -> Surface {
    let mut s = Surface::new(
        [home_mm[0], home_mm[1], home_mm[2] - sc.surface_mm],
        [0.0, 0.0, 1.0],
        sc.surface_stiffness_n_per_mm,
    )
    .tilted_about_x(sc.surface_tilt_deg.to_radians());
    s.damping_n_s_per_mm = sc.surface_damping_n_s_per_mm;
    s.friction_coefficient = sc.friction_coefficient;
    s.viscous_n_s_per_mm = sc.viscous_n_s_per_mm;
    s.stick_speed_mm_s = sc.stick_speed_mm_s;
    s.stick_stiffness_n_per_mm = sc.stick_stiffness_n_per_mm;
    s
}

/// Runs one variant of a `firmware_3axis` scenario: the z trace in the thesis's 1-DOF form
/// (X downwards from the home height, force positive pressing; for the common metrics and
/// plots) and the three-axis trace.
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
) -> Result<(Vec<Row>, Vec<Row3>), SimError> {
    run_variant_observed(sc, v, robot, seed, progress, &mut ())
}

/// [`run_variant`] with an observer that sees every experiment cycle's state record (not
/// the set-up move's).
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
) -> Result<(Vec<Row>, Vec<Row3>), SimError> {
    // --- set-up (not recorded): a joint move to the tool-down pose, then a short rest
    let (mut rig, setup) = rig::start_recorded(sc, robot, seed, &RIG, |_| {}, obs.wants_bus())?;
    setup.ensure_done(&rig)?;
    rig.fw.command(command(sc, v)?).map_err(fw_err)?;
    let n_cycles = (sc.duration_s / sc.controller_dt_s).round() as usize;
    let mut rows = Vec::with_capacity(n_cycles);
    let mut rows3 = Vec::with_capacity(n_cycles);
    let report_every = (n_cycles / 100).max(1);
    let z_home = rig.start_tool_mm[2];
    let dt = sc.controller_dt_s;
    let mut prev: Option<(f64, f64)> = None;
    for n in 0..n_cycles {
        let t = n as f64 * dt;
        let rec = rig.cycle(n)?;
        obs.cycle(&rec, rig.twin.state().contact.normal_n);
        rig.flush_bus(obs, t)?;
        between_cycles(obs, &mut rig.fw, &rec);
        if rec.mode == Mode::Fault.code() {
            return Err(rig.fault_error(t));
        }
        let st = rig.twin.state();
        let r3 = row3(t, &rec, &st);
        rows.push(row_z(t, &rec, &st, &r3, z_home, dt, &mut prev));
        rows3.push(r3);
        if rec.mode == Mode::Stopped.code() || super::interrupt::requested() {
            // a `stop` command (the variant ends cleanly) or an interrupt, after a whole cycle
            break;
        }
        if n % report_every == 0 {
            progress(n as f64 / n_cycles as f64);
        }
    }
    Ok((rows, rows3))
}

/// The three-axis row of one cycle (the force the tool exerts on the table, base axes).
pub(crate) fn row3(t: f64, rec: &StateRecord, st: &PlantState) -> Row3 {
    let fo = st.contact.force_on_tool_n;
    Row3 {
        t_s: t,
        force_n: [-fo[0], -fo[1], -fo[2]],
        force_filtered_n: rec.force_filtered_n,
        fr_n: rec.force_ref_n,
        plant_x_mm: st.tool_mm,
        x_desired_mm: rec.x_desired_mm,
        xc_mm: rec.xc_mm,
        path_running: rec.flags & flags::PATH_RUNNING != 0,
        in_contact: rec.flags & flags::CONTACT_Z != 0,
    }
}

/// The z axis of one cycle in the thesis's 1-DOF form: X downwards from the home height,
/// pressing positive; `prev` holds the last (F, em) for the derivatives.
fn row_z(
    t: f64,
    rec: &StateRecord,
    st: &PlantState,
    r3: &Row3,
    z_home: f64,
    dt: f64,
    prev: &mut Option<(f64, f64)>,
) -> Row {
    let (e, em) = (-rec.e_n[2], -rec.em_n[2]);
    let ff = -rec.force_filtered_n[2];
    let fr = -rec.force_ref_n[2];
    let (e_dot, em_dot) = prev.map_or((0.0, 0.0), |(pf, pem)| (-(ff - pf) / dt, (em - pem) / dt));
    *prev = Some((ff, em));
    Row {
        t_s: t,
        fr_n: fr,
        force_n: -r3.force_n[2],
        force_filtered_n: ff,
        fr_minus_em_n: fr - em,
        e_n: e,
        em_n: em,
        e_dot_n_s: e_dot,
        em_dot_n_s: em_dot,
        f_mm: z_home - rec.f_mm[2],
        kp_mm_per_n: rec.kp_mm_per_n[2],
        kd_mm_s_per_n: rec.kd_mm_s_per_n[2],
        xr_mm: z_home - rec.x_ref_mm[2],
        xc_mm: z_home - rec.xc_mm[2],
        xm_mm: z_home - st.tool_mm[2],
        in_contact: r3.in_contact,
    }
}

/// Kind `firmware_3axis`: the real firmware's §5.2 three-axis force control (or the PID
/// baseline) against the twin.
#[derive(Debug, Clone, Copy)]
pub struct Firmware3Axis;

impl Experiment for Firmware3Axis {
    fn kind(&self) -> Kind {
        Kind::Firmware3axis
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
        run_variant_observed(sc, v, robot, seed, progress, obs)
            .map(|(rows, axes)| Traces { rows, axes })
    }

    /// The common metrics plus the three-axis ones ([`metrics::compute3`]).
    fn metrics(&self, sc: &Scenario, traces: &Traces) -> Metrics {
        let mut m = metrics::compute(&traces.rows);
        m.three_axis = Some(metrics::compute3(&traces.axes, sc));
        m
    }

    fn start_pose_rad(&self) -> Option<[f64; 5]> {
        Some(RIG.start_pose_rad)
    }

    fn firmware(&self) -> Option<super::rig::FirmwareRun> {
        Some(super::rig::FirmwareRun {
            rig: RIG,
            command,
            force_steps: false,
        })
    }

    fn table(&self, sc: &Scenario, start_tool_mm: [f64; 3]) -> Option<Surface> {
        Some(table(sc, start_tool_mm))
    }

    fn expected_f_note(&self) -> &'static str {
        " (rigid-arm value; the arm's compliance and sag shift f)"
    }
}
