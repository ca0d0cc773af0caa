//! Start-up of the I/O boards (docs/reference/hardware.md §2–§5) and the taring: exactly the bytes a real
//! program sends through the drivers.

use hal_isreg::IoBus;
use hal_isreg::lm628::driver::{DriverError, InitParams, Trajectory};
use hal_isreg::units::velocity_word_from_deg_s;

use crate::clock::CycleClock;
use crate::config::MOTORS;
use crate::error::StartupError;
use crate::firmware::Firmware;
use crate::modes::Motion;
use crate::readback::state::loss_of_track;
use crate::record::Mode;
use crate::sense::tare;
use crate::supervisor::state::Supervisor;

impl<K: CycleClock> Firmware<K> {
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
        self.program.started = false;
        self.program.mode = Mode::Off;
        self.io.set_servo_power(bus, false);
        self.init_boards(bus)?;
        self.hold_home(bus)?;
        self.clock.init(bus);
        if let Some(dio) = self.io.dio {
            let lines = dio.read_inputs(bus);
            if let Some(m) = loss_of_track(&self.cfg.limits, lines) {
                return Err(StartupError::LossOfTrack { motor: m as u8 });
            }
        }
        // read back the home position first (the orientation is needed for the tool weight)
        for m in 0..MOTORS {
            let ch = self.cfg.channel_of_motor[m];
            self.pose.motor_counts[m] = self.io.drivers[m]
                .read_real_position(bus)
                .map_err(|error| StartupError::Lm628 { channel: ch, error })?;
        }
        self.pose
            .update(&self.robot)
            .map_err(StartupError::Kinematics)?;
        let bias = tare(bus, &self.io.adc, &self.cfg.sensor)?;
        self.sensor.tared(bias, self.pose.rotation);
        self.history.restart(self.pose.x_mm, self.pose.rotation);
        self.program.motion = Motion::None;
        self.pending = Default::default();
        self.supervisor = Supervisor::new();
        self.program.cycle = 0;
        self.program.last_tick = None;
        self.io.motor_on_cycle = 0;
        self.io.accel_safe = true;
        self.program.mode = Mode::Idle;
        self.program.started = true;
        self.publish_startup();
        // everything is initialised: the servo power stages may be energised
        self.io.set_servo_power(bus, true);
        Ok(())
    }

    /// Step 1: per channel status → RESET … DFH.
    fn init_boards<B: IoBus + ?Sized>(&mut self, bus: &mut B) -> Result<(), StartupError> {
        for m in 0..MOTORS {
            let d = self.io.drivers[m];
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
        Ok(())
    }

    /// Step 2: LTRJ (acceleration, speed, home) on every channel, then STT.
    fn hold_home<B: IoBus + ?Sized>(&mut self, bus: &mut B) -> Result<(), StartupError> {
        for m in 0..MOTORS {
            let ch = self.cfg.channel_of_motor[m];
            let v =
                velocity_word_from_deg_s(self.cfg.servo.ptp_speed_deg_s[m], self.io.sample_period)
                    .map_err(|e| StartupError::Lm628 {
                        channel: ch,
                        error: DriverError::from(e),
                    })?;
            let t = Trajectory::position_move(self.io.accel_word[m], v, 0);
            self.io.drivers[m]
                .ltrj(bus, &t)
                .map_err(|error| StartupError::Lm628 { channel: ch, error })?;
        }
        self.io
            .start_all(bus)
            .map_err(|(m, error)| StartupError::Lm628 {
                channel: self.cfg.channel_of_motor[m],
                error,
            })?;
        self.io.motors_on(self.program.cycle);
        Ok(())
    }
}
