//! The [`Firmware`] and its state, grouped by concern; the stages that use each group are in
//! their own files (see [`crate::cycle`]).

use hal_isreg::lm628::driver::Lm628Driver;
use kinematics::Irb6;
use kinematics::one_dof::OneDof;

use crate::boundary::state::Pending;
use crate::clock::{CycleClock, PitClock};
use crate::command::Axis;
use crate::config::FirmwareConfig;
use crate::error::ConfigError;
use crate::fault::FaultLog;
use crate::io::Io;
use crate::modes::Motion;
use crate::output::state::OutputHistory;
use crate::publish::state::Shown;
use crate::readback::state::Measured;
use crate::record::{Mode, StateRecord};
use crate::sense::Sensor;
use crate::supervisor::state::Supervisor;

/// Where the program is: started, mode, the running motion, the cycle counter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Program {
    /// [`Firmware::startup`] succeeded.
    pub(crate) started: bool,
    /// The mode.
    pub(crate) mode: Mode,
    /// The running motion's state.
    pub(crate) motion: Motion,
    /// Time since the running command started, at the start of the cycle, s.
    pub(crate) motion_t_s: f64,
    /// Cycles since start-up.
    pub(crate) cycle: u64,
    /// The 8253 reading at the start of the previous cycle.
    pub(crate) last_tick: Option<u16>,
}

/// The IRb 6 control program, generic over the I/O bus (per call) and the cycle clock.
///
/// Life cycle: [`Firmware::new`] (validates the configuration) → [`Firmware::startup`] once
/// (boards, filters, home, taring) → [`Firmware::cycle`] once per control period. Commands
/// ([`Firmware::command`], [`Firmware::set_force_reference_n`], [`Firmware::set_impedance`],
/// [`Firmware::set_gains`], [`Firmware::request_stop`], [`Firmware::clear_faults`]) may be
/// given between cycles; they are validated at once and take effect at the start of the next
/// cycle.
#[derive(Debug, Clone)]
pub struct Firmware<K: CycleClock = PitClock> {
    /// The validated configuration.
    pub(crate) cfg: FirmwareConfig,
    /// The robot model (`cfg.robot`).
    pub(crate) robot: Irb6,
    /// The §5.1 axis kinematics (4.1)–(4.4) of that robot.
    pub(crate) one_dof: OneDof,
    /// The cycle clock.
    pub(crate) clock: K,
    /// The boards.
    pub(crate) io: Io,
    /// The force sensor.
    pub(crate) sensor: Sensor,
    /// The robot as read back.
    pub(crate) pose: Measured,
    /// What the output stage commanded last.
    pub(crate) history: OutputHistory,
    /// Mode, motion, cycle counter.
    pub(crate) program: Program,
    /// What waits for the next cycle boundary.
    pub(crate) pending: Pending,
    /// Latched faults, log, reaction.
    pub(crate) supervisor: Supervisor,
    /// The record's controller fields as last shown.
    pub(crate) shown: Shown,
    /// The last cycle's record.
    pub(crate) rec: StateRecord,
}

impl Firmware<PitClock> {
    /// A firmware timing its cycle with the 8253 at `cfg.ports.pit_base`.
    ///
    /// # Errors
    /// [`ConfigError`] from [`FirmwareConfig::validate`].
    pub fn new(cfg: FirmwareConfig) -> Result<Self, ConfigError> {
        let clock = PitClock::new(cfg.ports.pit_base);
        Self::with_clock(cfg, clock)
    }
}

impl<K: CycleClock> Firmware<K> {
    /// A firmware with another cycle clock.
    ///
    /// # Errors
    /// [`ConfigError`] from [`FirmwareConfig::validate`].
    pub fn with_clock(cfg: FirmwareConfig, clock: K) -> Result<Self, ConfigError> {
        cfg.validate()?;
        let filter = cfg.force_filter()?;
        let io = Io::new(&cfg)?;
        let robot = cfg.robot;
        Ok(Self {
            cfg,
            robot,
            one_dof: OneDof::new(&robot),
            clock,
            io,
            sensor: Sensor::new(filter),
            pose: Measured::new(),
            history: OutputHistory::new(),
            program: Program {
                started: false,
                mode: Mode::Off,
                motion: Motion::None,
                motion_t_s: 0.0,
                cycle: 0,
                last_tick: None,
            },
            pending: Pending::default(),
            supervisor: Supervisor::new(),
            shown: Shown::default(),
            rec: StateRecord::default(),
        })
    }

    // ------------------------------------------------------------------ accessors

    /// The configuration.
    #[must_use]
    pub const fn config(&self) -> &FirmwareConfig {
        &self.cfg
    }

    /// The current mode.
    #[must_use]
    pub const fn mode(&self) -> Mode {
        self.program.mode
    }

    /// The last cycle's record.
    #[must_use]
    pub const fn record(&self) -> &StateRecord {
        &self.rec
    }

    /// The fault log.
    #[must_use]
    pub const fn fault_log(&self) -> &FaultLog {
        &self.supervisor.log
    }

    /// Latched fault bits (bit = [`crate::FaultKind`] discriminant).
    #[must_use]
    pub const fn fault_bits(&self) -> u32 {
        self.supervisor.fault_bits
    }

    /// The force-sensor bias found by the taring: Fx, Fy, Fz (N), Mz (N·m).
    #[must_use]
    pub const fn sensor_bias(&self) -> [f64; 4] {
        self.sensor.sensor_bias_n
    }

    /// The LM628 driver of motor `i` (0…4).
    #[must_use]
    pub fn driver(&self, motor: usize) -> Option<&Lm628Driver> {
        self.io.drivers.get(motor)
    }

    /// `true` once [`Self::startup`] succeeded.
    #[must_use]
    pub const fn is_started(&self) -> bool {
        self.program.started
    }

    /// Whether the servo-power enable output is high (`false` when not fitted).
    #[must_use]
    pub const fn servo_power_enabled(&self) -> bool {
        self.io.servo_power
    }

    /// The running force controller's configuration of `axis` (impedance, MRAC gains,
    /// reference model), including changes applied by [`Self::set_impedance`] /
    /// [`Self::set_gains`]: in [`Mode::ForceZ1Dof`] only [`Axis::Z`], in
    /// [`Mode::Force3Axis`] every axis; `None` in any other mode.
    #[must_use]
    pub fn axis_config(&self, axis: Axis) -> Option<&mrac::AxisConfig> {
        match &self.program.motion {
            Motion::Force1(m) if axis == Axis::Z => Some(m.axis.config()),
            Motion::Force3(m) => Some(m.ctl.axis(axis).config()),
            _ => None,
        }
    }
}
