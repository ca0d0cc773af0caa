//! The validated firmware configuration: channel map, servo gains per mode, cycle period, force
//! sensor (scaling, taring, tool gravity compensation, Butterworth filter), path generation and
//! supervisor limits.
//!
//! Every value the thesis does not print is a field with a documented default (UNVERIFIED).

use hal_isreg::adc::{DEFAULT_ADC_BASE, Jr3Scaling};
use hal_isreg::isreg::DEFAULT_BOARD_BASES;
use hal_isreg::lm628::FilterParams;
use hal_isreg::pit::DEFAULT_PIT_BASE;
use kinematics::{Irb6, VelocityConfig};

use crate::error::ConfigError;

/// Number of robot motors (and used LM628 channels).
pub const MOTORS: usize = 5;

/// The cycle period of §5.1 (1-DOF force control along z, position mode): 4.9 ms.
pub const PERIOD_SEC5_1_S: f64 = 4.9e-3;
/// The cycle period of §5.2 (3-axis force control, velocity mode): 1/120 s.
pub const PERIOD_SEC5_2_S: f64 = 1.0 / 120.0;

/// Default base of the Burr-Brown card's 32 digital inputs (four ports after the A/D block;
/// invented like every port address of this controller, see `hal_isreg::dio`).
pub const DEFAULT_DIO_BASE: u16 = 0x324;

/// I/O port map of the boards.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PortMap {
    /// Base ports of the three ISREG-2 boards (invented defaults 0x300/0x304/0x308).
    pub board_bases: [u16; 3],
    /// Base port of the Burr-Brown A/D card (invented default 0x320).
    pub adc_base: u16,
    /// Base port of the 8253 PIT (0x40 on a PC).
    pub pit_base: u16,
    /// Base port of the Burr-Brown 32-line digital input block (`None` = not wired: the
    /// loss-of-track supervision is then off).
    pub dio_base: Option<u16>,
    /// Optional shared-CS command port that reaches every LM628 at once: when set, the cycle
    /// starts all channels with **one** STT byte; otherwise with one STT per chip, back to back
    /// (both start all channels in the same LM628 sample).
    pub broadcast_stt_port: Option<u16>,
    /// DIO **output** line (0…31) of the servo-power enable (UNVERIFIED wiring, beyond the
    /// thesis: `hal_isreg::dio`): raised at the end of a successful [`crate::Firmware::startup`],
    /// dropped on every abrupt-stop / motor-off fault before the stop commands go to the
    /// LM628s, so a hung chip cannot keep its motor energised. `None` = not fitted (the
    /// thesis's machine). Needs `dio_base`; must differ from the loss-of-track input bits.
    /// Default line 8 ([`hal_isreg::dio::DEFAULT_SERVO_ENABLE_LINE`]).
    pub servo_enable_line: Option<u8>,
}

impl Default for PortMap {
    fn default() -> Self {
        Self {
            board_bases: DEFAULT_BOARD_BASES,
            adc_base: DEFAULT_ADC_BASE,
            pit_base: DEFAULT_PIT_BASE,
            dio_base: Some(DEFAULT_DIO_BASE),
            broadcast_stt_port: None,
            servo_enable_line: Some(hal_isreg::dio::DEFAULT_SERVO_ENABLE_LINE),
        }
    }
}

/// LM628 servo settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoConfig {
    /// PID gains per motor for the position modes (idle hold, point-to-point, Cartesian path).
    pub position_gains: [FilterParams; MOTORS],
    /// PID gains per motor for the force-control modes. **`ki` must be 0**: an integral term in
    /// the inner loop integrates away the position error that produces the contact force (§3,
    /// the thesis's conclusion); [`FirmwareConfig::validate`] rejects anything else.
    pub force_gains: [FilterParams; MOTORS],
    /// MSKI mask written at start-up (bits 1–6 enable sources onto HI; default 0: polled).
    pub interrupt_mask: u16,
    /// Excessive-position-error threshold, counts (LPEI: the chip flags it, the supervisor turns
    /// the motors off). Default 2000 counts ≈ 176 motor degrees (UNVERIFIED).
    pub error_threshold_counts: u16,
    /// Acceleration per motor, motor deg/s². Loaded **once** at start-up and never again
    /// (reloading it while a channel moves makes the next STT fail with a command error).
    pub accel_deg_s2: [f64; MOTORS],
    /// Point-to-point cruise speed per motor at `speed_fraction = 1`, motor deg/s.
    pub ptp_speed_deg_s: [f64; MOTORS],
    /// A point-to-point move is done when every motor is within this many counts of its target.
    pub ptp_done_tolerance_counts: u32,
    /// LM628 sample period, s (docs/reference/hardware.md §5.1: default 1/640 s). Scales the 16.16 words.
    pub lm628_sample_period_s: f64,
}

impl Default for ServoConfig {
    fn default() -> Self {
        let pos = FilterParams {
            kp: 40,
            ki: 2,
            kd: 200,
            il: 1000,
            ds: 0,
        };
        let force = FilterParams {
            ki: 0,
            il: 0,
            ..pos
        };
        Self {
            position_gains: [pos; MOTORS],
            force_gains: [force; MOTORS],
            interrupt_mask: 0,
            error_threshold_counts: 2000,
            accel_deg_s2: [20_000.0; MOTORS],
            ptp_speed_deg_s: [3_600.0; MOTORS],
            ptp_done_tolerance_counts: 8,
            lm628_sample_period_s: 1.0 / 640.0,
        }
    }
}

/// In which axes the JR3 channels are expressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SensorFrame {
    /// Sensor axes parallel to the base axes (the thesis: constant tool orientation during
    /// force control). Tool weight is removed exactly by the taring; no rotation is applied.
    #[default]
    BaseAligned,
    /// Sensor axes are the flange (tool) axes of the forward kinematics: the force is rotated
    /// into base axes with the measured orientation, and the tool weight's change of projection
    /// since the taring is compensated.
    Flange,
}

/// The 3rd-order force low-pass of §5 (or another design).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ForceFilterSpec {
    /// `butter(order, cutoff)` designed at the cycle rate (bilinear, pre-warped). The default
    /// `order = 3, cutoff = 5 Hz` reproduces (5.1) at 4.9 ms and (5.2) at 1/120 s.
    Butterworth {
        /// Filter order (1…8).
        order: usize,
        /// Cut-off, Hz.
        cutoff_hz: f64,
    },
    /// Given coefficients (e.g. [`mrac::Iir::thesis_5_1`] with its printed rounding).
    Coefficients(mrac::Iir),
    /// No filtering.
    None,
}

/// Force sensor (JR3 through the Burr-Brown A/D card).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorConfig {
    /// A/D channels and volts → N, N·m scaling (default Fx, Fy 11 N/V, Fz 22 N/V, Mz 1 N·m/V).
    pub scaling: Jr3Scaling,
    /// Per-axis sign (±1) applied to Fx, Fy, Fz so that the result is **the force the tool
    /// exerts on the environment**, in sensor axes (pressing down on a table gives Fz < 0 in
    /// base axes). Default `[1, 1, 1]`.
    pub sign: [f64; 3],
    /// Axes of the sensor channels.
    pub frame: SensorFrame,
    /// Samples averaged for the bias at start-up (taring), ≥ 1.
    pub tare_samples: u32,
    /// Tool mass behind the sensor, kg (gravity compensation; beyond the thesis).
    pub tool_mass_kg: f64,
    /// Tool centre of gravity in sensor axes, mm.
    pub tool_cog_mm: [f64; 3],
    /// Gravitational acceleration, m/s².
    pub gravity_m_s2: f64,
    /// Force low-pass per axis.
    pub filter: ForceFilterSpec,
}

impl Default for SensorConfig {
    fn default() -> Self {
        Self {
            scaling: Jr3Scaling::default(),
            sign: [1.0; 3],
            frame: SensorFrame::BaseAligned,
            tare_samples: 32,
            tool_mass_kg: 0.0,
            tool_cog_mm: [0.0; 3],
            gravity_m_s2: 9.80665,
            filter: ForceFilterSpec::Butterworth {
                order: 3,
                cutoff_hz: 5.0,
            },
        }
    }
}

/// Cartesian path tracking by velocity control.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathConfig {
    /// Velocity resolution (task-space weighting, singularity damping) of (2.69).
    pub velocity: VelocityConfig,
    /// Position feedback gain `kx`, 1/s: `du = ΔXC/Δt + kx (XC_prev − X)`. 0 gives the
    /// thesis's pure `ΔXC/Δt` (open-loop integration of the pseudo-inverse; drifts by the
    /// linearisation error). Default 4 /s (UNVERIFIED).
    pub position_gain_per_s: f64,
    /// Orientation-hold gain, 1/s (angular velocity per rad of orientation error).
    pub orientation_gain_per_s: f64,
    /// Path acceleration of the trapezoidal speed profile along lines and circles, mm/s².
    pub accel_mm_s2: f64,
}

impl Default for PathConfig {
    fn default() -> Self {
        Self {
            velocity: VelocityConfig::DEFAULT,
            position_gain_per_s: 4.0,
            orientation_gain_per_s: 4.0,
            accel_mm_s2: 500.0,
        }
    }
}

/// Limits watched by the supervisor (see [`crate::FaultKind`] for the reactions).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupervisorLimits {
    /// Workspace box of the tool point, lower corner, mm (base axes).
    pub workspace_min_mm: [f64; 3],
    /// Workspace box, upper corner, mm.
    pub workspace_max_mm: [f64; 3],
    /// Largest commanded motor speed, motor deg/s (default 18 000 = 50 rev/s, docs/reference/hardware.md §3).
    pub max_motor_speed_deg_s: [f64; MOTORS],
    /// Largest commanded tool speed, mm/s (default 1000, docs/reference/hardware.md §3).
    pub max_tcp_speed_mm_s: f64,
    /// Protective stop when any tared force component exceeds this, N (default 150).
    pub force_limit_n: f64,
    /// A sensor whose four A/D readings stay bit-identical for this many cycles during force
    /// control is "stuck" (0 = off; default 0 because a noise-free emulated A/D legitimately
    /// repeats codes).
    pub stuck_cycles: u32,
    /// Contact-loss detection in 3-axis force control ([`crate::FaultKind::ContactLost`]):
    /// `|F_z|` below this, N (default 2) …
    pub contact_loss_n: f64,
    /// … for this many consecutive cycles (0 = off, the default: the thesis's impacts may
    /// bounce; `sim faults` uses 30 = 0.25 s at 120 Hz).
    pub contact_loss_cycles: u32,
    /// Cycle compute time above which the cycle counts as overrun, s (`None` = the period).
    pub overrun_budget_s: Option<f64>,
    /// DIO input bit (0…31) of each motor's resolver module loss-of-track/servo-off signal.
    pub loss_of_track_bits: [u8; MOTORS],
    /// `true`: a 1 on the line means loss of track (default); `false`: active low.
    pub loss_of_track_active_high: bool,
}

impl Default for SupervisorLimits {
    fn default() -> Self {
        Self {
            workspace_min_mm: [-1400.0, -1400.0, 0.0],
            workspace_max_mm: [1400.0, 1400.0, 1800.0],
            max_motor_speed_deg_s: [18_000.0; MOTORS],
            max_tcp_speed_mm_s: 1000.0,
            force_limit_n: 150.0,
            stuck_cycles: 0,
            contact_loss_n: 2.0,
            contact_loss_cycles: 0,
            overrun_budget_s: None,
            loss_of_track_bits: [0, 1, 2, 3, 4],
            loss_of_track_active_high: true,
        }
    }
}

/// The whole firmware configuration. Build one from a preset ([`Self::thesis_5_1`],
/// [`Self::thesis_5_2`], `Default` = §5.2), change fields, and hand it to
/// [`crate::Firmware::new`], which validates it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirmwareConfig {
    /// The robot description (DH lengths, linkages, joint limits, tool offset).
    pub robot: Irb6,
    /// Control cycle period, s (4.9 ms for §5.1, 1/120 s for §5.2).
    pub cycle_period_s: f64,
    /// LM628 channel (0…5) of motor `i` (default motor i → channel i).
    pub channel_of_motor: [u8; MOTORS],
    /// Port map.
    pub ports: PortMap,
    /// LM628 settings.
    pub servo: ServoConfig,
    /// Force sensor.
    pub sensor: SensorConfig,
    /// Path tracking.
    pub path: PathConfig,
    /// Supervisor limits.
    pub limits: SupervisorLimits,
}

impl Default for FirmwareConfig {
    fn default() -> Self {
        Self::thesis_5_2()
    }
}

/// `v` finite and `> 0`, else [`ConfigError::NotPositive`] naming `field`.
fn positive(field: &'static str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::NotPositive { field, value: v })
    }
}

impl FirmwareConfig {
    /// §5.2: 120 Hz cycle, velocity-mode path and 3-axis force control.
    #[must_use]
    pub fn thesis_5_2() -> Self {
        Self {
            robot: Irb6::DEFAULT,
            cycle_period_s: PERIOD_SEC5_2_S,
            channel_of_motor: [0, 1, 2, 3, 4],
            ports: PortMap::default(),
            servo: ServoConfig::default(),
            sensor: SensorConfig::default(),
            path: PathConfig::default(),
            limits: SupervisorLimits::default(),
        }
    }

    /// §5.1: 4.9 ms cycle (joint 3 in position mode, 1-DOF force control along z).
    #[must_use]
    pub fn thesis_5_1() -> Self {
        Self {
            cycle_period_s: PERIOD_SEC5_1_S,
            ..Self::thesis_5_2()
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// The first [`ConfigError`] found.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.validate_timing()?;
        self.validate_channels()?;
        self.validate_servo()?;
        self.validate_sensor()?;
        self.validate_path()?;
        self.validate_limits()
    }

    /// The cycle period (0, 50 ms] and the LM628 sample period.
    fn validate_timing(&self) -> Result<(), ConfigError> {
        positive("cycle_period_s", self.cycle_period_s)?;
        if self.cycle_period_s > 0.05 {
            return Err(ConfigError::OutOfRange {
                field: "cycle_period_s",
                value: self.cycle_period_s,
                min: 0.0,
                max: 0.05,
            });
        }
        positive(
            "servo.lm628_sample_period_s",
            self.servo.lm628_sample_period_s,
        )
    }

    /// Every motor on its own existing channel.
    fn validate_channels(&self) -> Result<(), ConfigError> {
        for (i, &ch) in self.channel_of_motor.iter().enumerate() {
            if usize::from(ch) >= hal_isreg::isreg::CHANNELS {
                return Err(ConfigError::InvalidChannel {
                    motor: i as u8,
                    channel: ch,
                });
            }
            for &other in &self.channel_of_motor[..i] {
                if other == ch {
                    return Err(ConfigError::DuplicateChannel { channel: ch });
                }
            }
        }
        Ok(())
    }

    /// No `ki` in force mode, the error threshold, per-motor speeds and accelerations, the
    /// loss-of-track bits.
    fn validate_servo(&self) -> Result<(), ConfigError> {
        for (i, g) in self.servo.force_gains.iter().enumerate() {
            if g.ki != 0 {
                return Err(ConfigError::IntegralInForceMode {
                    motor: i as u8,
                    ki: g.ki,
                });
            }
        }
        if self.servo.error_threshold_counts > hal_isreg::lm628::ERROR_THRESHOLD_MAX {
            return Err(ConfigError::OutOfRange {
                field: "servo.error_threshold_counts",
                value: f64::from(self.servo.error_threshold_counts),
                min: 0.0,
                max: f64::from(hal_isreg::lm628::ERROR_THRESHOLD_MAX),
            });
        }
        for i in 0..MOTORS {
            positive("servo.accel_deg_s2", self.servo.accel_deg_s2[i])?;
            positive("servo.ptp_speed_deg_s", self.servo.ptp_speed_deg_s[i])?;
            positive(
                "limits.max_motor_speed_deg_s",
                self.limits.max_motor_speed_deg_s[i],
            )?;
            if self.limits.loss_of_track_bits[i] > 31 {
                return Err(ConfigError::OutOfRange {
                    field: "limits.loss_of_track_bits",
                    value: f64::from(self.limits.loss_of_track_bits[i]),
                    min: 0.0,
                    max: 31.0,
                });
            }
        }
        Ok(())
    }

    /// Signs ±1, taring, tool mass and CoG, gravity, scaling, A/D channels, the filter design.
    fn validate_sensor(&self) -> Result<(), ConfigError> {
        let s = &self.sensor;
        for &g in &s.sign {
            if g != 1.0 && g != -1.0 {
                return Err(ConfigError::OutOfRange {
                    field: "sensor.sign",
                    value: g,
                    min: -1.0,
                    max: 1.0,
                });
            }
        }
        if s.tare_samples == 0 {
            return Err(ConfigError::NotPositive {
                field: "sensor.tare_samples",
                value: 0.0,
            });
        }
        if !(s.tool_mass_kg.is_finite() && s.tool_mass_kg >= 0.0) {
            return Err(ConfigError::NotPositive {
                field: "sensor.tool_mass_kg",
                value: s.tool_mass_kg,
            });
        }
        if s.tool_cog_mm.iter().any(|v| !v.is_finite()) {
            return Err(ConfigError::NonFinite {
                field: "sensor.tool_cog_mm",
            });
        }
        positive("sensor.gravity_m_s2", s.gravity_m_s2)?;
        for v in [
            s.scaling.fx_n_per_v,
            s.scaling.fy_n_per_v,
            s.scaling.fz_n_per_v,
            s.scaling.mz_nm_per_v,
        ] {
            positive("sensor.scaling", v)?;
        }
        for &c in &s.scaling.channels {
            if usize::from(c) >= hal_isreg::adc::ADC_CHANNELS {
                return Err(ConfigError::OutOfRange {
                    field: "sensor.scaling.channels",
                    value: f64::from(c),
                    min: 0.0,
                    max: 7.0,
                });
            }
        }
        self.force_filter().map(|_| ())
    }

    /// Path gains ≥ 0, path acceleration > 0.
    fn validate_path(&self) -> Result<(), ConfigError> {
        let p = &self.path;
        for (name, v) in [
            ("path.position_gain_per_s", p.position_gain_per_s),
            ("path.orientation_gain_per_s", p.orientation_gain_per_s),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ConfigError::NotPositive {
                    field: name,
                    value: v,
                });
            }
        }
        positive("path.accel_mm_s2", p.accel_mm_s2)
    }

    /// The workspace box, tool speed and force limits, the servo-enable line, contact loss,
    /// the overrun budget.
    fn validate_limits(&self) -> Result<(), ConfigError> {
        let l = &self.limits;
        for k in 0..3 {
            if !(l.workspace_min_mm[k].is_finite()
                && l.workspace_max_mm[k].is_finite()
                && l.workspace_min_mm[k] < l.workspace_max_mm[k])
            {
                return Err(ConfigError::EmptyWorkspace { axis: k as u8 });
            }
        }
        positive("limits.max_tcp_speed_mm_s", l.max_tcp_speed_mm_s)?;
        positive("limits.force_limit_n", l.force_limit_n)?;
        if let Some(line) = self.ports.servo_enable_line {
            let lo_bits = l.loss_of_track_bits;
            if line >= hal_isreg::dio::DIO_LINES
                || self.ports.dio_base.is_none()
                || lo_bits.contains(&line)
            {
                return Err(ConfigError::OutOfRange {
                    field: "ports.servo_enable_line",
                    value: f64::from(line),
                    min: 0.0,
                    max: f64::from(hal_isreg::dio::DIO_LINES - 1),
                });
            }
        }
        positive("limits.contact_loss_n", l.contact_loss_n)?;
        if let Some(b) = l.overrun_budget_s {
            positive("limits.overrun_budget_s", b)?;
        }
        Ok(())
    }

    /// The force filter designed for this configuration's cycle rate.
    ///
    /// # Errors
    /// [`ConfigError::Filter`] for an impossible design (e.g. cut-off above Nyquist).
    pub fn force_filter(&self) -> Result<mrac::Iir, ConfigError> {
        match self.sensor.filter {
            ForceFilterSpec::Butterworth { order, cutoff_hz } => {
                mrac::Butterworth::lowpass(order, cutoff_hz, 1.0 / self.cycle_period_s)
                    .map_err(ConfigError::Filter)
            }
            ForceFilterSpec::Coefficients(iir) => Ok(iir),
            ForceFilterSpec::None => Ok(mrac::Iir::identity()),
        }
    }

    /// The LM628 sample period as the driver's unit type (validated by [`Self::validate`]).
    #[must_use]
    pub fn sample_period(&self) -> hal_isreg::units::SamplePeriod {
        hal_isreg::units::SamplePeriod::from_s(self.servo.lm628_sample_period_s)
            .unwrap_or(hal_isreg::units::SamplePeriod::DEFAULT)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_filter_is_the_printed_5_1_and_5_2_up_to_their_rounding() {
        // (5.2) is butter(3, 5 Hz) at the 1/120 s cycle; (5.1) is butter(3, 5 Hz) at 204 Hz
        // (docs/errata/mrac.md §5: at the nominal 4.9 ms, a2 = 2.43035 would print as 2.4303,
        // not 2.4301). Printed to 4 decimals (except (5.2)'s a2 = 2.083, 3 decimals): each
        // designed coefficient lies within half a unit of the printed last decimal.
        let mut sec5_1 = FirmwareConfig::thesis_5_1();
        sec5_1.cycle_period_s = 1.0 / 204.0;
        for (cfg, printed) in [
            (sec5_1, mrac::Iir::thesis_5_1()),
            (FirmwareConfig::thesis_5_2(), mrac::Iir::thesis_5_2()),
        ] {
            let f = cfg.force_filter().unwrap();
            for (a, b) in f
                .b()
                .iter()
                .zip(printed.b())
                .chain(f.a().iter().zip(printed.a()))
            {
                let half_unit = if *b == 2.083 { 0.5e-3 } else { 0.5e-4 };
                assert!(
                    (a - b).abs() <= half_unit + 1e-12,
                    "designed {a} vs printed {b}"
                );
            }
            assert!(
                (f.dc_gain() - 1.0).abs() < 1e-12,
                "designed, not rounded: DC gain 1"
            );
        }
        // the nominal 4.9 ms design differs from the print by 2.5 units in a2
        let nominal = FirmwareConfig::thesis_5_1().force_filter().unwrap();
        assert!((nominal.a()[2] - 2.4301).abs() > 2e-4);
    }

    #[test]
    fn an_integral_term_in_force_mode_is_rejected() {
        let mut cfg = FirmwareConfig::thesis_5_2();
        assert_eq!(cfg.validate(), Ok(()));
        cfg.servo.force_gains[3].ki = 1;
        assert_eq!(
            cfg.validate(),
            Err(ConfigError::IntegralInForceMode { motor: 3, ki: 1 })
        );
        // the position modes may integrate
        let mut cfg = FirmwareConfig::thesis_5_2();
        cfg.servo.position_gains[3].ki = 10;
        assert_eq!(cfg.validate(), Ok(()));
    }

    #[test]
    fn invalid_configurations_are_named() {
        let base = FirmwareConfig::thesis_5_1;
        type Case = (fn(&mut FirmwareConfig), &'static str);
        let cases: [Case; 9] = [
            (|c| c.cycle_period_s = 0.0, "cycle_period_s"),
            (|c| c.cycle_period_s = f64::NAN, "cycle_period_s"),
            (|c| c.channel_of_motor = [0, 1, 2, 3, 6], "channel"),
            (|c| c.channel_of_motor = [0, 1, 2, 3, 3], "two motors"),
            (|c| c.sensor.sign = [1.0, 0.5, 1.0], "sensor.sign"),
            (|c| c.sensor.tare_samples = 0, "tare_samples"),
            (|c| c.limits.workspace_min_mm[1] = 2000.0, "workspace"),
            (
                |c| {
                    c.sensor.filter = ForceFilterSpec::Butterworth {
                        order: 3,
                        cutoff_hz: 150.0,
                    }
                },
                "filter",
            ),
            (|c| c.servo.accel_deg_s2[0] = -1.0, "accel"),
        ];
        for (f, word) in cases {
            let mut c = base();
            f(&mut c);
            let e = c.validate().expect_err(word);
            let msg = std::format!("{e}");
            assert!(msg.contains(word), "{msg:?} should name {word:?}");
        }
    }
}
