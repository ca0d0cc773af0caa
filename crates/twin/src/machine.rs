//! The emulated PC and the full five-axis plant, on one deterministic multi-rate clock.
//!
//! * **Bus**: `hal_isreg::XtBus` with three ISREG-2 boards (six LM628s, 12-bit DACs), the
//!   Burr-Brown A/D card (JR3), its digital inputs (loss-of-track lines) and the 8253 PIT.
//! * **Plant tick** (default 50 µs = 20 kHz, the largest step the AD2S90 emulation accepts;
//!   chosen by the convergence test `tests/convergence.rs`): per motor the DAC voltage of its LM628 drives the
//!   [`MotorAxis`] power stage; the motor angle drives a resolver module (the ideal-signal path
//!   of `resolver::ResolverModule`, composed here from `resolver::Ad2s90` and
//!   `resolver::LossOfTrackComparator`: same behaviour, without a `libm::round` per step), whose
//!   `counts_delta` is added to the LM628's position counter; its loss-of-track comparator
//!   switches the servo amplifier off (latched) and raises the DIO line the firmware watches.
//!   A drive or converter whose last step changed nothing bit for bit under the same inputs
//!   is not stepped again until an input changes (`crate::rest`; the axes the firmware only
//!   holds sit still in their stiction band most of a run).
//! * **Servo-power enable** (optional, [`TwinConfig::servo_enable_line`]; UNVERIFIED wiring,
//!   `hal_isreg::dio`): the DIO output line in series with the comparators' cut-off. While
//!   the firmware holds it low every power stage is off (no torque: the motor coasts against
//!   its friction and load, whatever its LM628's DAC says); raising it again re-energises the
//!   stages whose comparator has not tripped. Read once per plant tick.
//! * **Mechanics** (every `mechanics_period_ns`, default 500 µs = 2 kHz): load angles (motor radians) →
//!   joint angles (`kinematics::Irb6::motor_deg_to_joint_rad`) → tool pose and 6×5 Jacobian →
//!   `∂p/∂M` (3×5, mm per motor rad, through a central difference of the motor→joint map;
//!   refreshed every `jacobian_every` = 4 updates, 500 Hz).
//!   Between mechanics updates the tool point is extrapolated linearly with `∂p/∂M`, so the
//!   contact force is evaluated every tick; the contact force and the tool/payload weight
//!   load the transmissions through `(∂p/∂M)ᵀ F` (Jᵀ of the issue).
//! * **JR3**: the contact force (+ tool weight, noise, saturation) in the flange frame → A/D
//!   input volts, refreshed at the mechanics rate.
//! * **LM628 sample** every 1/640 s (all chips in the same sample).
//! * The **firmware** (any `FnMut(&mut XtBus)`) is called at its own period by
//!   [`Twin::run`]; bus time is set to the cycle's time before the call.
//!
//! Nothing allocates in [`Twin::tick`] / [`Twin::advance_to_ns`].

use hal_isreg::XtBus;
use kinematics::Irb6;
use resolver::{Ad2s90, LossOfTrackComparator, ModuleParams};

use crate::clock::Clock;
use crate::environment::{Contact, Surface};
use crate::error::TwinError;
use crate::jr3::{G_M_S2, Jr3, Jr3Params};
use crate::plant::MotorAxis;
use crate::rest::Rest;
use crate::robot::RobotFile;

const DEG_PER_RAD: f64 = 180.0 / core::f64::consts::PI;

/// Configuration of the twin.
#[derive(Debug, Clone)]
pub struct TwinConfig {
    /// Plant parameters.
    pub robot: RobotFile,
    /// Kinematic description.
    pub kinematics: Irb6,
    /// Initial motor angles, motor degrees (the LM628 counters start at 0 here).
    pub motor0_deg: [f64; 5],
    /// Surfaces.
    pub surface: Option<Surface>,
    /// Plant tick, ns (≤ 50 000, the AD2S90 emulation's largest step). LM628 samples fall on
    /// their own exact times; a sample sees the counts of the last plant tick before it.
    pub plant_tick_ns: u64,
    /// LM628 sample period, ns.
    pub lm628_period_ns: u64,
    /// Period of the mechanics update (pose, contact linearisation, JR3), ns; rounded to a
    /// whole number of plant ticks (default 500 µs = 2 kHz).
    pub mechanics_period_ns: u64,
    /// `∂p/∂M` refresh every this many mechanics updates (it varies slowly with the pose).
    pub jacobian_every: u32,
    /// Resolver modules.
    pub resolver: ModuleParams,
    /// JR3 sensor.
    pub jr3: Jr3Params,
    /// `true`: the JR3 channels are expressed in base axes (the firmware's default
    /// `SensorFrame::BaseAligned`, the thesis's constant tool orientation); `false`: flange axes.
    pub jr3_base_aligned: bool,
    /// Weight carried at the tool point for the gravity load, kg (tool + payload; the arm's
    /// own weight is assumed balanced).
    pub tip_mass_kg: f64,
    /// DIO line of each motor's loss-of-track signal (active high).
    pub loss_of_track_lines: [u8; 5],
    /// DIO **output** line that enables the servo power stages (`None` = no enable relay:
    /// the stages are on unless their comparator trips, the thesis's machine). With `Some`,
    /// the stages start de-energised and follow the line (the firmware raises it after its
    /// start-up: `firmware::PortMap::servo_enable_line`).
    pub servo_enable_line: Option<u8>,
    /// Noise seed.
    pub seed: u64,
}

impl TwinConfig {
    /// Defaults: the shipped robot file, home pose, no surface, 20 kHz plant, 640 Hz LM628,
    /// 2 kHz mechanics, default resolver modules, JR3 with the robot file's tool.
    ///
    /// # Errors
    /// If the robot file is invalid.
    pub fn new() -> Result<Self, TwinError> {
        let robot = RobotFile::irb6()?;
        let jr3 = Jr3Params {
            tool_mass_kg: robot.tool.mass_kg,
            tool_com_mm: robot.tool.com_mm,
            ..Jr3Params::default()
        };
        Ok(Self {
            tip_mass_kg: robot.tool.mass_kg,
            robot,
            kinematics: Irb6::DEFAULT,
            motor0_deg: [0.0; 5],
            surface: None,
            plant_tick_ns: 50_000,
            lm628_period_ns: 1_562_500,
            mechanics_period_ns: 500_000,
            jacobian_every: 4,
            resolver: ModuleParams::default(),
            jr3,
            jr3_base_aligned: true,
            loss_of_track_lines: [0, 1, 2, 3, 4],
            servo_enable_line: None,
            seed: 1,
        })
    }
}

/// Observable plant state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantState {
    /// Time, s.
    pub t_s: f64,
    /// Motor angles, motor degrees.
    pub motor_deg: [f64; 5],
    /// Load angles (after the elasticity), motor degrees.
    pub load_deg: [f64; 5],
    /// Joint angles, rad.
    pub q_rad: [f64; 5],
    /// Tool point, mm (base frame).
    pub tool_mm: [f64; 3],
    /// Contact.
    pub contact: Contact,
    /// Servo amplifiers on.
    pub servo_on: [bool; 5],
    /// DAC voltages, V.
    pub dac_v: [f64; 5],
}

/// The emulated PC + plant.
#[derive(Debug, Clone)]
pub struct Twin {
    cfg_kin: Irb6,
    bus: XtBus,
    axes: [MotorAxis; 5],
    converters: [Ad2s90; 5],
    comparators: [LossOfTrackComparator; 5],
    jr3: Jr3,
    jr3_base_aligned: bool,
    surface: Option<Surface>,
    clock: Clock,
    plant_task: usize,
    lm_task: usize,
    plant_dt_s: f64,
    kin_every: u32,
    kin_count: u32,
    jac_every: u32,
    jac_count: u32,
    tip_mass_kg: f64,
    lines: [u8; 5],
    // mechanics linearisation
    load_at_kin_rad: [f64; 5],
    p_at_kin_mm: [f64; 3],
    rot: [[f64; 3]; 3],
    dp_dm: [[f64; 5]; 3],
    q: [f64; 5],
    contact: Contact,
    /// gravity torque on each transmission at the last mechanics update, N·m
    tau_gravity: [f64; 5],
    /// whether the tool is within `NEAR_MM` of the surface (contact evaluated every tick)
    near_surface: bool,
    t_ns: u64,
    /// fault injection ([`Twin::set_resolver_signal_gain`]): per-module gains of the sine and
    /// cosine stator envelopes (`None` = the healthy ideal-signal path)
    resolver_gain: [Option<(f64, f64)>; 5],
    /// peak stator amplitude `R·A` of a healthy module, V
    resolver_peak_v: f64,
    /// the servo-power enable output line, if wired
    enable_line: Option<u8>,
    /// the enable line's state at the last plant tick
    power_enabled: bool,
    /// the loss-of-track comparator of each module has cut its stage (latched)
    los_tripped: [bool; 5],
    /// per motor: the last drive step's inputs (DAC volts, load torque) and whether it was a
    /// no-op (`crate::rest`)
    drive_rest: [Rest<2>; 5],
    /// per motor: the last converter step's input (motor angle) and whether it was a no-op
    /// with zero counts
    resolver_rest: [Rest<1>; 5],
    /// the DAC voltages as the bus gives them, cached between the events that can change
    /// them (an LM628 sample, the firmware's cycle, any mutable access to the bus); `None`:
    /// to be read again
    dac_v: Option<[f64; 5]>,
}

/// Distance from the surface below which the contact is evaluated every plant tick, mm. Far
/// from it (the tool cannot cover 5 mm in one 500 µs mechanics period below 10 m/s) only the
/// gravity load is applied.
const NEAR_MM: f64 = 5.0;

fn kin_err(t_s: f64, e: impl std::fmt::Display) -> TwinError {
    TwinError::Diverged {
        t_s,
        message: format!("kinematics: {e}"),
    }
}

impl Twin {
    /// Builds the twin at rest at `cfg.motor0_deg`.
    ///
    /// # Errors
    /// [`TwinError::Config`] for invalid tick sizes or resolver parameters, kinematics errors
    /// for an unreachable initial pose.
    pub fn new(cfg: &TwinConfig) -> Result<Self, TwinError> {
        let bad = |m: &str| TwinError::Config {
            component: "twin",
            message: m.to_owned(),
        };
        if cfg.plant_tick_ns == 0 || cfg.plant_tick_ns > 50_000 {
            return Err(bad(
                "plant_tick_ns must be in 1..=50000 ns (AD2S90 emulation step)",
            ));
        }
        if cfg.lm628_period_ns == 0 {
            return Err(bad("lm628_period_ns must be > 0"));
        }
        if cfg.jacobian_every == 0 {
            return Err(bad("jacobian_every must be ≥ 1"));
        }
        let kin_every = u32::try_from((cfg.mechanics_period_ns / cfg.plant_tick_ns).max(1))
            .map_err(|_| bad("mechanics_period_ns too long"))?;
        let mut axes = [MotorAxis::new(cfg.robot.axes[0], 0.0); 5];
        let rerr = |e: resolver::ResolverError| TwinError::Config {
            component: "resolver",
            message: e.to_string(),
        };
        let comparator = LossOfTrackComparator::new(cfg.resolver.comparator).map_err(rerr)?;
        let mut converters = [Ad2s90::locked_at(cfg.resolver.converter, 0.0).map_err(rerr)?; 5];
        for i in 0..5 {
            let m = cfg.motor0_deg[i] / DEG_PER_RAD;
            axes[i] = MotorAxis::new(cfg.robot.axes[i], m);
            converters[i] = Ad2s90::locked_at(cfg.resolver.converter, m).map_err(rerr)?;
        }
        let mut clock = Clock::new();
        let plant_task = clock
            .add(cfg.plant_tick_ns, cfg.plant_tick_ns)
            .ok_or_else(|| bad("clock"))?;
        let lm_task = clock
            .add(cfg.lm628_period_ns, cfg.lm628_period_ns)
            .ok_or_else(|| bad("clock"))?;
        let mut t = Self {
            cfg_kin: cfg.kinematics,
            bus: XtBus::with_defaults(),
            axes,
            converters,
            comparators: [comparator; 5],
            jr3: Jr3::new(cfg.jr3, cfg.seed),
            jr3_base_aligned: cfg.jr3_base_aligned,
            surface: cfg.surface,
            clock,
            plant_task,
            lm_task,
            plant_dt_s: cfg.plant_tick_ns as f64 * 1e-9,
            kin_every,
            kin_count: 0,
            jac_every: cfg.jacobian_every,
            jac_count: 0,
            tip_mass_kg: cfg.tip_mass_kg,
            lines: cfg.loss_of_track_lines,
            load_at_kin_rad: [0.0; 5],
            p_at_kin_mm: [0.0; 3],
            rot: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            dp_dm: [[0.0; 5]; 3],
            q: [0.0; 5],
            contact: Contact::default(),
            tau_gravity: [0.0; 5],
            near_surface: true,
            t_ns: 0,
            resolver_gain: [None; 5],
            resolver_peak_v: cfg.resolver.resolver.signal_peak_v(),
            enable_line: cfg.servo_enable_line,
            power_enabled: cfg.servo_enable_line.is_none(),
            los_tripped: [false; 5],
            drive_rest: [Rest::new(); 5],
            resolver_rest: [Rest::new(); 5],
            dac_v: None,
        };
        if let Some(line) = cfg.servo_enable_line {
            if line >= hal_isreg::dio::DIO_LINES || cfg.loss_of_track_lines.contains(&line) {
                return Err(bad(
                    "servo_enable_line must be a DIO line 0…31 other than the loss-of-track lines",
                ));
            }
            for a in &mut t.axes {
                a.set_enabled(false);
            }
        }
        t.update_mechanics()?;
        t.update_jr3();
        Ok(t)
    }

    /// The bus (for the firmware).
    pub fn bus_mut(&mut self) -> &mut XtBus {
        self.dac_v = None;
        &mut self.bus
    }

    /// The bus, read-only.
    #[must_use]
    pub const fn bus(&self) -> &XtBus {
        &self.bus
    }

    /// Plant time, ns.
    #[must_use]
    pub const fn now_ns(&self) -> u64 {
        self.t_ns
    }

    /// The motor axes.
    #[must_use]
    pub const fn axes(&self) -> &[MotorAxis; 5] {
        &self.axes
    }

    /// The motor axes, mutable (fault injection: a jammed joint, [`MotorAxis::set_blocked`]).
    pub fn axes_mut(&mut self) -> &mut [MotorAxis; 5] {
        self.drive_rest.iter_mut().for_each(Rest::forget);
        &mut self.axes
    }

    /// Whether the servo-power enable line lets the power stages on (always `true` when no
    /// enable line is wired), as of the last plant tick.
    #[must_use]
    pub const fn servo_power_enabled(&self) -> bool {
        self.power_enabled
    }

    /// The surface, mutable (fault injection: a stiffness change, the table ending). A change
    /// takes effect at the next plant tick.
    pub fn surface_mut(&mut self) -> &mut Option<Surface> {
        &mut self.surface
    }

    /// Fault injection on resolver module `motor` (0…4): the demodulated sine and cosine
    /// stator envelopes are scaled by `(sin_gain, cos_gain)` and fed through the converter's
    /// envelope path (`(0, 0)`: signal or excitation lost; `(1.3, 0.7)`: amplitude mismatch);
    /// `None` restores the healthy ideal-signal path. Out-of-range motors are ignored.
    pub fn set_resolver_signal_gain(&mut self, motor: usize, gains: Option<(f64, f64)>) {
        if let Some(g) = self.resolver_gain.get_mut(motor) {
            *g = gains;
            self.resolver_rest[motor].forget();
        }
    }

    fn load_rad(&self) -> [f64; 5] {
        core::array::from_fn(|i| self.axes[i].state().load_rad)
    }

    fn update_mechanics(&mut self) -> Result<(), TwinError> {
        self.update_mechanics_with(true)
    }

    fn update_mechanics_with(&mut self, jacobian: bool) -> Result<(), TwinError> {
        let t_s = self.t_ns as f64 * 1e-9;
        let lr = self.load_rad();
        let m_deg: [f64; 5] = core::array::from_fn(|i| lr[i] * DEG_PER_RAD);
        let q = self
            .cfg_kin
            .motor_deg_to_joint_rad(&m_deg)
            .map_err(|e| kin_err(t_s, e))?;
        if !jacobian {
            // pose only: re-anchor the extrapolation at the new pose, keep ∂p/∂M (the frame
            // alone: `fk_and_jacobian`'s frame is this one, its Jacobian is not needed)
            let frame = self.cfg_kin.fk_frame(&q).map_err(|e| kin_err(t_s, e))?;
            for r in 0..3 {
                self.p_at_kin_mm[r] = frame.position_mm[r];
                for c in 0..3 {
                    self.rot[r][c] = frame.rotation[(r, c)];
                }
            }
            self.q = q;
            self.load_at_kin_rad = lr;
            self.refresh_loads();
            return Ok(());
        }
        let (frame, j) = self
            .cfg_kin
            .fk_and_jacobian(&q)
            .map_err(|e| kin_err(t_s, e))?;
        // dq/dM by central differences of the motor → joint map (rad per motor rad)
        let h_deg = 1e-3;
        let mut dq_dm = [[0.0; 5]; 5];
        for k in 0..5 {
            let mut a = m_deg;
            let mut b = m_deg;
            a[k] += h_deg;
            b[k] -= h_deg;
            let qa = self
                .cfg_kin
                .motor_deg_to_joint_rad(&a)
                .map_err(|e| kin_err(t_s, e))?;
            let qb = self
                .cfg_kin
                .motor_deg_to_joint_rad(&b)
                .map_err(|e| kin_err(t_s, e))?;
            for i in 0..5 {
                dq_dm[i][k] = (qa[i] - qb[i]) / (2.0 * h_deg / DEG_PER_RAD);
            }
        }
        for r in 0..3 {
            for k in 0..5 {
                self.dp_dm[r][k] = (0..5).map(|i| j[(r, i)] * dq_dm[i][k]).sum();
            }
            self.p_at_kin_mm[r] = frame.position_mm[r];
            for c in 0..3 {
                self.rot[r][c] = frame.rotation[(r, c)];
            }
        }
        self.q = q;
        self.load_at_kin_rad = lr;
        self.refresh_loads();
        Ok(())
    }

    fn refresh_loads(&mut self) {
        let w = self.tip_mass_kg * G_M_S2;
        for k in 0..5 {
            self.tau_gravity[k] = -self.dp_dm[2][k] * w * 1e-3;
        }
        self.near_surface = self
            .surface
            .is_some_and(|s| s.contact(&self.p_at_kin_mm, &[0.0; 3]).depth_mm > -NEAR_MM);
    }

    fn update_jr3(&mut self) {
        const I3: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let r = if self.jr3_base_aligned {
            &I3
        } else {
            &self.rot
        };
        let phys = self.jr3.physical(&self.contact.force_on_tool_n, r);
        let v = self.jr3.volts(&phys);
        for (ch, &x) in v.iter().enumerate() {
            let _ = self.bus.adc_mut().set_input_v(ch, x);
        }
    }

    /// One plant tick of `plant_tick_ns`.
    ///
    /// # Errors
    /// Kinematics errors (the arm left its joint ranges / linkage reach).
    pub fn tick(&mut self) -> Result<(), TwinError> {
        let dt = self.plant_dt_s;
        // tool point by linear extrapolation from the last mechanics update
        let mut p = self.p_at_kin_mm;
        let mut v = [0.0; 3];
        for k in 0..5 {
            let s = self.axes[k].state();
            let dm = s.load_rad - self.load_at_kin_rad[k];
            for r in 0..3 {
                p[r] += self.dp_dm[r][k] * dm;
                v[r] += self.dp_dm[r][k] * s.load_rad_s;
            }
        }
        self.contact = self
            .surface
            .as_mut()
            .map_or_else(Contact::default, |s| s.contact_with_stick(&p, &v));
        let mut f = self.contact.force_on_tool_n;
        f[2] -= self.tip_mass_kg * G_M_S2;
        if let Some(line) = self.enable_line {
            let on = self.bus.dio().output_line(line);
            if on != self.power_enabled {
                self.power_enabled = on;
                for k in 0..5 {
                    self.axes[k].set_enabled(on && !self.los_tripped[k]);
                    self.drive_rest[k].forget();
                }
            }
        }
        let dac_v = self.dac_volts();
        for (k, &dac) in dac_v.iter().enumerate() {
            let tau = (self.dp_dm[0][k] * f[0] + self.dp_dm[1][k] * f[1] + self.dp_dm[2][k] * f[2])
                * 1e-3;
            self.step_drive(k, dac, tau, dt);
            self.step_resolver(k, dt);
        }
        self.kin_count += 1;
        if self.kin_count >= self.kin_every {
            self.kin_count = 0;
            self.jac_count += 1;
            let jac = self.jac_count >= self.jac_every;
            if jac {
                self.jac_count = 0;
            }
            self.update_mechanics_with(jac)?;
            self.update_jr3();
        }
        Ok(())
    }

    /// The DAC voltage of each motor's channel (0 V for a channel the bus does not have), read
    /// from the bus only after something may have changed it (`Twin::dac_v`).
    #[inline]
    fn dac_volts(&mut self) -> [f64; 5] {
        if let Some(v) = self.dac_v {
            return v;
        }
        let v = core::array::from_fn(|k| self.bus.dac_output_v(k).unwrap_or(0.0));
        self.dac_v = Some(v);
        v
    }

    /// Motor `k`'s power stage and motor over one tick, skipped when it is at rest under the
    /// same inputs (`crate::rest`: the skipped step would change nothing).
    #[inline]
    fn step_drive(&mut self, k: usize, dac: f64, tau: f64, dt: f64) {
        let inputs = [dac.to_bits(), tau.to_bits()];
        if self.drive_rest[k].skips(&inputs) {
            return;
        }
        let before = self.drive_rest[k]
            .check_due(&inputs)
            .then(|| self.axes[k].state_bits());
        self.axes[k].step_dac(dac, tau, dt);
        let checked = before.map(|b| b == self.axes[k].state_bits());
        self.drive_rest[k].record(inputs, checked);
    }

    /// Motor `k`'s resolver module over one tick: the converter's counts into the LM628, the
    /// loss-of-track comparator. Skipped when the converter is at rest on the same angle (no
    /// counts, and the comparator would see the same signals it has already seen).
    #[inline]
    fn step_resolver(&mut self, k: usize, dt: f64) {
        let theta = self.axes[k].state().motor_rad;
        let inputs = [theta.to_bits()];
        let ideal = self.resolver_gain[k].is_none();
        if ideal && self.resolver_rest[k].skips(&inputs) {
            // no counts: adding 0 to the LM628's counter would change nothing
            return;
        }
        let before = (ideal && self.resolver_rest[k].check_due(&inputs))
            .then(|| self.converters[k].state_bits());
        let step = match self.resolver_gain[k] {
            None => self.converters[k].step(theta, dt),
            Some((gs, gc)) => {
                let a = self.resolver_peak_v;
                let env = resolver::Envelope {
                    sin_v: gs * a * theta.sin(),
                    cos_v: gc * a * theta.cos(),
                };
                self.converters[k].step_envelope(env, dt)
            }
        };
        let mut checked = before.map(|_| false);
        match step {
            Ok(out) => {
                if out.counts_delta != 0
                    && let Some(chip) = self.bus.chip_mut(k)
                {
                    chip.add_counts(out.counts_delta);
                }
                // the comparator sees the tracking error modulo one turn (as
                // `resolver::ResolverModule`; the wrap is computed only when needed)
                let mut err = theta - out.phi_rad;
                if err.abs() > core::f64::consts::PI {
                    err -= core::f64::consts::TAU * (err / core::f64::consts::TAU).round();
                }
                let on = self.comparators[k].update(out.velocity_rps, err);
                if !on && !self.los_tripped[k] {
                    self.trip_loss_of_track(k);
                }
                checked =
                    before.map(|b| out.counts_delta == 0 && b == self.converters[k].state_bits());
            }
            Err(_) => self.trip_loss_of_track(k),
        }
        if ideal {
            self.resolver_rest[k].record(inputs, checked);
        }
    }

    /// Motor `k`'s loss-of-track comparator cuts its power stage (latched) and raises its
    /// DIO line.
    fn trip_loss_of_track(&mut self, k: usize) {
        self.los_tripped[k] = true;
        self.axes[k].set_enabled(false);
        self.drive_rest[k].forget();
        self.bus.dio_mut().set_input_line(self.lines[k], true);
    }

    /// Runs plant ticks and LM628 samples up to time `t_ns` (inclusive of events at `t_ns`).
    ///
    /// # Errors
    /// As [`Self::tick`].
    pub fn advance_to_ns(&mut self, t_ns: u64) -> Result<(), TwinError> {
        loop {
            let Some((_, t_next)) = self.clock.peek_event() else {
                return Ok(());
            };
            if t_next > t_ns {
                self.t_ns = self.t_ns.max(t_ns);
                return Ok(());
            }
            let (task, t) = self.clock.next_event().unwrap_or((usize::MAX, t_next));
            self.t_ns = t;
            self.bus.advance_to_ns(t);
            if task == self.plant_task {
                self.tick()?;
            } else if task == self.lm_task {
                self.bus.sample();
                self.dac_v = None;
            }
        }
    }

    /// Runs for `duration_ns`, calling `cycle(bus, t_ns)` every `period_ns` starting now (the
    /// firmware), and `observe(self)` after every cycle.
    ///
    /// # Errors
    /// Plant errors, or the first error `cycle` returns.
    pub fn run<E: std::fmt::Display>(
        &mut self,
        duration_ns: u64,
        period_ns: u64,
        mut cycle: impl FnMut(&mut XtBus, u64) -> Result<(), E>,
        mut observe: impl FnMut(&Self),
    ) -> Result<(), TwinError> {
        let t0 = self.t_ns;
        let mut t = t0;
        while t < t0 + duration_ns {
            self.advance_to_ns(t)?;
            self.bus.advance_to_ns(t);
            self.dac_v = None;
            cycle(&mut self.bus, t).map_err(|e| TwinError::Diverged {
                t_s: t as f64 * 1e-9,
                message: format!("firmware: {e}"),
            })?;
            observe(self);
            t += period_ns.max(1);
        }
        self.advance_to_ns(t0 + duration_ns)
    }

    /// Snapshot of the plant.
    #[must_use]
    pub fn state(&self) -> PlantState {
        let mut p = self.p_at_kin_mm;
        for k in 0..5 {
            let dm = self.axes[k].state().load_rad - self.load_at_kin_rad[k];
            for (r, pr) in p.iter_mut().enumerate() {
                *pr += self.dp_dm[r][k] * dm;
            }
        }
        PlantState {
            t_s: self.t_ns as f64 * 1e-9,
            motor_deg: core::array::from_fn(|i| self.axes[i].state().motor_rad * DEG_PER_RAD),
            load_deg: core::array::from_fn(|i| self.axes[i].state().load_rad * DEG_PER_RAD),
            q_rad: self.q,
            tool_mm: p,
            contact: self.contact,
            servo_on: core::array::from_fn(|i| self.axes[i].enabled()),
            dac_v: core::array::from_fn(|i| self.bus.dac_output_v(i).unwrap_or(0.0)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drive::{P_ONLY, init_channels, move_to};

    /// The DAC voltages the bus gives now.
    fn bus_volts(t: &Twin) -> [f64; 5] {
        core::array::from_fn(|k| t.bus.dac_output_v(k).unwrap_or(0.0))
    }

    /// The cached DAC voltages are the bus's after an LM628 sample and after a change made
    /// through `bus_mut` between two samples (a chip reset: zero output at once).
    #[test]
    fn the_dac_cache_follows_samples_and_bus_writes() {
        let mut cfg = TwinConfig::new().unwrap();
        cfg.motor0_deg = [0.0, 0.0, -300.0, 0.0, 0.0];
        let mut t = Twin::new(&cfg).unwrap();
        init_channels(t.bus_mut(), 5, P_ONLY).unwrap();
        move_to(t.bus_mut(), 2, 20_000, 3600.0, 36_000.0).unwrap();
        // on a plant tick between two samples (every 1.5625 ms), the move under way
        t.advance_to_ns(10_000_000).unwrap();
        let moving = t.dac_volts();
        assert_eq!(moving, bus_volts(&t));
        assert!(moving[2].abs() > 0.01, "{moving:?}");
        let ports = t.bus.channel_ports(2).unwrap();
        hal_isreg::lm628::driver::Lm628Driver::new(ports)
            .reset(t.bus_mut())
            .unwrap();
        t.advance_to_ns(10_050_000).unwrap();
        let after_reset = t.dac_volts();
        assert_eq!(after_reset, bus_volts(&t));
        assert_ne!(after_reset[2], moving[2]);
        // a sample changes the other channels' outputs (they hold against gravity sag)
        t.advance_to_ns(40_000_000).unwrap();
        assert_eq!(t.dac_volts(), bus_volts(&t));
    }
}
