//! §5.2 experiments (Figs. 5.5–5.10) through the **real firmware**: `firmware::Firmware` in
//! mode `Force3Axis` (three adaptive impedance axes; Cartesian reference velocity → the
//! pseudo-inverse → motor rates → LM628 velocity mode; 120 Hz; 5 Hz Butterworth (5.2)) or the
//! `PidForce` baseline (Fig. 5.10), against the emulated PC and the full plant ([`Twin`]) with a
//! flat or tilted table with Coulomb + viscous friction. As in [`crate::fig5`], the simulator
//! only starts the firmware, gives it the experiment's command (approach, reference force,
//! path) and records; all force control is the firmware's.

use firmware::{Command, FirmwareConfig, Force3Axis, Mode, PidForce, flags};
use mrac::{AxisConfig, Discretisation, Iir, ImpedanceParams, MracConfig, PidGains};

use crate::error::SimError;
use crate::fig5::{firmware_config, firmware_twin_config, fw_err};
use crate::observe::CycleObserver;
use crate::scenario::{ForceLaw, Scenario, Variant};
use crate::trace::{Row, Row3};
use twin::Twin;
use twin::environment::Surface;
use twin::robot::RobotFile;

/// The start pose of the §5.2 runs: tool pointing down (`q2 + q3 + q4 = 90°`), so that the
/// wrist roll can hold the tool's yaw while joint 1 moves it along y (at the home pose, tool
/// horizontal, the five-axis arm cannot move along y and hold the orientation), rad.
pub const TOOL_DOWN_RAD: [f64; 5] = [0.0, 0.1, 0.1, core::f64::consts::FRAC_PI_2 - 0.2, 0.0];

/// Longest set-up move before the experiment, s.
const SETUP_MAX_S: f64 = 30.0;
/// Rest at the start pose before the experiment's command, s.
const SETUP_REST_S: f64 = 0.2;

/// The firmware command of a variant of a `firmware_3axis` scenario.
///
/// # Errors
/// [`SimError::Config`] if the scenario has no task or the parameters are rejected.
pub fn command(sc: &Scenario, v: &Variant) -> Result<Command, SimError> {
    let task = sc
        .task
        .ok_or_else(|| fw_err("scenario has no [task] table"))?;
    match v.law {
        ForceLaw::Pid => {
            let p = task.pid;
            Ok(Command::PidForce(PidForce {
                gains: PidGains::new(p[0], p[1], p[2], p[3], p[4]).map_err(fw_err)?,
                reference_z_n: task.reference_n[2],
                approach_velocity_mm_s: -v.speed_mm_s,
                contact_threshold_n: task.pid_contact_threshold_n,
            }))
        }
        ForceLaw::Adaptive => {
            let mut axis = AxisConfig::thesis_sec5_2();
            axis.impedance = ImpedanceParams::new(v.impedance[0], v.impedance[1], v.impedance[2])
                .map_err(fw_err)?;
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
    let fs = sc
        .firmware
        .ok_or_else(|| fw_err("scenario has no [firmware] table"))?;
    let mut tc = firmware_twin_config(&fs, robot, seed)?;
    let home = tc
        .kinematics
        .fk(&TOOL_DOWN_RAD)
        .map_err(|e| fw_err(format!("start pose: {e}")))?
        .position_mm;
    tc.surface = Some(table(sc, home));
    let mut twin = Twin::new(&tc)?;
    // --- the firmware: §5.2 preset (120 Hz, velocity mode) with the scenario's servo gains
    let cfg = firmware_config(FirmwareConfig::thesis_5_2(), sc, &fs, Iir::thesis_5_2());
    let mut fw = firmware::Firmware::new(cfg).map_err(fw_err)?;
    fw.startup(twin.bus_mut()).map_err(fw_err)?;
    let period_ns = (sc.controller_dt_s * 1e9).round() as u64;
    // --- set-up (not recorded): a joint move to the tool-down pose, then a short rest
    fw.command(Command::JointPtp {
        q_rad: TOOL_DOWN_RAD,
        speed_fraction: 1.0,
    })
    .map_err(fw_err)?;
    let mut t_ns = twin.bus().now_ns().div_ceil(period_ns) * period_ns;
    let mut idle_cycles = 0;
    for _ in 0..(SETUP_MAX_S / sc.controller_dt_s) as usize {
        twin.advance_to_ns(t_ns)?;
        twin.bus_mut().advance_to_ns(t_ns);
        let rec = *fw.cycle(twin.bus_mut());
        if rec.mode == Mode::Fault.code() {
            return Err(SimError::Diverged {
                t_s: t_ns as f64 * 1e-9,
                message: format!("set-up move: firmware fault: {:?}", fw.fault_log().last()),
            });
        }
        t_ns += period_ns;
        if rec.mode == Mode::Idle.code() {
            idle_cycles += 1;
            if idle_cycles as f64 * sc.controller_dt_s >= SETUP_REST_S {
                break;
            }
        }
    }
    if idle_cycles == 0 {
        return Err(SimError::Diverged {
            t_s: t_ns as f64 * 1e-9,
            message: format!("set-up move to the tool-down pose did not finish in {SETUP_MAX_S} s"),
        });
    }
    fw.command(command(sc, v)?).map_err(fw_err)?;
    let t_start = t_ns;
    let n_cycles = (sc.duration_s / sc.controller_dt_s).round() as usize;
    let mut rows = Vec::with_capacity(n_cycles);
    let mut rows3 = Vec::with_capacity(n_cycles);
    let report_every = (n_cycles / 100).max(1);
    let z_home = home[2];
    let dt = sc.controller_dt_s;
    let mut prev: Option<(f64, f64)> = None;
    for n in 0..n_cycles {
        let t_ns = t_start + n as u64 * period_ns;
        let t = n as f64 * dt;
        twin.advance_to_ns(t_ns)?;
        twin.bus_mut().advance_to_ns(t_ns);
        let rec = *fw.cycle(twin.bus_mut());
        obs.cycle(&rec, twin.state().contact.normal_n);
        crate::observe::between_cycles(obs, &mut fw, &rec);
        if rec.mode == Mode::Fault.code() {
            return Err(SimError::Diverged {
                t_s: t,
                message: format!("firmware fault: {:?}", fw.fault_log().last()),
            });
        }
        let st = twin.state();
        let fo = st.contact.force_on_tool_n;
        let force = [-fo[0], -fo[1], -fo[2]];
        let contact = rec.flags & flags::CONTACT_Z != 0;
        rows3.push(Row3 {
            t_s: t,
            force_n: force,
            force_filtered_n: rec.force_filtered_n,
            fr_n: rec.force_ref_n,
            x_mm: st.tool_mm,
            x_desired_mm: rec.x_desired_mm,
            xc_mm: rec.xc_mm,
            path_running: rec.flags & flags::PATH_RUNNING != 0,
            in_contact: contact,
        });
        // z in the thesis's 1-DOF form: X downwards from the home height, pressing positive
        let (e, em) = (-rec.e_n[2], -rec.em_n[2]);
        let ff = -rec.force_filtered_n[2];
        let fr = -rec.force_ref_n[2];
        let (e_dot, em_dot) =
            prev.map_or((0.0, 0.0), |(pf, pem)| (-(ff - pf) / dt, (em - pem) / dt));
        prev = Some((ff, em));
        rows.push(Row {
            t_s: t,
            fr_n: fr,
            force_n: -force[2],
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
            in_contact: contact,
        });
        if n % report_every == 0 {
            progress(n as f64 / n_cycles as f64);
        }
    }
    Ok((rows, rows3))
}
