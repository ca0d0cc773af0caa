//! The firmware and the twin of a firmware experiment, set up in one place for the 1-DOF and
//! 3-axis runners, the fault campaign and the soak ([`start`]): the twin configuration from the
//! scenario (robot file, seed, plant tick, servo-power enable line), the table under the start
//! pose, the firmware preset with the scenario's LM628 gains and force filter, start-up on the
//! bus, and for the 3-axis experiments the set-up move to the start pose
//! ([`Rig::set_up_move`]). Then one experiment cycle after another ([`Rig::cycle`], or
//! [`Rig::advance_to_cycle`] + [`Rig::firmware_cycle`] with something injected at the cycle
//! boundary in between).

use firmware::{Command, Firmware, FirmwareConfig, ForceFilterSpec, Mode, StateRecord};
use hal_isreg::lm628::FilterParams;
use hal_isreg::trace::SegmentKind;
use mrac::Iir;
use twin::environment::Surface;
use twin::robot::RobotFile;
use twin::{Twin, TwinConfig};

use super::buslog::BusLog;
use super::observe::CycleObserver;
use crate::error::SimError;
use crate::scenario::{FirmwareSettings, ForceFilter, Scenario};

/// Longest set-up move before the experiment, s.
pub const SETUP_MAX_S: f64 = 30.0;
/// Rest at the start pose before the experiment's command, s.
pub const SETUP_REST_S: f64 = 0.2;

/// A firmware error (refused configuration or command) as a [`SimError::Config`].
pub(crate) fn fw_err(e: impl std::fmt::Display) -> SimError {
    SimError::Config {
        component: "firmware",
        message: e.to_string(),
    }
}

/// The twin configuration every firmware scenario starts from: the robot file, the seed and
/// the scenario's plant tick.
///
/// # Errors
/// If the robot file is invalid.
pub fn twin_config(
    fs: &FirmwareSettings,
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
#[must_use]
pub fn firmware_config(
    mut base: FirmwareConfig,
    sc: &Scenario,
    fs: &FirmwareSettings,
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

/// What differs between the firmware experiments' set-ups (everything else is [`start`]).
#[derive(Debug, Clone, Copy)]
pub struct RigSpec {
    /// Joint angles of the start pose, rad.
    pub start_pose_rad: [f64; 5],
    /// The start pose's name in errors (`home pose`, `start pose`).
    pub pose_name: &'static str,
    /// The firmware preset (`FirmwareConfig::thesis_5_1`, `thesis_5_2`).
    pub preset: fn() -> FirmwareConfig,
    /// The preset's printed force filter (used with `filter = "printed"`).
    pub printed_filter: fn() -> Iir,
    /// The table under the start pose's tool point (rigid forward kinematics, mm).
    pub table: fn(&Scenario, [f64; 3]) -> Surface,
    /// Whether the firmware first moves the arm from home to the start pose
    /// ([`Rig::set_up_move`]; the 1-DOF experiments start at home).
    pub set_up_move: bool,
}

/// How an experiment drives the firmware, beyond its [`RigSpec`]: its command, and whether it
/// gives the scenario's Fr steps before the cycles (`firmware_1dof`). The replay
/// (`crate::replay`) drives the firmware from it as the experiment did.
#[derive(Debug, Clone, Copy)]
pub struct FirmwareRun {
    /// The set-up.
    pub rig: RigSpec,
    /// The experiment's command of a variant.
    pub command: fn(&Scenario, &crate::scenario::Variant) -> Result<Command, SimError>,
    /// Whether the scenario's `force_steps` are given before the cycles
    /// (`super::firmware_1dof::apply_force_steps`).
    pub force_steps: bool,
}

/// The command of the set-up move to `q_rad` ([`Rig::set_up_move`]).
#[must_use]
pub const fn set_up_command(q_rad: [f64; 5]) -> Command {
    Command::JointPtp {
        q_rad,
        speed_fraction: 1.0,
    }
}

/// How the set-up move ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SetupMove {
    /// At the start pose and rested [`SETUP_REST_S`] (or no set-up move).
    Done,
    /// The firmware faulted in the set-up cycle at `t_ns` (its fault log says why).
    Fault {
        /// Time of the faulting cycle, ns.
        t_ns: u64,
    },
    /// Not idle within [`SETUP_MAX_S`].
    Unfinished,
}

impl SetupMove {
    /// `Ok` if the set-up move is [`SetupMove::Done`], else the runners' error for it (the
    /// fault log's last entry, or the move not finishing in [`SETUP_MAX_S`]).
    ///
    /// # Errors
    /// [`SimError::Diverged`] for a faulted or unfinished set-up move.
    pub fn ensure_done(self, rig: &Rig) -> Result<(), SimError> {
        match self {
            Self::Done => Ok(()),
            Self::Fault { t_ns } => Err(SimError::Diverged {
                t_s: t_ns as f64 * 1e-9,
                message: format!(
                    "set-up move: firmware fault: {:?}",
                    rig.fw.fault_log().last()
                ),
            }),
            Self::Unfinished => Err(SimError::Diverged {
                t_s: rig.t0_ns as f64 * 1e-9,
                message: format!(
                    "set-up move to the tool-down pose did not finish in {SETUP_MAX_S} s"
                ),
            }),
        }
    }
}

/// The twin and the started firmware of a firmware experiment.
#[derive(Debug, Clone)]
pub struct Rig {
    /// The emulated PC and the plant.
    pub twin: Twin,
    /// The firmware.
    pub fw: Firmware,
    /// The firmware cycle period, ns.
    pub period_ns: u64,
    /// Time of experiment cycle 0, ns: the first period boundary after start-up, or after
    /// the set-up move.
    pub t0_ns: u64,
    /// The tool point of the start pose (rigid forward kinematics), mm, base frame.
    pub start_tool_mm: [f64; 3],
    /// The firmware's bus traffic, if recorded ([`start_recorded`]).
    pub bus_log: Option<BusLog>,
    /// Index of the experiment cycle [`Self::advance_to_cycle`] went to.
    cycle_index: u32,
}

/// Sets up the twin (the table of `spec` under the start pose) and the firmware (the preset
/// with the scenario's servo gains and filter, then `tune`), starts the firmware on the bus,
/// and runs the set-up move if `spec` asks for one. The experiment's command is the caller's.
///
/// # Errors
/// A scenario without `[firmware]`, configuration or start-up errors, plant errors.
pub fn start(
    sc: &Scenario,
    robot: &RobotFile,
    seed: u64,
    spec: &RigSpec,
    tune: impl FnOnce(&mut FirmwareConfig),
) -> Result<(Rig, SetupMove), SimError> {
    start_recorded(sc, robot, seed, spec, tune, false)
}

/// [`start`], recording the firmware's bus traffic from its start-up on if `record_bus`
/// ([`Rig::bus_log`], handed to an observer by [`Rig::flush_bus`]).
///
/// # Errors
/// As [`start`].
pub fn start_recorded(
    sc: &Scenario,
    robot: &RobotFile,
    seed: u64,
    spec: &RigSpec,
    tune: impl FnOnce(&mut FirmwareConfig),
    record_bus: bool,
) -> Result<(Rig, SetupMove), SimError> {
    let fs = sc
        .firmware
        .ok_or_else(|| fw_err("scenario has no [firmware] table"))?;
    let mut tc = twin_config(&fs, robot, seed)?;
    let start_tool_mm = tc
        .kinematics
        .fk(&spec.start_pose_rad)
        .map_err(|e| fw_err(format!("{}: {e}", spec.pose_name)))?
        .position_mm;
    tc.surface = Some((spec.table)(sc, start_tool_mm));
    let mut twin = Twin::new(&tc)?;
    let mut cfg = firmware_config((spec.preset)(), sc, &fs, (spec.printed_filter)());
    tune(&mut cfg);
    let mut fw = Firmware::new(cfg).map_err(fw_err)?;
    let mut bus_log = record_bus.then(BusLog::new);
    match &mut bus_log {
        Some(log) => log.segment(SegmentKind::Startup, 0, twin.bus_mut(), |b| fw.startup(b)),
        None => fw.startup(twin.bus_mut()),
    }
    .map_err(fw_err)?;
    let period_ns = (sc.controller_dt_s * 1e9).round() as u64;
    let t0_ns = twin.bus().now_ns().div_ceil(period_ns) * period_ns;
    let mut rig = Rig {
        twin,
        fw,
        period_ns,
        t0_ns,
        start_tool_mm,
        bus_log,
        cycle_index: 0,
    };
    let setup = if spec.set_up_move {
        rig.set_up_move(spec.start_pose_rad, sc.controller_dt_s)?
    } else {
        SetupMove::Done
    };
    Ok((rig, setup))
}

impl Rig {
    /// The set-up move (not an experiment cycle, not observed): a joint move to `q_rad` at
    /// full speed, then [`SETUP_REST_S`] idle, at most [`SETUP_MAX_S`]; experiment cycle 0 is
    /// the cycle after it.
    ///
    /// # Errors
    /// The firmware refusing the move, plant errors.
    pub fn set_up_move(&mut self, q_rad: [f64; 5], dt_s: f64) -> Result<SetupMove, SimError> {
        self.fw.command(set_up_command(q_rad)).map_err(fw_err)?;
        let mut t_ns = self.t0_ns;
        let mut idle_cycles = 0;
        for i in 0..(SETUP_MAX_S / dt_s) as usize {
            self.twin.advance_to_ns(t_ns)?;
            self.twin.bus_mut().advance_to_ns(t_ns);
            let rec = self.recorded_cycle(SegmentKind::SetupCycle, i as u32);
            if rec.mode == Mode::Fault.code() {
                return Ok(SetupMove::Fault { t_ns });
            }
            t_ns += self.period_ns;
            if rec.mode == Mode::Idle.code() {
                idle_cycles += 1;
                if idle_cycles as f64 * dt_s >= SETUP_REST_S {
                    break;
                }
            }
        }
        self.t0_ns = t_ns;
        Ok(if idle_cycles == 0 {
            SetupMove::Unfinished
        } else {
            SetupMove::Done
        })
    }

    /// Advances the plant and the bus to the time of experiment cycle `n` (the cycle
    /// boundary, where a fault is injected).
    ///
    /// # Errors
    /// Plant errors (the arm leaving its ranges).
    pub fn advance_to_cycle(&mut self, n: usize) -> Result<(), SimError> {
        let t_ns = self.t0_ns + n as u64 * self.period_ns;
        self.twin.advance_to_ns(t_ns)?;
        self.twin.bus_mut().advance_to_ns(t_ns);
        self.cycle_index = n as u32;
        Ok(())
    }

    /// The firmware's cycle on the bus (after [`Self::advance_to_cycle`]): its record.
    pub fn firmware_cycle(&mut self) -> StateRecord {
        self.recorded_cycle(SegmentKind::Cycle, self.cycle_index)
    }

    /// One firmware cycle on the bus, recorded as segment (`kind`, `index`) if recording.
    fn recorded_cycle(&mut self, kind: SegmentKind, index: u32) -> StateRecord {
        let (fw, bus) = (&mut self.fw, self.twin.bus_mut());
        match &mut self.bus_log {
            Some(log) => *log.segment(kind, index, bus, |b| fw.cycle(b)),
            None => *fw.cycle(bus),
        }
    }

    /// Hands the bus traffic recorded since the last call to `obs` ([`CycleObserver::bus`]).
    ///
    /// # Errors
    /// The recording buffer ran out ([`BusLog::take_error`]), at experiment time `t_s`.
    pub fn flush_bus(&mut self, obs: &mut dyn CycleObserver, t_s: f64) -> Result<(), SimError> {
        let Some(log) = &mut self.bus_log else {
            return Ok(());
        };
        log.take_error(t_s)?;
        obs.bus(log.pending());
        log.clear();
        Ok(())
    }

    /// One experiment cycle `n`: [`Self::advance_to_cycle`], then [`Self::firmware_cycle`].
    /// Allocates nothing.
    ///
    /// # Errors
    /// Plant errors (the arm leaving its ranges).
    pub fn cycle(&mut self, n: usize) -> Result<StateRecord, SimError> {
        self.advance_to_cycle(n)?;
        Ok(self.firmware_cycle())
    }

    /// One experiment cycle `n` with an external law called inside the firmware's cycle
    /// (`firmware::Firmware::cycle_with_law`; in the external mode only).
    ///
    /// # Errors
    /// Plant errors (the arm leaving its ranges).
    pub fn cycle_with_law(
        &mut self,
        n: usize,
        law: &mut firmware::ExternalLaw<'_>,
    ) -> Result<StateRecord, SimError> {
        self.advance_to_cycle(n)?;
        let (fw, bus, index) = (&mut self.fw, self.twin.bus_mut(), self.cycle_index);
        Ok(match &mut self.bus_log {
            Some(log) => *log.segment(SegmentKind::Cycle, index, bus, |b| {
                fw.cycle_with_law(b, law)
            }),
            None => *fw.cycle_with_law(bus, law),
        })
    }

    /// A firmware-fault error at experiment time `t_s` (the fault log's last entry), as the
    /// runners report it.
    #[must_use]
    pub fn fault_error(&self, t_s: f64) -> SimError {
        SimError::Diverged {
            t_s,
            message: match self.fw.fault_log().last() {
                Some(f) => format!(
                    "firmware fault: {} at t = {} s (cycle {}, value {}, reaction {:?})",
                    f.kind.name(),
                    crate::error::num6(f.time_s),
                    f.cycle,
                    crate::error::num6(f.value),
                    f.reaction
                ),
                None => "firmware fault (the fault log is empty)".to_owned(),
            },
        }
    }
}
