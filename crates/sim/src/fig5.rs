//! §5.1 experiments (Figs. 5.2–5.4) through the **real firmware**: `firmware::Firmware` in
//! mode `ForceZ1Dof` (joint 3 in LM628 position mode, 4.9 ms cycle, 5 Hz Butterworth (5.1))
//! runs against the emulated PC and the full plant ([`Twin`]): LM628s → DAC volts → power
//! stages → motors → elastic transmissions → mechanism → the table → JR3 → A/D; resolver
//! modules → encoder counts → LM628s. The simulator only starts the firmware, gives it the
//! commands of the experiment (approach + force control, the Fr steps of Fig. 5.4) and
//! records; all force control is the firmware's.

use firmware::{Command, FirmwareConfig, Force1Dof, ForceFilterSpec, Mode};
use hal_isreg::lm628::FilterParams;
use mrac::Iir;

use crate::chapter4::axis_config;
use crate::error::SimError;
use crate::observe::CycleObserver;
use crate::scenario::{ForceFilter, Scenario, Variant};
use crate::trace::Row;
use twin::environment::Surface;
use twin::robot::RobotFile;
use twin::{Twin, TwinConfig};

pub(crate) fn fw_err(e: impl std::fmt::Display) -> SimError {
    SimError::Config {
        component: "firmware",
        message: e.to_string(),
    }
}

/// The twin configuration every firmware scenario starts from: the robot file, the seed and
/// the scenario's plant tick (shared by the §5.1 and §5.2 runners).
pub(crate) fn firmware_twin_config(
    fs: &crate::scenario::FirmwareSettings,
    robot: &RobotFile,
    seed: u64,
) -> Result<TwinConfig, SimError> {
    let mut tc = TwinConfig::new()?;
    tc.robot = robot.clone();
    tc.seed = seed;
    tc.plant_tick_ns = (fs.plant_dt_s * 1e9).round() as u64;
    // the firmware drives the servo-power enable (firmware::PortMap default)
    tc.servo_enable_line = Some(hal_isreg::dio::DEFAULT_SERVO_ENABLE_LINE);
    Ok(tc)
}

/// `base` (a thesis preset) with the scenario's cycle period, its LM628 servo gains (no
/// integral term: the thesis's conclusion for force control) in every mode, and its force
/// filter: designed `butter(3, 5 Hz)` at the cycle rate, or the thesis's `printed`
/// coefficients verbatim.
pub(crate) fn firmware_config(
    mut base: FirmwareConfig,
    sc: &Scenario,
    fs: &crate::scenario::FirmwareSettings,
    printed: Iir,
) -> FirmwareConfig {
    base.cycle_period_s = sc.controller_dt_s;
    let gains = FilterParams {
        kp: fs.lm628_kp,
        ki: 0,
        kd: fs.lm628_kd,
        il: 0,
        ds: 0,
    };
    base.servo.force_gains = [gains; 5];
    base.servo.position_gains = [gains; 5];
    base.sensor.filter = match fs.filter {
        ForceFilter::Designed => ForceFilterSpec::Butterworth {
            order: 3,
            cutoff_hz: 5.0,
        },
        ForceFilter::Printed => ForceFilterSpec::Coefficients(printed),
    };
    base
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
    let fs = sc
        .firmware
        .ok_or_else(|| fw_err("scenario has no [firmware] table"))?;
    // --- the twin: home pose, table below the tool at Xe (thesis X is downwards)
    let mut tc = firmware_twin_config(&fs, robot, seed)?;
    let home = tc
        .kinematics
        .fk(&[0.0; 5])
        .map_err(|e| fw_err(format!("home pose: {e}")))?
        .position_mm;
    let mut surface = Surface::new(
        [home[0], home[1], home[2] - sc.surface_mm],
        [0.0, 0.0, 1.0],
        sc.surface_stiffness_n_per_mm,
    );
    surface.damping_n_s_per_mm = sc.surface_damping_n_s_per_mm;
    tc.surface = Some(surface);
    let mut twin = Twin::new(&tc)?;
    // --- the firmware: §5.1 preset with the scenario's servo gains and filter
    let cfg = firmware_config(FirmwareConfig::thesis_5_1(), sc, &fs, Iir::thesis_5_1());
    let mut fw = firmware::Firmware::new(cfg).map_err(fw_err)?;
    fw.startup(twin.bus_mut()).map_err(fw_err)?;
    let mut axis = axis_config(sc, v)?;
    axis.impedance_method = mrac::Discretisation::Euler; // §5: Euler integration
    axis.reference_method = mrac::Discretisation::Euler;
    if let Some(ic) = sc.impact {
        axis.impact = mrac::ImpactCompensation::On(ic); // beyond the thesis (crate::impact)
    }
    fw.command(Command::ForceZ1Dof(Force1Dof {
        axis,
        approach_speed_mm_s: v.speed_mm_s,
    }))
    .map_err(fw_err)?;
    // --- run: one firmware cycle per period, the plant in between
    let period_ns = (sc.controller_dt_s * 1e9).round() as u64;
    let t_start = twin.bus().now_ns().div_ceil(period_ns) * period_ns;
    let n_cycles = (sc.duration_s / sc.controller_dt_s).round() as usize;
    let mut rows = Vec::with_capacity(n_cycles);
    let mut next_step = 0;
    let report_every = (n_cycles / 100).max(1);
    let z_home = home[2];
    let mut prev: Option<(f64, f64, f64)> = None;
    for n in 0..n_cycles {
        let t_ns = t_start + n as u64 * period_ns;
        let t = n as f64 * sc.controller_dt_s;
        while next_step < sc.force_steps.len() && t >= sc.force_steps[next_step].0 {
            fw.set_force_reference_n([0.0, 0.0, -sc.force_steps[next_step].1])
                .map_err(fw_err)?;
            next_step += 1;
        }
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
        let (e, em) = (rec.e_n[2], rec.em_n[2]);
        let (ff, fr) = (rec.force_filtered_n[2], rec.force_ref_n[2]);
        let dt = sc.controller_dt_s;
        // the record holds no derivatives: ė = −Ḟ (as the controller forms it, no kick at an
        // Fr step) and ėm with the model's shift at an Fr step removed, by backward differences
        let (e_dot, em_dot) = prev.map_or((0.0, 0.0), |(pf, pem, pfr)| {
            (-(ff - pf) / dt, (em - pem - (fr - pfr)) / dt)
        });
        prev = Some((ff, em, fr));
        rows.push(Row {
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
        });
        if n % report_every == 0 {
            progress(n as f64 / n_cycles as f64);
        }
    }
    Ok(rows)
}
