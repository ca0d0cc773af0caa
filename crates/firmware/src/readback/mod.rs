//! Cycle stage 6 (docs/architecture.md), the read-back: RDRP → motor angles → joint angles
//! ((2.5)–(2.19)) → forward kinematics (2.28) for the next cycle; the LM628 status bytes
//! (position error, command error, motor off), the resolver modules' loss-of-track lines (DIO),
//! joint limits and workspace.
//!
//! Each check returns its fault as a value; [`Firmware::read_back`] hands it to the supervisor
//! before the next bus access (a stop must reach the chips before the next read, and a motor
//! turned off by the reaction is not *unexpectedly* off).

use crate::clock::CycleClock;
use crate::config::MOTORS;
use crate::cycle::values::CycleValues;
use crate::fault::FaultKind;
use crate::firmware::Firmware;
use crate::supervisor::state::Fault;
use hal_isreg::IoBus;
use hal_isreg::lm628::status;

pub(crate) mod state;

use self::state::{first_violation, loss_of_track, status_faults, workspace};

impl<K: CycleClock> Firmware<K> {
    /// Stage 6: RDRP → motor → joint → FK; status bytes; loss of track; joint limits and
    /// workspace. Every fault goes to the supervisor before the next bus access.
    pub(crate) fn read_back<B: IoBus + ?Sized>(&mut self, bus: &mut B, cv: &mut CycleValues) {
        for m in 0..MOTORS {
            let r = self.io.drivers[m].read_real_position(bus);
            match r {
                Ok(c) => self.pose.motor_counts[m] = c,
                Err(_) => {
                    let f = self.io.bus_timeout(m);
                    self.supervise(bus, cv, f);
                }
            }
        }
        if self.pose.update(&self.robot).is_err() {
            self.supervise(bus, cv, Fault::new(FaultKind::Kinematics, 0.0));
        }
        for m in 0..MOTORS {
            let s = self.io.drivers[m].read_status(bus);
            cv.lm628_status[m] = u32::from(s);
            for f in status_faults(s, m).into_iter().flatten() {
                self.supervise(bus, cv, f);
            }
            // after the reactions above: a motor their stop turned off is expected to be off
            if let Some(f) = self.unexpected_motor_off(s, m) {
                self.supervise(bus, cv, f);
            }
        }
        if let Some(dio) = self.io.dio {
            // a line reads input OR latch: the firmware's own outputs (the servo-power
            // enable) are masked out of the recorded inputs
            let lines = dio.read_inputs(bus) & !self.io.dio_latch;
            cv.dio_inputs = lines;
            if let Some(m) = loss_of_track(&self.cfg.limits, lines) {
                let f = Fault::new(FaultKind::LossOfTrack, (m + 1) as f64);
                self.supervise(bus, cv, f);
            }
        }
        if !self.robot.within_limits(&self.pose.q_rad) {
            let j = first_violation(&self.robot, &self.pose.q_rad);
            self.supervise(bus, cv, Fault::new(FaultKind::JointLimit, j));
        }
        if let Err(f) = workspace(&self.cfg.limits, &self.pose.x_mm) {
            self.supervise(bus, cv, f);
        }
    }

    /// LM628 status bit 7 (motor off) of motor `m` while the firmware had not turned it off;
    /// judged from the cycle after the STT that turned it on (it takes effect at the chip's
    /// next sample). A missing board (0xFF) is not judged here.
    fn unexpected_motor_off(&self, s: u8, m: usize) -> Option<Fault> {
        let settled = self.program.cycle > self.io.motor_on_cycle;
        (s & status::MOTOR_OFF != 0 && !self.io.motors_off && settled && s != 0xFF)
            .then(|| Fault::new(FaultKind::UnexpectedMotorOff, (m + 1) as f64))
    }
}
