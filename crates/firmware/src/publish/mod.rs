//! The end of the cycle: the [`StateRecord`] is filled, in one place, from the values the
//! stages returned ([`CycleValues`]), the read-back pose and the controller fields as last shown
//! ([`Shown`]: a mode that does not compute a field leaves it as it was, e.g. the adaptive
//! parameters after a fault).

use crate::clock::CycleClock;
use crate::cycle::values::CycleValues;
use crate::firmware::Firmware;
use crate::record::{Mode, StateRecord, flags};

pub(crate) mod state;

use self::state::Shown;

impl<K: CycleClock> Firmware<K> {
    /// The cycle's record from the stages' values.
    pub(crate) fn publish(&mut self, cv: &CycleValues) {
        let (s, p) = (&self.shown, &self.pose);
        let mut fl = cv.flags;
        if self.io.motors_off {
            fl |= flags::MOTORS_OFF;
        }
        if self.io.servo_enable_line.is_some() && !self.io.servo_power {
            fl |= flags::SERVO_POWER_OFF;
        }
        self.rec = StateRecord {
            time_s: cv.time_s,
            q_rad: p.q_rad,
            motor_deg: p.motor_deg,
            x_mm: p.x_mm,
            rpy_rad: p.rpy_rad(),
            x_desired_mm: s.x_desired_mm,
            xc_mm: s.xc_mm,
            x_ref_mm: s.x_ref_mm,
            force_raw_n: cv.force.raw_n,
            force_n: cv.force.force_n,
            force_filtered_n: cv.force.filtered_n,
            force_ref_n: s.force_ref_n,
            e_n: s.e_n,
            em_n: s.em_n,
            f_mm: s.f_mm,
            kp_mm_per_n: s.kp_mm_per_n,
            kd_mm_s_per_n: s.kd_mm_s_per_n,
            motor_rate_cmd_deg_s: cv.motor_rate_cmd_deg_s,
            motor_target_deg: s.motor_target_deg,
            manipulability: s.manipulability,
            compute_time_s: cv.compute_time_s,
            period_measured_s: cv.period_measured_s,
            cycle: cv.cycle,
            faults_total: self.supervisor.log.total(),
            mode: self.program.mode.code(),
            fault_bits: self.supervisor.fault_bits,
            new_fault_bits: cv.new_fault_bits,
            flags: fl,
            velocity_word: cv.velocity_word,
            lm628_status: cv.lm628_status,
            dio_inputs: cv.dio_inputs,
            compute_ticks: cv.compute_ticks,
        };
    }

    /// The record after a successful start-up: the pose read back, mode idle, nothing else.
    pub(crate) fn publish_startup(&mut self) {
        let p = &self.pose;
        self.shown = Shown::default();
        self.rec = StateRecord {
            q_rad: p.q_rad,
            motor_deg: p.motor_deg,
            x_mm: p.x_mm,
            rpy_rad: p.rpy_rad(),
            mode: Mode::Idle.code(),
            ..StateRecord::default()
        };
    }
}
