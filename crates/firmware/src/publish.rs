//! The end of the cycle: the [`StateRecord`] is filled, in one place, from the values the
//! stages returned ([`CycleValues`]), the read-back pose and the controller fields as last shown
//! ([`Shown`]: a mode that does not compute a field leaves it as it was, e.g. the adaptive
//! parameters after a fault).

use mrac::AxisState;

use crate::clock::CycleClock;
use crate::config::MOTORS;
use crate::cycle::CycleValues;
use crate::firmware::Firmware;
use crate::modes::ModeTrace;
use crate::output::OutputReport;
use crate::record::{Mode, StateRecord, flags};

/// The record's controller fields as last shown (axis arrays x, y, z; see [`StateRecord`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Shown {
    /// Desired trajectory, mm.
    pub(crate) x_desired_mm: [f64; 3],
    /// Control trajectory `XC`, mm.
    pub(crate) xc_mm: [f64; 3],
    /// Adaptive reference `xR` (3.8), mm.
    pub(crate) x_ref_mm: [f64; 3],
    /// Reference force `fR`, N.
    pub(crate) force_ref_n: [f64; 3],
    /// Force error `e` (3.3), N.
    pub(crate) e_n: [f64; 3],
    /// Reference-model output `em` (3.10), N.
    pub(crate) em_n: [f64; 3],
    /// Adaptive `f(t)` (3.38), mm.
    pub(crate) f_mm: [f64; 3],
    /// Adaptive `kp(t)`, mm/N.
    pub(crate) kp_mm_per_n: [f64; 3],
    /// Adaptive `kd(t)`, mm·s/N.
    pub(crate) kd_mm_s_per_n: [f64; 3],
    /// Commanded motor positions, motor degrees.
    pub(crate) motor_target_deg: [f64; MOTORS],
    /// μ of the last velocity resolution.
    pub(crate) manipulability: f64,
}

impl Shown {
    /// One axis controller's snapshot at record index `k` with its desired position.
    fn axis(&mut self, k: usize, s: &AxisState, xd: f64) {
        self.x_desired_mm[k] = xd;
        self.xc_mm[k] = s.xc_mm;
        self.x_ref_mm[k] = s.x_ref_mm;
        self.force_ref_n[k] = s.reference_force_n;
        self.e_n[k] = s.e_n;
        self.em_n[k] = s.em_n;
        self.f_mm[k] = s.f_mm;
        self.kp_mm_per_n[k] = s.kp_mm_per_n;
        self.kd_mm_s_per_n[k] = s.kd_mm_s_per_n;
    }

    /// What a mode step computed.
    pub(crate) fn mode(&mut self, t: &ModeTrace<'_>) {
        match t {
            ModeTrace::None => {}
            ModeTrace::PathPoint(x) => {
                self.x_desired_mm = *x;
                self.xc_mm = *x;
            }
            ModeTrace::Axis {
                k,
                state,
                x_desired_mm,
            } => {
                if *k < 3 {
                    self.axis(*k, state, *x_desired_mm);
                }
            }
            ModeTrace::Axes {
                states,
                x_desired_mm,
            } => {
                for k in 0..3 {
                    self.axis(k, states[k], x_desired_mm[k]);
                }
            }
            ModeTrace::Pid {
                x_desired_mm,
                xc_mm,
                force_ref_n,
                e_n,
            } => {
                self.x_desired_mm = *x_desired_mm;
                self.xc_mm = *xc_mm;
                self.x_ref_mm = *x_desired_mm;
                self.force_ref_n = *force_ref_n;
                self.e_n = *e_n;
            }
        }
    }

    /// What the output stage reported.
    pub(crate) fn output(&mut self, r: &OutputReport) {
        if let Some(mu) = r.manipulability {
            self.manipulability = mu;
        }
        if let Some(t) = r.motor_target_deg {
            self.motor_target_deg = t;
        }
    }
}

impl CycleValues {
    /// What the output stage sent.
    pub(crate) fn output(&mut self, r: &OutputReport) {
        if r.damped {
            self.flags |= flags::DAMPED;
        }
        self.velocity_word = r.velocity_word;
        self.motor_rate_cmd_deg_s = r.motor_rate_cmd_deg_s;
    }
}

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
