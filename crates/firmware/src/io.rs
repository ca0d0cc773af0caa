//! The I/O boards as the program drives them (docs/reference/hardware.md §2–§5): the five LM628 drivers of the
//! ISREG-2 boards, the Burr-Brown A/D and DIO, the servo-power enable line, and the LM628
//! commands every stage shares — gains (LFIL + UDF), start (STT, or one broadcast STT), stop
//! (LTRJ stop bit + STT) and hold.
//!
//! These are mechanisms, not decisions: *when* to stop is the supervisor's decision
//! ([`crate::supervisor`]) or the operator's ([`crate::Firmware::request_stop`]).

use hal_isreg::IoBus;
use hal_isreg::adc::AdcDriver;
use hal_isreg::dio::DioDriver;
use hal_isreg::isreg::channel_ports;
use hal_isreg::lm628::driver::{DriverError, Lm628Driver, Load, Trajectory};
use hal_isreg::lm628::{ChipPorts, FilterParams, StopKind, TrajMode, opcode};
use hal_isreg::units::{SamplePeriod, velocity_word_from_deg_s};

use crate::config::{FirmwareConfig, MOTORS};
use crate::error::ConfigError;
use crate::supervisor::state::Fault;

/// The boards and what the program knows about their state.
#[derive(Debug, Clone)]
pub(crate) struct Io {
    /// LM628 driver of motor `i` (channel `channel_of_motor[i]`).
    pub(crate) drivers: [Lm628Driver; MOTORS],
    /// LM628 channel of motor `i` (fault values name the channel).
    pub(crate) channel_of_motor: [u8; MOTORS],
    /// The JR3 A/D card.
    pub(crate) adc: AdcDriver,
    /// The 32-line digital I/O block, when wired.
    pub(crate) dio: Option<DioDriver>,
    /// Shadow of the DIO output latch (the servo-power enable line).
    pub(crate) dio_latch: u32,
    /// The servo-power enable output line, when fitted.
    pub(crate) servo_enable_line: Option<u8>,
    /// The servo-power enable output is high.
    pub(crate) servo_power: bool,
    /// Shared-CS command port reaching every LM628 at once, when fitted.
    pub(crate) broadcast_stt_port: Option<u16>,
    /// The LM628 sample period (scales the 16.16 words).
    pub(crate) sample_period: SamplePeriod,
    /// The acceleration word of each motor (loaded only while `accel_safe`).
    pub(crate) accel_word: [u32; MOTORS],
    /// No channel is in velocity mode or mid-profile, so an LTRJ may (re)load the acceleration
    /// without the next STT failing with a command error.
    pub(crate) accel_safe: bool,
    /// The firmware turned the motors off (or has not started them yet).
    pub(crate) motors_off: bool,
    /// The cycle of the last STT that turned the motors on.
    pub(crate) motor_on_cycle: u64,
}

impl Io {
    /// The drivers of `cfg`'s channel map; the acceleration words checked against the LM628
    /// word range.
    pub(crate) fn new(cfg: &FirmwareConfig) -> Result<Self, ConfigError> {
        let sample_period = cfg.sample_period();
        let mut drivers = [Lm628Driver::new(ChipPorts {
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
            *w = hal_isreg::units::accel_word_from_deg_s2(a, sample_period).map_err(|_| {
                ConfigError::OutOfRange {
                    field: "servo.accel_deg_s2",
                    value: a,
                    min: 0.0,
                    max: hal_isreg::units::deg_s2_from_accel_word(
                        hal_isreg::lm628::VEL_ACC_MAX_WORD,
                        sample_period,
                    ),
                }
            })?;
        }
        Ok(Self {
            drivers,
            channel_of_motor: cfg.channel_of_motor,
            adc: AdcDriver::new(cfg.ports.adc_base),
            dio: cfg.ports.dio_base.map(DioDriver::new),
            dio_latch: 0,
            servo_enable_line: cfg.ports.servo_enable_line,
            servo_power: false,
            broadcast_stt_port: cfg.ports.broadcast_stt_port,
            sample_period,
            accel_word,
            accel_safe: false,
            motors_off: true,
            motor_on_cycle: 0,
        })
    }

    /// [`crate::FaultKind::BusTimeout`] of motor `m`'s channel.
    pub(crate) fn bus_timeout(&self, m: usize) -> Fault {
        let ch = self.channel_of_motor.get(m).copied().unwrap_or(0);
        Fault::bus_timeout(ch)
    }

    /// STT on every channel (one broadcast byte if configured).
    pub(crate) fn start_all<B: IoBus + ?Sized>(
        &self,
        bus: &mut B,
    ) -> Result<(), (usize, DriverError)> {
        if let Some(port) = self.broadcast_stt_port {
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

    /// [`Self::start_all`] with a failing channel as its [`crate::FaultKind::BusTimeout`].
    pub(crate) fn start_all_or_fault<B: IoBus + ?Sized>(&self, bus: &mut B) -> Result<(), Fault> {
        self.start_all(bus).map_err(|(m, _)| self.bus_timeout(m))
    }

    /// LFIL + UDF with the position or force gains on every channel.
    pub(crate) fn load_gains<B: IoBus + ?Sized>(
        &self,
        bus: &mut B,
        cfg: &FirmwareConfig,
        force: bool,
    ) -> Result<(), Fault> {
        for m in 0..MOTORS {
            let g: FilterParams = if force {
                cfg.servo.force_gains[m]
            } else {
                cfg.servo.position_gains[m]
            };
            let d = self.drivers[m];
            if d.lfil(bus, &g).and_then(|()| d.udf(bus)).is_err() {
                return Err(self.bus_timeout(m));
            }
        }
        Ok(())
    }

    /// LTRJ stop (`kind`, in `mode`) on every channel + STT; errors are ignored (best effort
    /// on a failing bus: a hung chip must not keep the others from stopping).
    pub(crate) fn issue_stop<B: IoBus + ?Sized>(
        &mut self,
        bus: &mut B,
        mode: TrajMode,
        kind: StopKind,
    ) {
        for d in &self.drivers {
            let _ = d.ltrj(bus, &Trajectory::stop(mode, kind));
        }
        if let Some(port) = self.broadcast_stt_port {
            bus.write_u8(port, opcode::STT);
        } else {
            for d in &self.drivers {
                let _ = d.stt(bus);
            }
        }
        self.accel_safe = false;
        if kind == StopKind::MotorOff {
            self.motors_off = true;
        }
    }

    /// Position mode, target `counts`, at the point-to-point cruise speed on every channel,
    /// then STT (best effort): the motors hold there.
    pub(crate) fn hold_at<B: IoBus + ?Sized>(
        &mut self,
        bus: &mut B,
        cfg: &FirmwareConfig,
        counts: &[i32; MOTORS],
        cycle: u64,
    ) {
        for m in 0..MOTORS {
            let v = velocity_word_from_deg_s(cfg.servo.ptp_speed_deg_s[m], self.sample_period)
                .unwrap_or(1);
            let t = Trajectory {
                mode: TrajMode::Position,
                stop: None,
                accel: None,
                velocity: Some(Load::absolute(v)),
                position: Some(Load::absolute(counts[m])),
            };
            let _ = self.drivers[m].ltrj(bus, &t);
        }
        let _ = self.start_all(bus);
        self.motors_on(cycle);
    }

    /// The acceleration word for an LTRJ of motor `m`, only while that is safe (see
    /// `accel_safe`): the first LTRJ after start-up or after a finished point-to-point move.
    pub(crate) fn accel_load(&self, m: usize) -> Option<Load<u32>> {
        if self.accel_safe {
            self.accel_word.get(m).map(|&w| Load::absolute(w))
        } else {
            None
        }
    }

    /// Drives the servo-power enable output (one DIO port write when it changes; nothing when
    /// not fitted). Allocates nothing.
    pub(crate) fn set_servo_power<B: IoBus + ?Sized>(&mut self, bus: &mut B, on: bool) {
        let (Some(dio), Some(line)) = (self.dio, self.servo_enable_line) else {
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

    /// The motors were started in `cycle` (unless they were on already).
    pub(crate) fn motors_on(&mut self, cycle: u64) {
        if self.motors_off {
            self.motors_off = false;
            self.motor_on_cycle = cycle;
        }
    }
}
