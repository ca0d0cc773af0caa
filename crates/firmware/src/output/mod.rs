//! Cycle stages 4–5 (docs/architecture.md), the output: a mode's [`Setpoint`] → the LM628 commands.
//!
//! - Velocity modes (path, 3-axis, PID): `du = ΔXC/Δt + kx (XC₋₂ − X)` plus the orientation
//!   hold → `dq = (JᵀJ)⁻¹Jᵀ du` by LU ((2.69)–(2.71), `kinematics::Irb6::resolve_velocity`) →
//!   motor rates (2.72)–(2.76) → 16.16 velocity words → LTRJ on every channel, then STT (all
//!   channels in one LM628 sample).
//! - §5.1: `XC` → (4.1) `q3` → the corrected (4.2) motor angle → LTRJ position + STT on joint
//!   3's channel only.
//! - The LM628 loads of starting a point-to-point move or the §5.1 mode.
//!
//! Every check (finite, workspace, tool and motor speed, joint limits, bus) returns a fault
//! before anything of the failing step is sent.

use crate::clock::CycleClock;
use crate::config::MOTORS;
use crate::fault::FaultKind;
use crate::firmware::Firmware;
use crate::modes::Setpoint;
use crate::modes::force_1dof::MOTOR3;
use crate::modes::ptp::PtpPlan;
use crate::readback::state::first_violation;
use crate::supervisor::state::Fault;
use hal_isreg::IoBus;
use hal_isreg::lm628::TrajMode;
use hal_isreg::lm628::driver::{Load, Trajectory};
use hal_isreg::units::{deg_to_counts, signed_velocity_from_deg_s, velocity_word_from_deg_s};
use kinematics::Solver;

pub(crate) mod state;

use self::state::{DEG_PER_RAD, OutputReport, Words, orientation_error};

impl<K: CycleClock> Firmware<K> {
    /// The output of setpoint `sp`.
    pub(crate) fn output<B: IoBus + ?Sized>(
        &mut self,
        bus: &mut B,
        sp: Setpoint,
    ) -> (OutputReport, Result<(), Fault>) {
        let mut rep = OutputReport::default();
        let r = match sp {
            Setpoint::Hold => Ok(()),
            Setpoint::PtpArrived => {
                self.io.accel_safe = true;
                Ok(())
            }
            Setpoint::PathFinished => self.zero_velocity(bus),
            Setpoint::Cartesian(xc) => self.velocity_output(bus, xc, &mut rep),
            Setpoint::OneDof(xc) => self.position_output_1dof(bus, xc, &mut rep),
        };
        (rep, r)
    }

    /// Velocity output of `XC`: checks, `du`, velocity resolution, words, LTRJ ×5 + STT.
    fn velocity_output<B: IoBus + ?Sized>(
        &mut self,
        bus: &mut B,
        xc: [f64; 3],
        rep: &mut OutputReport,
    ) -> Result<(), Fault> {
        let (words, rates) = self.velocity_words(xc, rep)?;
        for i in 0..MOTORS {
            let (w, fwd) = words[i];
            let mut t = Trajectory::velocity(w, fwd);
            t.accel = self.io.accel_load(i);
            if self.io.drivers[i].ltrj(bus, &t).is_err() {
                return Err(self.io.bus_timeout(i));
            }
            rep.velocity_word[i] = w;
            rep.motor_rate_cmd_deg_s[i] = rates[i];
        }
        self.io.start_all_or_fault(bus)?;
        self.io.motors_on(self.program.cycle);
        self.io.accel_safe = false;
        self.history.xc_prev2_mm = self.history.xc_prev_mm;
        self.history.xc_prev_mm = xc;
        Ok(())
    }

    /// `XC` → checked `du` → LU velocity resolution (2.69)–(2.71) → checked motor rates
    /// (2.72)–(2.76) → 16.16 words. μ and the solver go into `rep` as soon as known.
    fn velocity_words(&self, xc: [f64; 3], rep: &mut OutputReport) -> Result<Words, Fault> {
        let l = &self.cfg.limits;
        for k in 0..3 {
            if !xc[k].is_finite() {
                return Err(Fault::new(FaultKind::Controller, k as f64));
            }
            if !(xc[k] >= l.workspace_min_mm[k] && xc[k] <= l.workspace_max_mm[k]) {
                return Err(Fault::new(FaultKind::Workspace, xc[k]));
            }
        }
        let du = self.cartesian_rate(xc);
        let speed = libm::sqrt(du[0] * du[0] + du[1] * du[1] + du[2] * du[2]);
        if speed > l.max_tcp_speed_mm_s {
            return Err(Fault::new(FaultKind::SpeedLimit, speed));
        }
        let q = &self.pose.q_rad;
        let Ok(step) = self.robot.resolve_velocity(q, &du, &self.cfg.path.velocity) else {
            return Err(Fault::new(FaultKind::Kinematics, 0.0));
        };
        rep.manipulability = Some(step.manipulability);
        rep.damped = matches!(step.solver, Solver::DampedLeastSquares { .. });
        // the read-back q is one period old and this command acts for one more period
        let dt = self.cfg.cycle_period_s;
        let mut q_next = *q;
        for (qn, dq) in q_next.iter_mut().zip(step.dq_rad_s.iter()) {
            *qn += 2.0 * dq * dt;
        }
        if !self.robot.within_limits(&q_next) {
            let j = first_violation(&self.robot, &q_next);
            return Err(Fault::new(FaultKind::JointLimit, j));
        }
        let mut words = [(0u32, true); MOTORS];
        for i in 0..MOTORS {
            let rate = step.motor_rates_deg_s[i];
            if !(rate.abs() <= l.max_motor_speed_deg_s[i]) {
                return Err(Fault::new(FaultKind::SpeedLimit, rate));
            }
            match signed_velocity_from_deg_s(rate, self.io.sample_period) {
                Ok(w) => words[i] = w,
                Err(_) => return Err(Fault::new(FaultKind::SpeedLimit, rate)),
            }
        }
        Ok((words, step.motor_rates_deg_s))
    }

    /// `du`: the rate of `XC` plus the position feedback against the read-back `X` (which was
    /// taken one period before the start of this command's interval: compared with the target
    /// for that instant, `XC` two cycles back), and the orientation hold.
    fn cartesian_rate(&self, xc: [f64; 3]) -> [f64; 6] {
        let dt = self.cfg.cycle_period_s;
        let kx = self.cfg.path.position_gain_per_s;
        let h = &self.history;
        let mut du = [0.0; 6];
        for k in 0..3 {
            du[k] = (xc[k] - h.xc_prev_mm[k]) / dt + kx * (h.xc_prev2_mm[k] - self.pose.x_mm[k]);
        }
        let w = orientation_error(&h.hold_rotation, &self.pose.rotation);
        for k in 0..3 {
            du[3 + k] = self.cfg.path.orientation_gain_per_s * w[k];
        }
        du
    }

    /// Zero velocity words on every channel + STT (the end of a path).
    fn zero_velocity<B: IoBus + ?Sized>(&mut self, bus: &mut B) -> Result<(), Fault> {
        for i in 0..MOTORS {
            if self.io.drivers[i]
                .ltrj(bus, &Trajectory::velocity(0, true))
                .is_err()
            {
                return Err(self.io.bus_timeout(i));
            }
        }
        self.io.start_all_or_fault(bus)
    }

    /// §5.1 output: `XC` → (4.1) `q3` → corrected (4.2) motor angle → LTRJ position + STT on
    /// joint 3's channel only.
    fn position_output_1dof<B: IoBus + ?Sized>(
        &mut self,
        bus: &mut B,
        xc: f64,
        rep: &mut OutputReport,
    ) -> Result<(), Fault> {
        let dt = self.cfg.cycle_period_s;
        let speed = (xc - self.history.xc_prev_mm[2]).abs() / dt;
        if !(speed <= self.cfg.limits.max_tcp_speed_mm_s) {
            return Err(Fault::new(FaultKind::SpeedLimit, speed));
        }
        let m_rad = match self.one_dof.x_mm_to_q_rad(xc).and_then(|q3| {
            let mut q = self.pose.q_rad;
            q[2] = q3;
            if self.robot.within_limits(&q) {
                self.one_dof.q_rad_to_motor_rad(q3)
            } else {
                Err(kinematics::KinematicsError::NoSolutionWithinLimits)
            }
        }) {
            Ok(m) => m,
            Err(kinematics::KinematicsError::NoSolutionWithinLimits) => {
                return Err(Fault::new(FaultKind::JointLimit, 3.0));
            }
            Err(_) => return Err(Fault::new(FaultKind::Kinematics, xc)),
        };
        let m_deg = m_rad * DEG_PER_RAD;
        let Ok(target) = deg_to_counts(m_deg) else {
            return Err(Fault::new(FaultKind::Kinematics, m_deg));
        };
        let t = Trajectory {
            mode: TrajMode::Position,
            stop: None,
            accel: None,
            velocity: None,
            position: Some(Load::absolute(target)),
        };
        let d = self.io.drivers[MOTOR3];
        if d.ltrj(bus, &t).and_then(|()| d.stt(bus)).is_err() {
            return Err(self.io.bus_timeout(MOTOR3));
        }
        let mut targets = self.pose.motor_deg;
        targets[MOTOR3] = m_deg;
        rep.motor_target_deg = Some(targets);
        self.history.xc_prev_mm[2] = xc;
        self.io.motors_on(self.program.cycle);
        Ok(())
    }

    /// The LTRJ position moves of a point-to-point `plan` on every channel, then STT. Returns
    /// the number of channels loaded (their targets are commanded) with the result.
    pub(crate) fn load_ptp<B: IoBus + ?Sized>(
        &mut self,
        bus: &mut B,
        plan: &PtpPlan,
    ) -> (usize, Result<(), Fault>) {
        for i in 0..MOTORS {
            let t = Trajectory {
                mode: TrajMode::Position,
                stop: None,
                accel: self.io.accel_load(i),
                velocity: Some(Load::absolute(plan.velocity_word[i])),
                position: Some(Load::absolute(plan.target_counts[i])),
            };
            if self.io.drivers[i].ltrj(bus, &t).is_err() {
                return (i, Err(self.io.bus_timeout(i)));
            }
        }
        if let Err(f) = self.io.start_all_or_fault(bus) {
            return (MOTORS, Err(f));
        }
        self.io.motors_on(self.program.cycle);
        self.io.accel_safe = false;
        (MOTORS, Ok(()))
    }

    /// §5.1 start: joint 3's channel gets its cruise speed once (each cycle then loads only
    /// the target), holding its current position.
    pub(crate) fn start_joint3<B: IoBus + ?Sized>(&mut self, bus: &mut B) -> Result<(), Fault> {
        let v = velocity_word_from_deg_s(
            self.cfg.servo.ptp_speed_deg_s[MOTOR3],
            self.io.sample_period,
        )
        .unwrap_or(1);
        let t = Trajectory {
            mode: TrajMode::Position,
            stop: None,
            accel: self.io.accel_load(MOTOR3),
            velocity: Some(Load::absolute(v)),
            position: Some(Load::absolute(self.pose.motor_counts[MOTOR3])),
        };
        self.io.accel_safe = false;
        let d = self.io.drivers[MOTOR3];
        if d.ltrj(bus, &t).and_then(|()| d.stt(bus)).is_err() {
            return Err(self.io.bus_timeout(MOTOR3));
        }
        Ok(())
    }
}
