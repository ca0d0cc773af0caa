//! The control program: start-up, the control cycle, modes and the supervisor.

use hal_isreg::IoBus;
use hal_isreg::adc::{AdcDriver, AdcError, read_jr3};
use hal_isreg::dio::DioDriver;
use hal_isreg::isreg::channel_ports;
use hal_isreg::lm628::driver::{DriverError, InitParams, Lm628Driver, Load, Trajectory};
use hal_isreg::lm628::{FilterParams, StopKind, TrajMode, opcode, status};
use hal_isreg::units::{
    SamplePeriod, accel_word_from_deg_s2, counts_to_deg, deg_to_counts, signed_velocity_from_deg_s,
    velocity_word_from_deg_s,
};
use kinematics::one_dof::OneDof;
use kinematics::{Irb6, Solver};
use mrac::{
    AdaptationMode, AxisController, AxisState, CartesianContact, CartesianForceController,
    Discretisation, Iir, ImpedanceParams, LateralLaw, MracConfig, PidForceController,
};

use crate::clock::{CycleClock, PitClock};
use crate::command::{Axis, Command, Force1Dof, Force3Axis, PidForce, finite, fraction};
use crate::config::{FirmwareConfig, MOTORS, SensorFrame};
use crate::error::{CommandError, ConfigError, StartupError};
use crate::fault::{FaultEntry, FaultKind, FaultLog, Reaction};
use crate::path::{Path, PathRun};
use crate::record::{Mode, StateRecord, flags};

const DEG_PER_RAD: f64 = 180.0 / core::f64::consts::PI;
/// Motor index of joint 3's motor (the 1-DOF axis of §5.1).
const MOTOR3: usize = 2;
/// A path counts as finished this long after its profile ended at the latest, s.
const PATH_SETTLE_S: f64 = 1.0;
/// … or earlier, once the tool point is this close to the end point, mm.
const PATH_DONE_MM: f64 = 0.05;

type Rot = [[f64; 3]; 3];
const IDENTITY: Rot = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// Online parameter changes waiting for the next cycle boundary.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Pending {
    force_ref: Option<[f64; 3]>,
    impedance: [Option<ImpedanceParams>; 3],
    gains: [Option<MracConfig>; 3],
    stop: Option<StopKind>,
    clear_faults: bool,
    /// Something above is set (saves looking at every slot each cycle).
    any: bool,
}

/// A linear approach ramp `x0 + v t`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Ramp {
    x0: [f64; 3],
    v: [f64; 3],
}

impl Ramp {
    fn at(&self, t: f64) -> [f64; 3] {
        [
            self.x0[0] + self.v[0] * t,
            self.x0[1] + self.v[1] * t,
            self.x0[2] + self.v[2] * t,
        ]
    }
}

/// Mode-specific state.
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(clippy::large_enum_variant)]
enum Motion {
    None,
    Ptp {
        target_counts: [i32; MOTORS],
    },
    Path {
        run: PathRun,
        end_mm: [f64; 3],
    },
    Force1 {
        axis: AxisController,
        x0_mm: f64,
        speed_mm_s: f64,
    },
    Force3 {
        ctl: CartesianForceController,
        ramp: Ramp,
        path: Option<Path>,
        path_delay_s: f64,
        contact_since_s: Option<f64>,
        run: Option<(PathRun, f64)>,
    },
    Pid {
        pid: PidForceController,
        cmd: PidForce,
        ramp_z0: f64,
        hold_xy: [f64; 2],
        ramp_stopped_at: Option<f64>,
    },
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
    cfg: FirmwareConfig,
    robot: Irb6,
    clock: K,
    drivers: [Lm628Driver; MOTORS],
    adc: AdcDriver,
    dio: Option<DioDriver>,
    /// shadow of the DIO output latch (the servo-power enable line)
    dio_latch: u32,
    /// the servo-power enable output is high
    servo_power: bool,
    ts: SamplePeriod,
    one_dof: OneDof,
    filter_proto: Iir,
    filters: [Iir; 3],
    accel_word: [u32; MOTORS],
    started: bool,
    mode: Mode,
    motion: Motion,
    motion_t_s: f64,
    pending_cmd: Option<Command>,
    pending_mode: Mode,
    pending: Pending,
    bias: [f64; 4],
    tare_rot: Rot,
    counts: [i32; MOTORS],
    q: [f64; 5],
    m_deg: [f64; 5],
    x: [f64; 3],
    rot: Rot,
    hold_rot: Rot,
    xc_prev: [f64; 3],
    /// The `XC` of two cycles back: the target for the time the read-back `x` was taken.
    xc_prev2: [f64; 3],
    last_raw: [f64; 4],
    stuck: u32,
    last_tick: Option<u16>,
    reaction: Option<Reaction>,
    motors_off: bool,
    motor_on_cycle: u64,
    /// No channel is in velocity mode or mid-profile, so an LTRJ may (re)load the acceleration
    /// without the next STT failing with a command error.
    accel_safe: bool,
    fault_bits: u32,
    log: FaultLog,
    rec: StateRecord,
    cycle: u64,
    /// consecutive cycles of `|F_z| < contact_loss_n` with an established contact
    contact_low: u32,
}

/// Time a 3-axis contact must have lasted before the contact-loss detection
/// ([`FaultKind::ContactLost`]) is armed, s: the impact transient may bounce.
pub const CONTACT_LOSS_ARM_S: f64 = 0.5;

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
        let ts = cfg.sample_period();
        let mut drivers = [Lm628Driver::new(hal_isreg::lm628::ChipPorts {
            command: 0,
            data: 0,
        }); MOTORS];
        for (d, &ch) in drivers.iter_mut().zip(cfg.channel_of_motor.iter()) {
            if let Some(p) = channel_ports(&cfg.ports.board_bases, usize::from(ch)) {
                *d = Lm628Driver::new(p);
            }
        }
        let mut accel_word = [0u32; MOTORS];
        for (w, &a) in accel_word.iter_mut().zip(cfg.servo.accel_deg_s2.iter()) {
            *w = accel_word_from_deg_s2(a, ts).map_err(|_| ConfigError::OutOfRange {
                field: "servo.accel_deg_s2",
                value: a,
                min: 0.0,
                max: hal_isreg::units::deg_s2_from_accel_word(
                    hal_isreg::lm628::VEL_ACC_MAX_WORD,
                    ts,
                ),
            })?;
        }
        let robot = cfg.robot;
        Ok(Self {
            cfg,
            robot,
            clock,
            drivers,
            adc: AdcDriver::new(cfg.ports.adc_base),
            dio: cfg.ports.dio_base.map(DioDriver::new),
            dio_latch: 0,
            servo_power: false,
            ts,
            one_dof: OneDof::new(&robot),
            filter_proto: filter,
            filters: [filter; 3],
            accel_word,
            started: false,
            mode: Mode::Off,
            motion: Motion::None,
            motion_t_s: 0.0,
            pending_cmd: None,
            pending_mode: Mode::Idle,
            pending: Pending::default(),
            bias: [0.0; 4],
            tare_rot: IDENTITY,
            counts: [0; MOTORS],
            q: [0.0; 5],
            m_deg: [0.0; 5],
            x: [0.0; 3],
            rot: IDENTITY,
            hold_rot: IDENTITY,
            xc_prev: [0.0; 3],
            xc_prev2: [0.0; 3],
            last_raw: [f64::NAN; 4],
            stuck: 0,
            last_tick: None,
            reaction: None,
            motors_off: true,
            motor_on_cycle: 0,
            accel_safe: false,
            fault_bits: 0,
            log: FaultLog::new(),
            rec: StateRecord::default(),
            cycle: 0,
            contact_low: 0,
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
        self.mode
    }

    /// The last cycle's record.
    #[must_use]
    pub const fn record(&self) -> &StateRecord {
        &self.rec
    }

    /// The fault log.
    #[must_use]
    pub const fn fault_log(&self) -> &FaultLog {
        &self.log
    }

    /// Latched fault bits (bit = [`FaultKind`] discriminant).
    #[must_use]
    pub const fn fault_bits(&self) -> u32 {
        self.fault_bits
    }

    /// The force-sensor bias found by the taring: Fx, Fy, Fz (N), Mz (N·m).
    #[must_use]
    pub const fn sensor_bias(&self) -> [f64; 4] {
        self.bias
    }

    /// The LM628 driver of motor `i` (0…4).
    #[must_use]
    pub fn driver(&self, motor: usize) -> Option<&Lm628Driver> {
        self.drivers.get(motor)
    }

    /// `true` once [`Self::startup`] succeeded.
    #[must_use]
    pub const fn is_started(&self) -> bool {
        self.started
    }

    /// The running force controller's configuration of `axis` (impedance, MRAC gains,
    /// reference model), including changes applied by [`Self::set_impedance`] /
    /// [`Self::set_gains`]: in [`Mode::ForceZ1Dof`] only [`Axis::Z`], in
    /// [`Mode::Force3Axis`] every axis; `None` in any other mode.
    #[must_use]
    pub fn axis_config(&self, axis: Axis) -> Option<&mrac::AxisConfig> {
        match &self.motion {
            Motion::Force1 { axis: a, .. } if axis == Axis::Z => Some(a.config()),
            Motion::Force3 { ctl, .. } => Some(ctl.axis(axis).config()),
            _ => None,
        }
    }

    // ------------------------------------------------------------------ start-up

    /// Start-up, exactly the bytes a real program sends through the drivers:
    /// 1. per used channel: read the status (0xFF = no board) → RESET (wait for 0x84/0xC4) →
    ///    `RSTI 0` → PORT12 → MSKI → LPEI (error threshold) → LFIL (position gains) → UDF →
    ///    DFH (home = current position);
    /// 2. LTRJ (acceleration, speed, position 0) on every channel, then STT(s): the motors hold
    ///    home (the acceleration is never reloaded afterwards);
    /// 3. the 8253 counter 0 to mode 2 (cycle timing);
    /// 4. the resolver modules' loss-of-track lines (DIO) must be inactive;
    /// 5. taring: the mean of `tare_samples` JR3 readings becomes the bias;
    /// 6. read back the positions (RDRP) → joints → FK;
    /// 7. the servo-power enable output high (`PortMap::servo_enable_line`, if fitted).
    ///
    /// # Errors
    /// [`StartupError`]; the firmware stays `Off` and may be started again.
    pub fn startup<B: IoBus + ?Sized>(&mut self, bus: &mut B) -> Result<(), StartupError> {
        self.started = false;
        self.mode = Mode::Off;
        self.set_servo_power(bus, false);
        for m in 0..MOTORS {
            let d = self.drivers[m];
            let ch = self.cfg.channel_of_motor[m];
            if d.read_status(bus) == 0xFF {
                return Err(StartupError::BoardMissing {
                    channel: ch,
                    port: d.ports.command,
                });
            }
            let init = InitParams {
                interrupt_mask: self.cfg.servo.interrupt_mask,
                filter: self.cfg.servo.position_gains[m],
                error_threshold: Some((self.cfg.servo.error_threshold_counts, false)),
            };
            let lm = |error| StartupError::Lm628 { channel: ch, error };
            d.init(bus, &init).map_err(lm)?;
            d.dfh(bus).map_err(lm)?;
        }
        for m in 0..MOTORS {
            let ch = self.cfg.channel_of_motor[m];
            let v = velocity_word_from_deg_s(self.cfg.servo.ptp_speed_deg_s[m], self.ts).map_err(
                |e| StartupError::Lm628 {
                    channel: ch,
                    error: DriverError::from(e),
                },
            )?;
            let t = Trajectory::position_move(self.accel_word[m], v, 0);
            self.drivers[m]
                .ltrj(bus, &t)
                .map_err(|error| StartupError::Lm628 { channel: ch, error })?;
        }
        self.start_all(bus)
            .map_err(|(m, error)| StartupError::Lm628 {
                channel: self.cfg.channel_of_motor[m],
                error,
            })?;
        self.motors_on();
        self.clock.init(bus);
        if let Some(dio) = self.dio {
            let lines = dio.read_inputs(bus);
            if let Some(m) = self.loss_of_track(lines) {
                return Err(StartupError::LossOfTrack { motor: m as u8 });
            }
        }
        // read back the home position first (the orientation is needed for the tool weight)
        for m in 0..MOTORS {
            let ch = self.cfg.channel_of_motor[m];
            self.counts[m] = self.drivers[m]
                .read_real_position(bus)
                .map_err(|error| StartupError::Lm628 { channel: ch, error })?;
        }
        self.update_kinematics().map_err(StartupError::Kinematics)?;
        let n = self.cfg.sensor.tare_samples;
        let mut sum = [0.0; 4];
        for _ in 0..n {
            let r =
                read_jr3(bus, &self.adc, &self.cfg.sensor.scaling).map_err(StartupError::Adc)?;
            if let Some(a) = r.saturated.iter().position(|&s| s) {
                return Err(StartupError::TareSaturated { axis: a as u8 });
            }
            for (s, v) in sum.iter_mut().zip([r.fx_n, r.fy_n, r.fz_n, r.mz_nm]) {
                *s += v;
            }
        }
        for (b, s) in self.bias.iter_mut().zip(sum) {
            *b = s / f64::from(n);
        }
        self.tare_rot = self.rot;
        self.hold_rot = self.rot;
        self.xc_prev = self.x;
        self.xc_prev2 = self.x;
        self.filters = [self.filter_proto; 3];
        self.motion = Motion::None;
        self.pending_cmd = None;
        self.pending = Pending::default();
        self.reaction = None;
        self.fault_bits = 0;
        self.log.clear();
        self.cycle = 0;
        self.last_tick = None;
        self.stuck = 0;
        self.last_raw = [f64::NAN; 4];
        self.motor_on_cycle = 0;
        self.accel_safe = true;
        self.mode = Mode::Idle;
        self.started = true;
        self.rec = StateRecord::default();
        self.fill_pose_record();
        self.rec.mode = self.mode.code();
        // everything is initialised: the servo power stages may be energised
        self.set_servo_power(bus, true);
        Ok(())
    }

    // ------------------------------------------------------------------ commands

    fn check_can_command(&self) -> Result<(), CommandError> {
        if !self.started {
            return Err(CommandError::NotStarted);
        }
        if self.mode == Mode::Fault || self.fault_bits != 0 {
            return Err(CommandError::FaultLatched);
        }
        let busy_pending = self.pending_cmd.is_some();
        if busy_pending || !matches!(self.mode, Mode::Idle | Mode::Stopped) {
            return Err(CommandError::Busy);
        }
        Ok(())
    }

    /// Gives a motion or force-control task; it starts at the next cycle. Only accepted in
    /// [`Mode::Idle`] or [`Mode::Stopped`] with no fault latched.
    ///
    /// # Errors
    /// [`CommandError`] (nothing changed).
    pub fn command(&mut self, cmd: Command) -> Result<(), CommandError> {
        self.check_can_command()?;
        let cmd = match cmd {
            Command::JointPtp {
                q_rad,
                speed_fraction,
            } => {
                fraction(speed_fraction)?;
                for &q in &q_rad {
                    finite("q_rad", q)?;
                }
                self.robot
                    .check_joint_limits(&q_rad)
                    .map_err(CommandError::Kinematics)?;
                self.robot
                    .joint_rad_to_motor_deg(&q_rad)
                    .map_err(CommandError::Kinematics)?;
                cmd
            }
            Command::CartesianPtp {
                pose,
                speed_fraction,
            } => {
                fraction(speed_fraction)?;
                let sol = self
                    .robot
                    .ik_nearest(&pose, &self.q)
                    .map_err(CommandError::Kinematics)?;
                self.check_workspace_cmd(pose.position_mm)?;
                // resolved now, against the current joints: a joint move at the boundary
                return self.accept(
                    Command::JointPtp {
                        q_rad: sol.q_rad,
                        speed_fraction,
                    },
                    Mode::CartesianPtp,
                );
            }
            Command::Path(p) => {
                p.validate(self.cfg.limits.max_tcp_speed_mm_s)?;
                self.check_workspace_cmd(p.end_point_mm(self.x))?;
                cmd
            }
            Command::ForceZ1Dof(f) => {
                finite("approach_speed_mm_s", f.approach_speed_mm_s)?;
                if !(f.approach_speed_mm_s >= 0.0
                    && f.approach_speed_mm_s <= self.cfg.limits.max_tcp_speed_mm_s)
                {
                    return Err(CommandError::OutOfRange {
                        field: "approach_speed_mm_s",
                        value: f.approach_speed_mm_s,
                        min: 0.0,
                        max: self.cfg.limits.max_tcp_speed_mm_s,
                    });
                }
                if self.q[1].abs() > 1e-3 {
                    return Err(CommandError::OneDofNeedsJoint2AtZero { q2_rad: self.q[1] });
                }
                AxisController::new(f.axis, 0.0).map_err(CommandError::Controller)?;
                cmd
            }
            Command::Force3Axis(f) => {
                for &v in f.reference_n.iter().chain(f.approach_velocity_mm_s.iter()) {
                    finite("force3", v)?;
                }
                self.check_reference_range("reference_n", f.reference_n)?;
                let speed = libm::sqrt(f.approach_velocity_mm_s.iter().map(|v| v * v).sum());
                if speed > self.cfg.limits.max_tcp_speed_mm_s {
                    return Err(CommandError::OutOfRange {
                        field: "approach_velocity_mm_s",
                        value: speed,
                        min: 0.0,
                        max: self.cfg.limits.max_tcp_speed_mm_s,
                    });
                }
                if !(f.path_delay_s.is_finite() && f.path_delay_s >= 0.0) {
                    return Err(CommandError::OutOfRange {
                        field: "path_delay_s",
                        value: f.path_delay_s,
                        min: 0.0,
                        max: f64::INFINITY,
                    });
                }
                if let Some(p) = f.path {
                    p.validate(self.cfg.limits.max_tcp_speed_mm_s)?;
                }
                for a in &f.axes {
                    AxisController::new(*a, 0.0).map_err(CommandError::Controller)?;
                }
                cmd
            }
            Command::PidForce(p) => {
                finite("reference_z_n", p.reference_z_n)?;
                self.check_reference_range("reference_z_n", [0.0, 0.0, p.reference_z_n])?;
                finite("approach_velocity_mm_s", p.approach_velocity_mm_s)?;
                if !(p.contact_threshold_n.is_finite() && p.contact_threshold_n >= 0.0) {
                    return Err(CommandError::OutOfRange {
                        field: "contact_threshold_n",
                        value: p.contact_threshold_n,
                        min: 0.0,
                        max: f64::INFINITY,
                    });
                }
                if p.approach_velocity_mm_s.abs() > self.cfg.limits.max_tcp_speed_mm_s {
                    return Err(CommandError::OutOfRange {
                        field: "approach_velocity_mm_s",
                        value: p.approach_velocity_mm_s,
                        min: -self.cfg.limits.max_tcp_speed_mm_s,
                        max: self.cfg.limits.max_tcp_speed_mm_s,
                    });
                }
                cmd
            }
        };
        let mode = match cmd {
            Command::JointPtp { .. } => Mode::JointPtp,
            Command::CartesianPtp { .. } => Mode::CartesianPtp,
            Command::Path(_) => Mode::CartesianPath,
            Command::ForceZ1Dof(_) => Mode::ForceZ1Dof,
            Command::Force3Axis(_) => Mode::Force3Axis,
            Command::PidForce(_) => Mode::PidForce,
        };
        self.accept(cmd, mode)
    }

    fn accept(&mut self, cmd: Command, mode: Mode) -> Result<(), CommandError> {
        self.pending_cmd = Some(cmd);
        self.pending_mode = mode;
        Ok(())
    }

    fn check_workspace_cmd(&self, p: [f64; 3]) -> Result<(), CommandError> {
        for k in 0..3 {
            if !(p[k] >= self.cfg.limits.workspace_min_mm[k]
                && p[k] <= self.cfg.limits.workspace_max_mm[k])
            {
                return Err(CommandError::OutsideWorkspace {
                    axis: k as u8,
                    value_mm: p[k],
                });
            }
        }
        Ok(())
    }

    /// A reference force beyond the supervisor's force limit would only end in a protective
    /// stop: it is rejected when given (each component, N).
    fn check_reference_range(
        &self,
        field: &'static str,
        fr_n: [f64; 3],
    ) -> Result<(), CommandError> {
        let lim = self.cfg.limits.force_limit_n;
        match fr_n.iter().find(|f| !(f.abs() <= lim)) {
            Some(&f) => Err(CommandError::OutOfRange {
                field,
                value: f,
                min: -lim,
                max: lim,
            }),
            None => Ok(()),
        }
    }

    fn check_force_mode(&self) -> Result<(), CommandError> {
        if !self.started {
            return Err(CommandError::NotStarted);
        }
        let pending_force = matches!(
            self.pending_cmd,
            Some(Command::ForceZ1Dof(_) | Command::Force3Axis(_) | Command::PidForce(_))
        );
        if self.mode.is_force() || pending_force {
            Ok(())
        } else {
            Err(CommandError::WrongMode)
        }
    }

    /// Changes the reference force online (Fig. 5.4: 10 → 5 → 12 N), base axes (force the tool
    /// exerts on the environment), N. In [`Mode::ForceZ1Dof`] the pressing force is
    /// `−fr_n[2]`; in [`Mode::PidForce`] only `fr_n[2]` is used. Applied at the next cycle; the
    /// reference model shifts so the force moves along its course without a jump.
    ///
    /// # Errors
    /// [`CommandError::WrongMode`] outside force control, [`CommandError::NonFinite`].
    pub fn set_force_reference_n(&mut self, fr_n: [f64; 3]) -> Result<(), CommandError> {
        self.check_force_mode()?;
        for &f in &fr_n {
            finite("force_reference_n", f)?;
        }
        self.check_reference_range("force_reference_n", fr_n)?;
        self.pending.force_ref = Some(fr_n);
        self.pending.any = true;
        Ok(())
    }

    /// Changes the impedance M, B, K of one axis online (bumpless). In [`Mode::ForceZ1Dof`]
    /// use [`Axis::Z`]. Along a force-control path, x and y change the lateral impedance.
    ///
    /// # Errors
    /// [`CommandError::WrongMode`] outside force control.
    pub fn set_impedance(
        &mut self,
        axis: Axis,
        params: ImpedanceParams,
    ) -> Result<(), CommandError> {
        self.check_force_mode()?;
        self.pending.impedance[axis as usize] = Some(params);
        self.pending.any = true;
        Ok(())
    }

    /// Changes the MRAC configuration (gains, reference model) of one axis online; the
    /// adaptive integrals are kept, so `XC` does not jump.
    ///
    /// # Errors
    /// [`CommandError::WrongMode`] outside force control.
    pub fn set_gains(&mut self, axis: Axis, mrac: MracConfig) -> Result<(), CommandError> {
        self.check_force_mode()?;
        self.pending.gains[axis as usize] = Some(mrac);
        self.pending.any = true;
        Ok(())
    }

    /// Requests a stop at the next cycle (no fault): every channel gets the LTRJ stop bit
    /// (smooth, abrupt or motor off) and STT; the mode becomes [`Mode::Stopped`], which
    /// accepts new commands. Before start-up it does nothing.
    pub fn request_stop(&mut self, kind: StopKind) {
        if self.started {
            self.pending.stop = Some(kind);
            self.pending.any = true;
            self.pending_cmd = None;
        }
    }

    /// Clears latched faults at the next cycle: `RSTI 0` on every channel (status flags), the
    /// motors hold their current positions again, the servo-power enable is raised again, the
    /// mode becomes [`Mode::Idle`]. A fault
    /// whose cause persists is detected again in that cycle.
    ///
    /// # Errors
    /// [`CommandError::NotStarted`].
    pub fn clear_faults(&mut self) -> Result<(), CommandError> {
        if !self.started {
            return Err(CommandError::NotStarted);
        }
        self.pending.clear_faults = true;
        self.pending.any = true;
        Ok(())
    }
}

/// Why a cycle step could not go on (the reaction has been applied).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Halt;

impl<K: CycleClock> Firmware<K> {
    // ------------------------------------------------------------------ the cycle

    /// One control cycle, exactly ARCHITECTURE.md's data flow:
    /// 1. latch the 8253; apply pending commands at the cycle boundary;
    /// 2. read the JR3 through the A/D driver → tare, sign, tool gravity compensation
    ///    (sensor sanity: saturation, non-finite, stuck; force limit);
    /// 3. 3rd-order Butterworth per axis;
    /// 4. the mode: per-axis MRAC + impedance → `XC`; `ΔXC/Δt` (+ position feedback,
    ///    orientation hold) → `dq = (JᵀJ)⁻¹Jᵀdu` by LU → motor rates → 16.16 velocity words
    ///    (or position targets) → LTRJ on every channel, then STT (all channels in one sample);
    /// 5. read back RDRP → motor angles → joint angles → FK for the next cycle; status bytes
    ///    (position error, command error, motor off), the resolver loss-of-track lines, joint
    ///    limits and workspace;
    /// 6. latch the 8253 again: the compute time goes into the record (overrun check).
    ///
    /// Any fault applies its reaction within this cycle (see [`FaultKind`]). Before a
    /// successful [`Self::startup`] it does nothing and returns the empty record.
    pub fn cycle<B: IoBus + ?Sized>(&mut self, bus: &mut B) -> &StateRecord {
        if !self.started {
            return &self.rec;
        }
        let t0 = self.clock.read(bus);
        let period_ticks = self
            .last_tick
            .map_or(0, |p| self.clock.elapsed_ticks(p, t0));
        self.last_tick = Some(t0);
        let dt = self.cfg.cycle_period_s;
        let time_s = self.cycle as f64 * dt;
        // per-cycle fields restart; the controller arrays keep their last values unless the
        // mode overwrites them (updated in place: no copy of the whole record)
        let r = &mut self.rec;
        r.time_s = time_s;
        r.cycle = self.cycle;
        r.period_measured_s = f64::from(period_ticks) / self.clock.tick_hz();
        r.force_raw_n = [0.0; 4];
        r.force_n = [0.0; 4];
        r.motor_rate_cmd_deg_s = [0.0; 5];
        r.velocity_word = [0; 5];
        r.lm628_status = [0; 5];
        r.new_fault_bits = 0;
        r.flags = 0;
        r.dio_inputs = 0;

        self.apply_pending(bus);
        // 1–3: force sensor
        let sensed = self.sense(bus);
        if sensed.is_ok() && self.reaction.is_none() {
            // 4: the mode
            let _ = self.run_mode(bus);
        }
        // 5: read back and supervise
        self.read_back(bus);
        // 6: timing
        let t1 = self.clock.read(bus);
        let ticks = self.clock.elapsed_ticks(t0, t1);
        let compute_s = f64::from(ticks) / self.clock.tick_hz();
        self.rec.compute_ticks = ticks;
        self.rec.compute_time_s = compute_s;
        let budget = self.cfg.limits.overrun_budget_s.unwrap_or(dt);
        if compute_s > budget {
            self.fault(bus, FaultKind::CycleOverrun, compute_s);
        }
        self.motion_t_s += dt;
        self.cycle = self.cycle.wrapping_add(1);
        self.rec.mode = self.mode.code();
        self.rec.fault_bits = self.fault_bits;
        self.rec.faults_total = self.log.total();
        if self.motors_off {
            self.rec.flags |= flags::MOTORS_OFF;
        }
        if self.cfg.ports.servo_enable_line.is_some() && !self.servo_power {
            self.rec.flags |= flags::SERVO_POWER_OFF;
        }
        &self.rec
    }

    /// Whether the servo-power enable output is high (`false` when not fitted).
    #[must_use]
    pub const fn servo_power_enabled(&self) -> bool {
        self.servo_power
    }

    // ------------------------------------------------------------------ boundary

    fn apply_pending<B: IoBus + ?Sized>(&mut self, bus: &mut B) {
        if !self.pending.any && self.pending_cmd.is_none() {
            return;
        }
        self.pending.any = false;
        if core::mem::take(&mut self.pending.clear_faults)
            && (self.mode == Mode::Fault || self.fault_bits != 0)
        {
            for d in &self.drivers {
                let _ = d.rsti(bus, 0);
            }
            self.fault_bits = 0;
            self.reaction = None;
            self.stuck = 0;
            self.hold_here(bus);
            // the chips hold the current position again: power back on (explicit clear only)
            self.set_servo_power(bus, true);
            self.mode = Mode::Idle;
        }
        if let Some(kind) = self.pending.stop.take() {
            self.pending_cmd = None;
            self.issue_stop(bus, kind);
            if self.mode != Mode::Fault {
                self.mode = Mode::Stopped;
            }
            self.motion = Motion::None;
        }
        if let Some(cmd) = self.pending_cmd.take() {
            if self.mode == Mode::Fault {
                return;
            }
            self.start_command(bus, cmd);
        }
        let fr = self.pending.force_ref.take();
        let imp = core::mem::take(&mut self.pending.impedance);
        let gains = core::mem::take(&mut self.pending.gains);
        match &mut self.motion {
            Motion::Force1 { axis, .. } => {
                if let Some(fr) = fr {
                    let _ = axis.set_reference_force_n(-fr[2]);
                }
                if let Some(p) = imp[2] {
                    axis.set_impedance(p);
                }
                if let Some(g) = gains[2] {
                    axis.set_mrac(g);
                }
            }
            Motion::Force3 { ctl, .. } => {
                for (k, axis) in [Axis::X, Axis::Y, Axis::Z].into_iter().enumerate() {
                    if let Some(fr) = fr {
                        let _ = ctl.axis_mut(axis).set_reference_force_n(fr[k]);
                    }
                    if let Some(p) = imp[k] {
                        ctl.set_impedance(axis, p);
                    }
                    if let Some(g) = gains[k] {
                        ctl.axis_mut(axis).set_mrac(g);
                    }
                }
            }
            Motion::Pid { cmd, .. } => {
                if let Some(fr) = fr {
                    cmd.reference_z_n = fr[2];
                }
            }
            _ => {}
        }
    }

    fn start_command<B: IoBus + ?Sized>(&mut self, bus: &mut B, cmd: Command) {
        self.motion_t_s = 0.0;
        self.hold_rot = self.rot;
        self.xc_prev = self.x;
        self.xc_prev2 = self.x;
        let force_mode = matches!(
            cmd,
            Command::ForceZ1Dof(_) | Command::Force3Axis(_) | Command::PidForce(_)
        );
        if self.load_gains(bus, force_mode).is_err() {
            return;
        }
        match cmd {
            Command::JointPtp {
                q_rad,
                speed_fraction,
            } => {
                self.start_ptp(bus, q_rad, speed_fraction);
            }
            // resolved to a joint move when it was given
            Command::CartesianPtp { .. } => {}
            Command::Path(p) => {
                let run = PathRun::new(p, self.x, self.cfg.path.accel_mm_s2);
                self.motion = Motion::Path {
                    run,
                    end_mm: p.end_point_mm(self.x),
                };
                self.mode = Mode::CartesianPath;
            }
            Command::ForceZ1Dof(f) => self.start_force1(bus, f),
            Command::Force3Axis(f) => self.start_force3(f),
            Command::PidForce(p) => {
                self.motion = Motion::Pid {
                    pid: PidForceController::new(p.gains),
                    cmd: p,
                    ramp_z0: self.x[2],
                    hold_xy: [self.x[0], self.x[1]],
                    ramp_stopped_at: None,
                };
                self.rec.force_ref_n = [0.0, 0.0, p.reference_z_n];
                self.mode = Mode::PidForce;
            }
        }
    }

    /// LFIL + UDF with the position or force gains on every channel.
    fn load_gains<B: IoBus + ?Sized>(&mut self, bus: &mut B, force: bool) -> Result<(), Halt> {
        for m in 0..MOTORS {
            let g: FilterParams = if force {
                self.cfg.servo.force_gains[m]
            } else {
                self.cfg.servo.position_gains[m]
            };
            let d = self.drivers[m];
            if d.lfil(bus, &g).and_then(|()| d.udf(bus)).is_err() {
                self.fault(
                    bus,
                    FaultKind::BusTimeout,
                    f64::from(self.cfg.channel_of_motor[m]),
                );
                return Err(Halt);
            }
        }
        Ok(())
    }

    fn start_ptp<B: IoBus + ?Sized>(&mut self, bus: &mut B, q: [f64; 5], speed_fraction: f64) {
        let Ok(m) = self.robot.joint_rad_to_motor_deg(&q) else {
            self.fault(bus, FaultKind::Kinematics, 0.0);
            return;
        };
        let mut target = [0i32; MOTORS];
        for i in 0..MOTORS {
            match deg_to_counts(m[i]) {
                Ok(c) => target[i] = c,
                Err(_) => {
                    self.fault(bus, FaultKind::Kinematics, m[i]);
                    return;
                }
            }
        }
        // scale the cruise speeds by distance so that all motors arrive together
        let mut dur_max = 0.0f64;
        for i in 0..MOTORS {
            let dist = counts_to_deg(target[i].wrapping_sub(self.counts[i])).abs();
            dur_max = dur_max.max(dist / (self.cfg.servo.ptp_speed_deg_s[i] * speed_fraction));
        }
        for i in 0..MOTORS {
            let dist = counts_to_deg(target[i].wrapping_sub(self.counts[i])).abs();
            let v = if dur_max > 0.0 { dist / dur_max } else { 0.0 };
            let v = v.max(1e-3);
            let w = velocity_word_from_deg_s(v, self.ts).unwrap_or(1).max(1);
            let t = Trajectory {
                mode: TrajMode::Position,
                stop: None,
                accel: self.accel_load(i),
                velocity: Some(Load::absolute(w)),
                position: Some(Load::absolute(target[i])),
            };
            if self.drivers[i].ltrj(bus, &t).is_err() {
                self.fault(
                    bus,
                    FaultKind::BusTimeout,
                    f64::from(self.cfg.channel_of_motor[i]),
                );
                return;
            }
            self.rec.motor_target_deg[i] = m[i];
        }
        if let Err((i, _)) = self.start_all(bus) {
            self.fault(
                bus,
                FaultKind::BusTimeout,
                f64::from(self.cfg.channel_of_motor[i]),
            );
            return;
        }
        self.motors_on();
        self.accel_safe = false;
        self.motion = Motion::Ptp {
            target_counts: target,
        };
        self.mode = self.pending_mode_or(Mode::JointPtp);
    }

    fn pending_mode_or(&self, m: Mode) -> Mode {
        if matches!(self.pending_mode, Mode::CartesianPtp | Mode::JointPtp) {
            self.pending_mode
        } else {
            m
        }
    }

    fn start_force1<B: IoBus + ?Sized>(&mut self, bus: &mut B, f: Force1Dof) {
        let Ok(x0) = self.one_dof.q_rad_to_x_mm(self.q[2]) else {
            self.fault(bus, FaultKind::Kinematics, 0.0);
            return;
        };
        let mut cfg = f.axis;
        cfg.force_filter = Iir::identity();
        let Ok(axis) = AxisController::new(cfg, x0) else {
            self.fault(bus, FaultKind::Controller, 0.0);
            return;
        };
        // joint 3's channel gets its cruise speed once; each cycle then loads only the target
        let v =
            velocity_word_from_deg_s(self.cfg.servo.ptp_speed_deg_s[MOTOR3], self.ts).unwrap_or(1);
        let t = Trajectory {
            mode: TrajMode::Position,
            stop: None,
            accel: self.accel_load(MOTOR3),
            velocity: Some(Load::absolute(v)),
            position: Some(Load::absolute(self.counts[MOTOR3])),
        };
        self.accel_safe = false;
        if self.drivers[MOTOR3]
            .ltrj(bus, &t)
            .and_then(|()| self.drivers[MOTOR3].stt(bus))
            .is_err()
        {
            self.fault(
                bus,
                FaultKind::BusTimeout,
                f64::from(self.cfg.channel_of_motor[MOTOR3]),
            );
            return;
        }
        self.motion = Motion::Force1 {
            axis,
            x0_mm: x0,
            speed_mm_s: f.approach_speed_mm_s,
        };
        self.xc_prev = [0.0, 0.0, x0];
        self.mode = Mode::ForceZ1Dof;
    }

    fn start_force3(&mut self, f: Force3Axis) {
        let mut axes_cfg = f.axes;
        for (k, c) in axes_cfg.iter_mut().enumerate() {
            c.force_filter = Iir::identity();
            c.reference_force_n = f.reference_n[k];
            if f.path.is_some() && k < 2 {
                c.adaptation = AdaptationMode::Off;
            }
        }
        let lateral = match f.path {
            None => LateralLaw::Adaptive,
            Some(_) => LateralLaw::PathImpedance {
                impedance: f.lateral_impedance,
                method: Discretisation::Euler,
            },
        };
        let Ok(ctl) = CartesianForceController::with_lateral_law(
            axes_cfg,
            self.x,
            CartesianContact::CommonZ,
            lateral,
        ) else {
            return;
        };
        self.motion = Motion::Force3 {
            ctl,
            ramp: Ramp {
                x0: self.x,
                v: f.approach_velocity_mm_s,
            },
            path: f.path,
            path_delay_s: f.path_delay_s,
            contact_since_s: None,
            run: None,
        };
        self.rec.force_ref_n = f.reference_n;
        self.mode = Mode::Force3Axis;
    }

    // ------------------------------------------------------------------ sensing

    /// Steps 1–3: JR3 → tare/sign/gravity → sanity → Butterworth.
    fn sense<B: IoBus + ?Sized>(&mut self, bus: &mut B) -> Result<(), Halt> {
        let r = match read_jr3(bus, &self.adc, &self.cfg.sensor.scaling) {
            Ok(r) => r,
            Err(e) => {
                let ch = match e {
                    AdcError::InvalidChannel(c) => f64::from(c),
                    AdcError::BusyTimeout { .. } => -1.0,
                };
                self.fault(bus, FaultKind::SensorTimeout, ch);
                return Err(Halt);
            }
        };
        let raw = [r.fx_n, r.fy_n, r.fz_n, r.mz_nm];
        self.rec.force_raw_n = raw;
        if let Some(a) = r.saturated.iter().position(|&s| s) {
            self.fault(bus, FaultKind::SensorSaturated, a as f64);
            return Err(Halt);
        }
        let f = self.process_force(raw);
        self.rec.force_n = f;
        if let Some(a) = f.iter().position(|v| !v.is_finite()) {
            self.fault(bus, FaultKind::SensorNonFinite, a as f64);
            return Err(Halt);
        }
        if let Some(a) = f[..3]
            .iter()
            .position(|v| v.abs() > self.cfg.limits.force_limit_n)
        {
            self.fault(bus, FaultKind::ForceLimit, f[a]);
            return Err(Halt);
        }
        let same = raw
            .iter()
            .zip(self.last_raw.iter())
            .all(|(a, b)| a.to_bits() == b.to_bits());
        self.last_raw = raw;
        self.stuck = if same && self.mode.is_force() {
            self.stuck.saturating_add(1)
        } else {
            0
        };
        let n = self.cfg.limits.stuck_cycles;
        if n > 0 && self.stuck >= n {
            self.fault(bus, FaultKind::SensorStuck, f64::from(self.stuck));
            return Err(Halt);
        }
        for k in 0..3 {
            self.rec.force_filtered_n[k] = self.filters[k].step(f[k]);
        }
        Ok(())
    }

    /// Tare, per-axis sign, tool gravity compensation and the rotation into base axes.
    /// Non-finite input stays non-finite (the caller's sanity check sees it).
    pub(crate) fn process_force(&self, raw: [f64; 4]) -> [f64; 4] {
        let s = &self.cfg.sensor;
        let mut f = [0.0; 4];
        for k in 0..3 {
            f[k] = s.sign[k] * (raw[k] - self.bias[k]);
        }
        f[3] = raw[3] - self.bias[3];
        if s.frame == SensorFrame::Flange {
            let g_now = self.gravity_reading(&self.rot);
            let g_tare = self.gravity_reading(&self.tare_rot);
            for k in 0..4 {
                f[k] -= g_now[k] - g_tare[k];
            }
            let r = &self.rot;
            let b = [
                r[0][0] * f[0] + r[0][1] * f[1] + r[0][2] * f[2],
                r[1][0] * f[0] + r[1][1] * f[1] + r[1][2] * f[2],
                r[2][0] * f[0] + r[2][1] * f[1] + r[2][2] * f[2],
            ];
            f[..3].copy_from_slice(&b);
        }
        f
    }

    /// What the tool weight alone reads on the sensor at flange orientation `r` (sensor axes,
    /// "force on the environment" convention: the weight pushes along base −z):
    /// `f = Rᵀ (0, 0, −m g)`, `Mz = (c × f)_z / 1000` (N·m, CoG `c` in mm).
    pub(crate) fn gravity_reading(&self, r: &Rot) -> [f64; 4] {
        let s = &self.cfg.sensor;
        let w = -s.tool_mass_kg * s.gravity_m_s2;
        let fs = [r[2][0] * w, r[2][1] * w, r[2][2] * w];
        let c = s.tool_cog_mm;
        [fs[0], fs[1], fs[2], (c[0] * fs[1] - c[1] * fs[0]) * 1e-3]
    }

    // ------------------------------------------------------------------ modes

    fn run_mode<B: IoBus + ?Sized>(&mut self, bus: &mut B) -> Result<(), Halt> {
        let dt = self.cfg.cycle_period_s;
        let t = self.motion_t_s;
        match self.motion {
            Motion::None => Ok(()),
            Motion::Ptp { target_counts } => {
                let tol = i64::from(self.cfg.servo.ptp_done_tolerance_counts);
                let done = target_counts
                    .iter()
                    .zip(self.counts.iter())
                    .all(|(&a, &b)| (i64::from(a) - i64::from(b)).abs() <= tol);
                if done {
                    self.accel_safe = true;
                    self.rec.flags |= flags::MOTION_DONE;
                    self.motion = Motion::None;
                    self.mode = Mode::Idle;
                }
                Ok(())
            }
            Motion::Path { run, end_mm } => {
                let xc = run.point_at(t + dt);
                self.rec.x_desired_mm = xc;
                self.rec.xc_mm = xc;
                let err = dist(self.x, end_mm);
                if t >= run.duration_s()
                    && (err < PATH_DONE_MM || t >= run.duration_s() + PATH_SETTLE_S)
                {
                    self.send_zero_velocity(bus)?;
                    self.rec.flags |= flags::MOTION_DONE;
                    self.motion = Motion::None;
                    self.mode = Mode::Idle;
                    return Ok(());
                }
                self.velocity_output(bus, xc)
            }
            // the force states are stepped in place (no copy of the ~4 KB controller state)
            Motion::Force1 { .. } => {
                let force = -self.rec.force_filtered_n[2];
                let Motion::Force1 {
                    axis,
                    x0_mm,
                    speed_mm_s,
                } = &mut self.motion
                else {
                    return Ok(());
                };
                let xd = *x0_mm + *speed_mm_s * (t + dt);
                let s = axis.step_tracking(force, xd, dt);
                self.record_axis(2, &s, xd);
                if s.rejected {
                    self.fault(bus, FaultKind::Controller, f64::from(s.faults.0));
                    return Err(Halt);
                }
                if s.in_contact {
                    self.rec.flags |= flags::CONTACT_Z;
                }
                self.position_output_1dof(bus, s.xc_mm)
            }
            Motion::Force3 { .. } => {
                let ff = self.rec.force_filtered_n;
                let accel = self.cfg.path.accel_mm_s2;
                let Motion::Force3 {
                    ctl,
                    ramp,
                    path,
                    path_delay_s,
                    contact_since_s,
                    run,
                } = &mut self.motion
                else {
                    return Ok(());
                };
                let xd = ramp.at(t + dt);
                // §5.2 law (mrac): z adaptive; x, y adaptive with z's contact, or along a
                // path the impedance around the path point (held at the first contact)
                let s = ctl.step_along_path(ff, xd, dt, |hold| {
                    // first called in the cycle of the first contact
                    let t0 = *contact_since_s.get_or_insert(t);
                    let p = (*path)?;
                    if run.is_none() && t - t0 >= *path_delay_s {
                        *run = Some((PathRun::new(p, [hold[0], hold[1], xd[2]], accel), t));
                    }
                    let (r, t_start) = (*run)?;
                    let point = r.point_at(t - t_start + dt);
                    Some([point[0], point[1]])
                });
                let contact = s.axes[2].in_contact;
                if contact && contact_since_s.is_none() {
                    *contact_since_s = Some(t);
                }
                let armed = contact_since_s.is_some_and(|t0| t - t0 >= CONTACT_LOSS_ARM_S);
                let path_running = run.is_some();
                let states = s.axes;
                let xc = s.xc_mm();
                // the record shows the lateral base point along a path, else the ramp
                let xd = match path {
                    Some(_) => [states[0].x_desired_mm, states[1].x_desired_mm, xd[2]],
                    None => xd,
                };
                if path_running {
                    self.rec.flags |= flags::PATH_RUNNING;
                }
                for k in 0..3 {
                    self.record_axis(k, &states[k], xd[k]);
                    self.rec.xc_mm[k] = xc[k];
                }
                if s.rejected() {
                    let bits = states.iter().fold(0u32, |a, s| a | u32::from(s.faults.0));
                    self.fault(bus, FaultKind::Controller, f64::from(bits));
                    return Err(Halt);
                }
                if contact {
                    self.rec.flags |= flags::CONTACT_X | flags::CONTACT_Y | flags::CONTACT_Z;
                }
                let l = &self.cfg.limits;
                self.contact_low = if armed && ff[2].abs() < l.contact_loss_n {
                    self.contact_low.saturating_add(1)
                } else {
                    0
                };
                if l.contact_loss_cycles > 0 && self.contact_low >= l.contact_loss_cycles {
                    self.fault(bus, FaultKind::ContactLost, ff[2]);
                    return Err(Halt);
                }
                self.velocity_output(bus, xc)
            }
            Motion::Pid {
                mut pid,
                cmd,
                ramp_z0,
                hold_xy,
                mut ramp_stopped_at,
            } => {
                let fz = self.rec.force_filtered_n[2];
                if ramp_stopped_at.is_none() && fz.abs() > cmd.contact_threshold_n {
                    ramp_stopped_at = Some(t);
                }
                let t_ramp = ramp_stopped_at.unwrap_or(t + dt);
                let zd = ramp_z0 + cmd.approach_velocity_mm_s * t_ramp;
                let xp = if ramp_stopped_at.is_some() {
                    match pid.step(cmd.reference_z_n, fz, dt) {
                        Ok(v) => v,
                        Err(_) => {
                            self.fault(bus, FaultKind::Controller, 0.0);
                            return Err(Halt);
                        }
                    }
                } else {
                    0.0
                };
                self.motion = Motion::Pid {
                    pid,
                    cmd,
                    ramp_z0,
                    hold_xy,
                    ramp_stopped_at,
                };
                let xc = [hold_xy[0], hold_xy[1], zd + xp];
                self.rec.x_desired_mm = [hold_xy[0], hold_xy[1], zd];
                self.rec.xc_mm = xc;
                self.rec.x_ref_mm = [hold_xy[0], hold_xy[1], zd];
                self.rec.force_ref_n = [0.0, 0.0, cmd.reference_z_n];
                self.rec.e_n = [0.0, 0.0, cmd.reference_z_n - fz];
                if ramp_stopped_at.is_some() {
                    self.rec.flags |= flags::CONTACT_Z;
                }
                self.velocity_output(bus, xc)
            }
        }
    }

    fn record_axis(&mut self, k: usize, s: &AxisState, xd: f64) {
        let r = &mut self.rec;
        r.x_desired_mm[k] = xd;
        r.xc_mm[k] = s.xc_mm;
        r.x_ref_mm[k] = s.x_ref_mm;
        r.force_ref_n[k] = s.reference_force_n;
        r.e_n[k] = s.e_n;
        r.em_n[k] = s.em_n;
        r.f_mm[k] = s.f_mm;
        r.kp_mm_per_n[k] = s.kp_mm_per_n;
        r.kd_mm_s_per_n[k] = s.kd_mm_s_per_n;
    }

    /// Steps 4–5 of the velocity modes: `du` → LU pseudo-inverse → motor rates → velocity
    /// words → LTRJ on every channel, then STT.
    fn velocity_output<B: IoBus + ?Sized>(
        &mut self,
        bus: &mut B,
        xc: [f64; 3],
    ) -> Result<(), Halt> {
        let dt = self.cfg.cycle_period_s;
        for k in 0..3 {
            if !xc[k].is_finite() {
                self.fault(bus, FaultKind::Controller, k as f64);
                return Err(Halt);
            }
            if !(xc[k] >= self.cfg.limits.workspace_min_mm[k]
                && xc[k] <= self.cfg.limits.workspace_max_mm[k])
            {
                self.fault(bus, FaultKind::Workspace, xc[k]);
                return Err(Halt);
            }
        }
        let kx = self.cfg.path.position_gain_per_s;
        let mut du = [0.0; 6];
        for k in 0..3 {
            // the read-back `x` was taken one period before the start of this command's
            // interval: compare it with the target for that instant (XC two cycles back)
            du[k] = (xc[k] - self.xc_prev[k]) / dt + kx * (self.xc_prev2[k] - self.x[k]);
        }
        let w = orientation_error(&self.hold_rot, &self.rot);
        for k in 0..3 {
            du[3 + k] = self.cfg.path.orientation_gain_per_s * w[k];
        }
        let speed = libm::sqrt(du[0] * du[0] + du[1] * du[1] + du[2] * du[2]);
        if speed > self.cfg.limits.max_tcp_speed_mm_s {
            self.fault(bus, FaultKind::SpeedLimit, speed);
            return Err(Halt);
        }
        let step = match self
            .robot
            .resolve_velocity(&self.q, &du, &self.cfg.path.velocity)
        {
            Ok(s) => s,
            Err(_) => {
                self.fault(bus, FaultKind::Kinematics, 0.0);
                return Err(Halt);
            }
        };
        self.rec.manipulability = step.manipulability;
        if matches!(step.solver, Solver::DampedLeastSquares { .. }) {
            self.rec.flags |= flags::DAMPED;
        }
        // the read-back q is one period old and this command acts for one more period
        let mut q_next = self.q;
        for (qn, dq) in q_next.iter_mut().zip(step.dq_rad_s.iter()) {
            *qn += 2.0 * dq * dt;
        }
        if !self.robot.within_limits(&q_next) {
            let j = first_violation(&self.robot, &q_next);
            self.fault(bus, FaultKind::JointLimit, j);
            return Err(Halt);
        }
        let mut words = [(0u32, true); MOTORS];
        for i in 0..MOTORS {
            let rate = step.motor_rates_deg_s[i];
            if !(rate.abs() <= self.cfg.limits.max_motor_speed_deg_s[i]) {
                self.fault(bus, FaultKind::SpeedLimit, rate);
                return Err(Halt);
            }
            match signed_velocity_from_deg_s(rate, self.ts) {
                Ok(w) => words[i] = w,
                Err(_) => {
                    self.fault(bus, FaultKind::SpeedLimit, rate);
                    return Err(Halt);
                }
            }
        }
        for i in 0..MOTORS {
            let (w, fwd) = words[i];
            let mut t = Trajectory::velocity(w, fwd);
            t.accel = self.accel_load(i);
            if self.drivers[i].ltrj(bus, &t).is_err() {
                self.fault(
                    bus,
                    FaultKind::BusTimeout,
                    f64::from(self.cfg.channel_of_motor[i]),
                );
                return Err(Halt);
            }
            self.rec.velocity_word[i] = w;
            self.rec.motor_rate_cmd_deg_s[i] = step.motor_rates_deg_s[i];
        }
        if let Err((i, _)) = self.start_all(bus) {
            self.fault(
                bus,
                FaultKind::BusTimeout,
                f64::from(self.cfg.channel_of_motor[i]),
            );
            return Err(Halt);
        }
        self.motors_on();
        self.accel_safe = false;
        self.xc_prev2 = self.xc_prev;
        self.xc_prev = xc;
        Ok(())
    }

    fn send_zero_velocity<B: IoBus + ?Sized>(&mut self, bus: &mut B) -> Result<(), Halt> {
        for i in 0..MOTORS {
            if self.drivers[i]
                .ltrj(bus, &Trajectory::velocity(0, true))
                .is_err()
            {
                self.fault(
                    bus,
                    FaultKind::BusTimeout,
                    f64::from(self.cfg.channel_of_motor[i]),
                );
                return Err(Halt);
            }
        }
        if let Err((i, _)) = self.start_all(bus) {
            self.fault(
                bus,
                FaultKind::BusTimeout,
                f64::from(self.cfg.channel_of_motor[i]),
            );
            return Err(Halt);
        }
        Ok(())
    }

    /// §5.1 output: `XC` → (4.1) `q3` → corrected (4.2) motor angle → LTRJ position + STT on
    /// joint 3's channel only.
    fn position_output_1dof<B: IoBus + ?Sized>(
        &mut self,
        bus: &mut B,
        xc: f64,
    ) -> Result<(), Halt> {
        let dt = self.cfg.cycle_period_s;
        let speed = (xc - self.xc_prev[2]).abs() / dt;
        if !(speed <= self.cfg.limits.max_tcp_speed_mm_s) {
            self.fault(bus, FaultKind::SpeedLimit, speed);
            return Err(Halt);
        }
        let m_rad = match self.one_dof.x_mm_to_q_rad(xc).and_then(|q3| {
            let mut q = self.q;
            q[2] = q3;
            if self.robot.within_limits(&q) {
                self.one_dof.q_rad_to_motor_rad(q3)
            } else {
                Err(kinematics::KinematicsError::NoSolutionWithinLimits)
            }
        }) {
            Ok(m) => m,
            Err(kinematics::KinematicsError::NoSolutionWithinLimits) => {
                self.fault(bus, FaultKind::JointLimit, 3.0);
                return Err(Halt);
            }
            Err(_) => {
                self.fault(bus, FaultKind::Kinematics, xc);
                return Err(Halt);
            }
        };
        let m_deg = m_rad * DEG_PER_RAD;
        let Ok(target) = deg_to_counts(m_deg) else {
            self.fault(bus, FaultKind::Kinematics, m_deg);
            return Err(Halt);
        };
        let t = Trajectory {
            mode: TrajMode::Position,
            stop: None,
            accel: None,
            velocity: None,
            position: Some(Load::absolute(target)),
        };
        let d = self.drivers[MOTOR3];
        if d.ltrj(bus, &t).and_then(|()| d.stt(bus)).is_err() {
            self.fault(
                bus,
                FaultKind::BusTimeout,
                f64::from(self.cfg.channel_of_motor[MOTOR3]),
            );
            return Err(Halt);
        }
        self.rec.motor_target_deg = self.m_deg;
        self.rec.motor_target_deg[MOTOR3] = m_deg;
        self.xc_prev[2] = xc;
        self.motors_on();
        Ok(())
    }

    // ------------------------------------------------------------------ read-back

    /// Step 5: RDRP → motor → joint → FK; status bytes; loss of track; limits.
    fn read_back<B: IoBus + ?Sized>(&mut self, bus: &mut B) {
        for m in 0..MOTORS {
            match self.drivers[m].read_real_position(bus) {
                Ok(c) => self.counts[m] = c,
                Err(_) => {
                    self.fault(
                        bus,
                        FaultKind::BusTimeout,
                        f64::from(self.cfg.channel_of_motor[m]),
                    );
                }
            }
        }
        if self.update_kinematics().is_err() {
            self.fault(bus, FaultKind::Kinematics, 0.0);
        }
        self.fill_pose_record();
        for m in 0..MOTORS {
            let s = self.drivers[m].read_status(bus);
            self.rec.lm628_status[m] = u32::from(s);
            let motor = (m + 1) as f64;
            if s & status::POSITION_ERROR != 0 {
                self.fault(bus, FaultKind::PositionError, motor);
            }
            if s & status::COMMAND_ERROR != 0 {
                self.fault(bus, FaultKind::CommandError, motor);
            }
            // an STT takes effect at the chip's next sample: judge from the cycle after it
            let settled = self.cycle > self.motor_on_cycle;
            if s & status::MOTOR_OFF != 0 && !self.motors_off && settled && s != 0xFF {
                self.fault(bus, FaultKind::UnexpectedMotorOff, motor);
            }
        }
        if let Some(dio) = self.dio {
            // a line reads input OR latch: the firmware's own outputs (the servo-power
            // enable) are masked out of the recorded inputs
            let lines = dio.read_inputs(bus) & !self.dio_latch;
            self.rec.dio_inputs = lines;
            if let Some(m) = self.loss_of_track(lines) {
                self.fault(bus, FaultKind::LossOfTrack, (m + 1) as f64);
            }
        }
        if !self.robot.within_limits(&self.q) {
            let j = first_violation(&self.robot, &self.q);
            self.fault(bus, FaultKind::JointLimit, j);
        }
        for k in 0..3 {
            if !(self.x[k] >= self.cfg.limits.workspace_min_mm[k]
                && self.x[k] <= self.cfg.limits.workspace_max_mm[k])
            {
                self.fault(bus, FaultKind::Workspace, self.x[k]);
                break;
            }
        }
    }

    fn update_kinematics(&mut self) -> Result<(), kinematics::KinematicsError> {
        for m in 0..MOTORS {
            self.m_deg[m] = counts_to_deg(self.counts[m]);
        }
        let q = self.robot.motor_deg_to_joint_rad(&self.m_deg)?;
        let fr = self.robot.fk_frame(&q)?;
        self.q = q;
        for k in 0..3 {
            self.x[k] = fr.position_mm[k];
            for j in 0..3 {
                self.rot[k][j] = fr.rotation[(k, j)];
            }
        }
        Ok(())
    }

    fn fill_pose_record(&mut self) {
        self.rec.q_rad = self.q;
        self.rec.motor_deg = self.m_deg;
        self.rec.x_mm = self.x;
        let mut m = kinematics::nalgebra::Matrix3::zeros();
        for k in 0..3 {
            for j in 0..3 {
                m[(k, j)] = self.rot[k][j];
            }
        }
        self.rec.rpy_rad = kinematics::rotation_to_rpy(&m);
    }

    fn loss_of_track(&self, lines: u32) -> Option<usize> {
        let l = &self.cfg.limits;
        (0..MOTORS).find(|&m| {
            let bit = lines >> (l.loss_of_track_bits[m] & 31) & 1 == 1;
            bit == l.loss_of_track_active_high
        })
    }

    // ------------------------------------------------------------------ stops and faults

    /// STT on every channel (one broadcast byte if configured).
    fn start_all<B: IoBus + ?Sized>(&self, bus: &mut B) -> Result<(), (usize, DriverError)> {
        if let Some(port) = self.cfg.ports.broadcast_stt_port {
            for (m, d) in self.drivers.iter().enumerate() {
                d.wait_ready(bus).map_err(|e| (m, e))?;
            }
            bus.write_u8(port, opcode::STT);
            return Ok(());
        }
        for (m, d) in self.drivers.iter().enumerate() {
            d.stt(bus).map_err(|e| (m, e))?;
        }
        Ok(())
    }

    /// LTRJ stop on every channel + STT; errors are ignored (best effort on a failing bus).
    fn issue_stop<B: IoBus + ?Sized>(&mut self, bus: &mut B, kind: StopKind) {
        let mode = match self.motion {
            Motion::Path { .. } | Motion::Force3 { .. } | Motion::Pid { .. } => {
                TrajMode::Velocity { forward: true }
            }
            _ => TrajMode::Position,
        };
        for d in &self.drivers {
            let _ = d.ltrj(bus, &Trajectory::stop(mode, kind));
        }
        // best effort: a hung chip must not keep the others from stopping
        if let Some(port) = self.cfg.ports.broadcast_stt_port {
            bus.write_u8(port, opcode::STT);
        } else {
            for d in &self.drivers {
                let _ = d.stt(bus);
            }
        }
        self.rec.flags |= flags::STOP_ISSUED;
        self.accel_safe = false;
        if kind == StopKind::MotorOff {
            self.motors_off = true;
        }
    }

    /// Holds the current position (position mode, target = actual) on every channel.
    fn hold_here<B: IoBus + ?Sized>(&mut self, bus: &mut B) {
        let _ = self.load_gains(bus, false);
        for m in 0..MOTORS {
            let v =
                velocity_word_from_deg_s(self.cfg.servo.ptp_speed_deg_s[m], self.ts).unwrap_or(1);
            let t = Trajectory {
                mode: TrajMode::Position,
                stop: None,
                accel: None,
                velocity: Some(Load::absolute(v)),
                position: Some(Load::absolute(self.counts[m])),
            };
            let _ = self.drivers[m].ltrj(bus, &t);
        }
        let _ = self.start_all(bus);
        self.motors_on();
        self.motion = Motion::None;
    }

    /// The acceleration word for an LTRJ of motor `m`, only while that is safe (see
    /// `accel_safe`): the first LTRJ after start-up or after a finished point-to-point move.
    fn accel_load(&self, m: usize) -> Option<Load<u32>> {
        if self.accel_safe {
            self.accel_word.get(m).map(|&w| Load::absolute(w))
        } else {
            None
        }
    }

    /// Drives the servo-power enable output (one DIO port write when it changes; nothing when
    /// not fitted). Allocates nothing.
    fn set_servo_power<B: IoBus + ?Sized>(&mut self, bus: &mut B, on: bool) {
        let (Some(dio), Some(line)) = (self.dio, self.cfg.ports.servo_enable_line) else {
            return;
        };
        if on == self.servo_power {
            return;
        }
        // the line is validated by `FirmwareConfig::validate` (0…31): cannot fail
        if dio
            .set_output_line(bus, &mut self.dio_latch, line, on)
            .is_ok()
        {
            self.servo_power = on;
        }
    }

    fn motors_on(&mut self) {
        if self.motors_off {
            self.motors_off = false;
            self.motor_on_cycle = self.cycle;
        }
    }

    /// Records a fault (once while latched) and applies its reaction at once.
    fn fault<B: IoBus + ?Sized>(&mut self, bus: &mut B, kind: FaultKind, value: f64) {
        self.rec.new_fault_bits |= kind.bit();
        let reaction = kind.reaction();
        if self.fault_bits & kind.bit() == 0 {
            self.log.push(FaultEntry {
                time_s: self.rec.time_s,
                cycle: self.cycle,
                kind,
                value,
                reaction,
            });
        }
        self.fault_bits |= kind.bit();
        if self.reaction.is_none_or(|r| reaction > r) {
            self.reaction = Some(reaction);
            let stop = match reaction {
                Reaction::SmoothStop => StopKind::Smooth,
                Reaction::AbruptStop => StopKind::Abrupt,
                Reaction::MotorOff => StopKind::MotorOff,
            };
            // the power path first: it does not depend on the LM628s taking the stop
            if stop != StopKind::Smooth {
                self.set_servo_power(bus, false);
            }
            self.issue_stop(bus, stop);
        }
        self.motion = Motion::None;
        self.mode = Mode::Fault;
        self.rec.mode = Mode::Fault.code();
        self.rec.fault_bits = self.fault_bits;
    }
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    libm::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
}

/// First joint (1…5) outside its range, as f64 for the fault log.
fn first_violation(robot: &Irb6, q: &[f64; 5]) -> f64 {
    let l = robot.limits();
    (0..5)
        .find(|&i| !(q[i] >= l.min_rad[i] && q[i] <= l.max_rad[i]))
        .map_or(0.0, |i| (i + 1) as f64)
}

/// Orientation error as a rotation vector (small-angle form): `½ Σ rᵢ × rᵢ,d` over the
/// columns of the current `r` and the held `rd` rotation, rad, base axes.
fn orientation_error(rd: &Rot, r: &Rot) -> [f64; 3] {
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
    use hal_isreg::XtBus;

    fn started(cfg: FirmwareConfig) -> (Firmware, XtBus) {
        let mut bus = XtBus::with_defaults();
        let mut fw = Firmware::new(cfg).unwrap();
        fw.startup(&mut bus).unwrap();
        bus.sample();
        (fw, bus)
    }

    #[test]
    fn a_non_finite_force_is_caught_before_anything_is_commanded() {
        // unreachable through a healthy A/D card (codes are finite): forced through the bias
        let (mut fw, mut bus) = started(FirmwareConfig::thesis_5_2());
        fw.cycle(&mut bus);
        bus.sample();
        fw.bias[1] = f64::NAN;
        let rec = *fw.cycle(&mut bus);
        assert!(rec.new_fault_bits & FaultKind::SensorNonFinite.bit() != 0);
        assert_eq!(rec.mode, Mode::Fault.code());
        assert!(rec.flags & flags::STOP_ISSUED != 0);
        let e = fw.fault_log().last().unwrap();
        assert_eq!(
            (e.kind, e.value, e.reaction),
            (FaultKind::SensorNonFinite, 1.0, Reaction::AbruptStop)
        );
        assert!(
            rec.force_filtered_n.iter().all(|f| f.is_finite()),
            "NaN never enters the filter"
        );
        assert!(rec.velocity_word.iter().all(|&w| w == 0));
    }

    #[test]
    fn taring_removes_the_bias_and_signs_apply() {
        let mut cfg = FirmwareConfig::thesis_5_2();
        cfg.sensor.sign = [1.0, -1.0, 1.0];
        let mut bus = XtBus::with_defaults();
        bus.adc_mut().set_input_v(0, 0.5).unwrap(); // 5.5 N offset on Fx
        bus.adc_mut().set_input_v(1, -0.25).unwrap();
        let mut fw = Firmware::new(cfg).unwrap();
        fw.startup(&mut bus).unwrap();
        let lsb = hal_isreg::adc::ADC_LSB_V;
        assert!((fw.sensor_bias()[0] - 11.0 * (0.5 / lsb).round() * lsb).abs() < 1e-9);
        let f = fw.process_force([fw.bias[0], fw.bias[1] + 11.0, fw.bias[2], fw.bias[3]]);
        assert_eq!(f, [0.0, -11.0, 0.0, 0.0]);
    }

    /// Rotation about the base y axis by `a` (row-major).
    fn rot_y(a: f64) -> Rot {
        let (s, c) = (libm::sin(a), libm::cos(a));
        [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
    }

    #[test]
    fn tool_gravity_is_compensated_when_the_wrist_turns() {
        let mut cfg = FirmwareConfig::thesis_5_2();
        cfg.sensor.frame = SensorFrame::Flange;
        cfg.sensor.tool_mass_kg = 2.0;
        cfg.sensor.tool_cog_mm = [0.0, 50.0, 80.0];
        cfg.sensor.gravity_m_s2 = 10.0;
        let mut fw = Firmware::new(cfg).unwrap();
        // tared with the sensor axes = base axes: the weight (0, 0, −20 N) is in the bias
        fw.tare_rot = IDENTITY;
        fw.bias = [0.0, 0.0, -20.0, 0.0];
        // the wrist turns 90° about y: sensor x = base −z … the weight now reads on sensor x
        let r = rot_y(core::f64::consts::FRAC_PI_2);
        fw.rot = r;
        // independent reading of the weight in sensor axes: Rᵀ (0, 0, −20) = (20, 0, ~0)
        let raw = [20.0, 0.0, 0.0, (0.0 * 0.0 - 50.0 * 20.0) * 1e-3];
        let f = fw.process_force(raw);
        assert!(f.iter().all(|v| v.abs() < 1e-9), "compensated: {f:?}");
        // without compensation the same reading would be a 20 N phantom force
        fw.cfg.sensor.tool_mass_kg = 0.0;
        let g = fw.process_force(raw);
        // raw − bias = (20, 0, 20) in sensor axes → (20, 0, −20) N in base axes: 28 N phantom
        assert!(
            (g[0] - 20.0).abs() < 1e-9 && (g[2] + 20.0).abs() < 1e-9,
            "phantom force {g:?}"
        );
        // a real contact force on top is kept and rotated into base axes
        fw.cfg.sensor.tool_mass_kg = 2.0;
        let f = fw.process_force([raw[0], raw[1], raw[2] + 5.0, raw[3]]);
        // sensor z = base +x after the turn
        assert!(
            (f[0] - 5.0).abs() < 1e-9 && f[1].abs() < 1e-9 && f[2].abs() < 1e-9,
            "{f:?}"
        );
    }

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

    #[test]
    fn an_out_of_range_or_nan_reference_is_rejected_and_the_old_one_kept() {
        let (mut fw, mut bus) = started(FirmwareConfig::thesis_5_2());
        let lim = fw.config().limits.force_limit_n;
        let task = Force3Axis::thesis_5_2([0.0, 0.0, -(lim + 1.0)]);
        assert!(matches!(
            fw.command(Command::Force3Axis(task)),
            Err(CommandError::OutOfRange {
                field: "reference_n",
                ..
            })
        ));
        fw.command(Command::Force3Axis(Force3Axis::thesis_5_2([
            0.0, 0.0, -40.0,
        ])))
        .unwrap();
        fw.cycle(&mut bus);
        bus.sample();
        for bad in [
            [0.0, 0.0, -1e6],
            [lim * 1.01, 0.0, 0.0],
            [0.0, f64::INFINITY, 0.0],
        ] {
            assert!(matches!(
                fw.set_force_reference_n(bad),
                Err(CommandError::OutOfRange {
                    field: "force_reference_n",
                    ..
                }) | Err(CommandError::NonFinite { .. })
            ));
        }
        assert!(matches!(
            fw.set_force_reference_n([f64::NAN, 0.0, 0.0]),
            Err(CommandError::NonFinite { .. })
        ));
        // the limit itself is accepted
        assert_eq!(fw.set_force_reference_n([0.0, 0.0, -lim]), Ok(()));
        let rec = *fw.cycle(&mut bus);
        assert_eq!(rec.force_ref_n, [0.0, 0.0, -lim]);
        assert_eq!(rec.mode, Mode::Force3Axis.code());
    }

    #[test]
    fn commands_are_validated_and_need_a_started_idle_firmware() {
        let mut fw = Firmware::new(FirmwareConfig::thesis_5_2()).unwrap();
        let ptp = Command::JointPtp {
            q_rad: [0.0; 5],
            speed_fraction: 0.5,
        };
        assert_eq!(fw.command(ptp), Err(CommandError::NotStarted));
        let mut bus = XtBus::with_defaults();
        fw.startup(&mut bus).unwrap();
        let bad = Command::JointPtp {
            q_rad: [0.0, 0.0, 3.0, 0.0, 0.0],
            speed_fraction: 0.5,
        };
        assert!(matches!(fw.command(bad), Err(CommandError::Kinematics(_))));
        let nan = Command::JointPtp {
            q_rad: [f64::NAN, 0.0, 0.0, 0.0, 0.0],
            speed_fraction: 0.5,
        };
        assert!(matches!(
            fw.command(nan),
            Err(CommandError::NonFinite { .. })
        ));
        let slow = Command::JointPtp {
            q_rad: [0.0; 5],
            speed_fraction: 0.0,
        };
        assert!(matches!(
            fw.command(slow),
            Err(CommandError::OutOfRange { .. })
        ));
        let far = Command::Path(Path::Line {
            delta_mm: [0.0, 0.0, 5000.0],
            speed_mm_s: 10.0,
        });
        assert!(matches!(
            fw.command(far),
            Err(CommandError::OutsideWorkspace { axis: 2, .. })
        ));
        assert_eq!(
            fw.set_force_reference_n([0.0, 0.0, -10.0]),
            Err(CommandError::WrongMode)
        );
        fw.command(ptp).unwrap();
        assert_eq!(fw.command(ptp), Err(CommandError::Busy));
        // the force reference is refused until a force mode is pending or running
        let f = Command::Force3Axis(crate::Force3Axis::thesis_5_2([0.0, 0.0, f64::NAN]));
        fw.request_stop(StopKind::Smooth);
        fw.cycle(&mut bus);
        assert_eq!(fw.mode(), Mode::Stopped);
        assert!(matches!(fw.command(f), Err(CommandError::NonFinite { .. })));
        // 1-DOF needs joint 2 at zero
        fw.q[1] = 0.1;
        assert!(matches!(
            fw.command(Command::ForceZ1Dof(crate::Force1Dof::thesis_5_1())),
            Err(CommandError::OneDofNeedsJoint2AtZero { .. })
        ));
    }
}
