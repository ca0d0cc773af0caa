//! The chip's sample clock: encoder input between samples, and per sample the pending
//! UDF/STT, the trajectory generator, the PID filter (docs/reference/hardware.md §1.5) with the DAC code, and
//! the excessive-error and breakpoint checks.

use super::*;

impl Lm628Emu {
    // ------------------------------------------------------------------ encoder input

    /// Adds `delta` encoder counts (fast path for 4×-decoded quadrature). Sets the wrap-around
    /// flag when the counter wraps. Adding 0 changes nothing (the counter always holds a
    /// wrapped value), so a caller may leave it out.
    #[inline]
    pub fn add_counts(&mut self, delta: i32) {
        let sum = i64::from(self.actual) + i64::from(delta);
        let w = self.wrap_counts(sum);
        if i64::from(w) != sum {
            self.flags |= status::WRAPAROUND;
        }
        self.actual = w;
    }

    /// Sets the counter directly (test/simulation convenience; no wrap flag).
    pub fn set_actual_position(&mut self, counts: i32) {
        self.actual = self.wrap_counts(i64::from(counts));
    }

    /// An index pulse (with A and B low): captures the position if SIP armed it.
    pub fn index_pulse(&mut self) {
        if self.acquire_index {
            self.index_reg = self.actual;
            self.flags |= status::INDEX;
            self.acquire_index = false;
        }
    }

    /// Presents the encoder inputs A, B and IN (index) at bus time `now_ns`. Each change of A or B
    /// is one count (4× decoding; +1 when A leads B, i.e. 00→10→11→01). A transition that changes
    /// both A and B is illegal: no count, the encoder-error counter increments. The index is
    /// recognised on the rising edge of (IN and A low and B low) (docs/reference/hardware.md §1.4).
    pub fn encoder_input(&mut self, a: bool, b: bool, index: bool, now_ns: u64) {
        // gray-code phase: 00→0, 10→1, 11→2, 01→3
        let phase = |a: bool, b: bool| -> u8 {
            match (a, b) {
                (false, false) => 0,
                (true, false) => 1,
                (true, true) => 2,
                (false, true) => 3,
            }
        };
        let new = phase(a, b);
        let d = new.wrapping_sub(self.quad_state) & 3;
        match d {
            1 => self.add_counts(1),
            3 => self.add_counts(-1),
            2 => {
                self.encoder_errors = self.encoder_errors.saturating_add(1);
                self.violation(now_ns, Violation::IllegalEncoderTransition);
            }
            _ => {}
        }
        self.quad_state = new;
        let cond = index && !a && !b;
        if cond && !self.index_cond {
            self.index_pulse();
        }
        self.index_cond = cond;
    }

    // ------------------------------------------------------------------ sample

    /// Executes one LM628 sample: pending UDF and STT, trajectory step, error check, PID filter,
    /// DAC code, breakpoint check, actual-velocity update. No allocation, no panic.
    pub fn sample(&mut self) {
        self.samples = self.samples.wrapping_add(1);
        self.udf_executed = false;
        if self.udf_pending {
            self.fwork = self.fbuf;
            self.udf_pending = false;
            self.udf_executed = true;
            self.d_counter = 0;
        }
        if let Some(start) = self.pending_start.take() {
            self.apply_start(start);
        }

        if self.motor_off {
            // desired follows actual, filter state cleared
            self.profile.pos_fp = i64::from(self.actual) << 16;
            self.profile.vel_fp = 0;
            self.profile.target_fp = self.profile.pos_fp;
            self.profile.mode = ProfileMode::Hold;
            self.integ = 0;
            self.i_term = 0;
            self.d_term = 0;
            self.d_prev_err = 0;
            self.last_error = 0;
            self.u = 0;
            self.output = self.zero_code();
        } else {
            if self.profile.step() && !self.on_target {
                self.on_target = true;
                self.flags |= status::TRAJECTORY_COMPLETE;
            }
            let raw = self.wrap_counts(i64::from(self.desired_position()) - i64::from(self.actual));
            if raw.unsigned_abs() > u32::from(self.err_threshold) {
                self.flags |= status::POSITION_ERROR;
                if self.turn_off_on_error {
                    self.turn_motor_off();
                }
            }
            if self.motor_off {
                self.output = self.zero_code();
                self.u = 0;
            } else {
                self.pid(raw);
            }
        }

        // breakpoint
        let src = match self.cfg.breakpoint_source {
            BreakpointSource::Desired => self.desired_position(),
            BreakpointSource::Actual => self.actual,
        };
        if let Some(bp) = self.breakpoint {
            let (lo, hi) = if self.bp_prev_src <= src {
                (self.bp_prev_src, src)
            } else {
                (src, self.bp_prev_src)
            };
            if lo <= bp && bp <= hi {
                self.flags |= status::BREAKPOINT;
                self.breakpoint = None;
            }
        }
        self.bp_prev_src = src;

        self.actual_velocity = self.actual.wrapping_sub(self.actual_at_last_sample);
        self.actual_at_last_sample = self.actual;
    }

    #[inline]
    fn pid(&mut self, raw_error: i32) {
        let f = self.fwork;
        let sat = matches!(self.cfg.arithmetic, Arithmetic::Saturating);
        let red = |x: i64| if sat { sat16(x) } else { wrap16(x) };
        let e = sat16(i64::from(raw_error));
        self.last_error = e;
        // 24-bit integrator
        let isum = i64::from(self.integ) + i64::from(e);
        self.integ = if sat {
            isum.clamp(-(1 << 23), (1 << 23) - 1) as i32
        } else {
            ((isum as i32) << 8) >> 8
        };
        let il = i32::from(f.il);
        let iprod = red(i64::from(f.ki) * i64::from(self.integ >> 8));
        self.i_term = iprod.clamp(-il, il);
        if self.d_counter == 0 {
            self.d_term = red(i64::from(f.kd) * i64::from(e - self.d_prev_err));
            self.d_prev_err = e;
            self.d_counter = u16::from(f.ds);
        } else {
            self.d_counter -= 1;
        }
        let p = red(i64::from(f.kp) * i64::from(e));
        let u = red(i64::from(p) + i64::from(self.i_term) + i64::from(self.d_term));
        self.u = u;
        self.output = if self.output_8bit {
            (0x80 + (u >> 8)) as u16 & 0xFF
        } else {
            (0x800 + (u >> 4)) as u16 & 0xFFF
        };
    }

    fn turn_motor_off(&mut self) {
        if !self.motor_off {
            self.motor_off = true;
            self.flags |= status::TRAJECTORY_COMPLETE;
        }
        self.profile.vel_fp = 0;
        self.profile.mode = ProfileMode::Hold;
        self.output = self.zero_code();
    }

    fn apply_start(&mut self, t: TrajBuffer) {
        let ctrl = t.ctrl;
        if ctrl & traj_ctl::MOTOR_OFF != 0 {
            self.turn_motor_off();
            return;
        }
        if ctrl & traj_ctl::STOP_ABRUPT != 0 {
            self.motor_off = false;
            self.profile.vel_fp = 0;
            self.profile.target_fp = self.profile.pos_fp;
            self.profile.mode = ProfileMode::Hold;
            self.on_target = true;
            self.flags |= status::TRAJECTORY_COMPLETE;
            return;
        }
        if ctrl & traj_ctl::STOP_SMOOTH != 0 {
            self.motor_off = false;
            self.on_target = false;
            self.profile.mode = ProfileMode::Stopping;
            return;
        }
        let p = &mut self.profile;
        if t.accel_loaded {
            p.accel = if ctrl & traj_ctl::ACCEL_RELATIVE != 0 {
                (p.accel + i64::from(t.accel as i32)).clamp(0, i64::from(VEL_ACC_MAX_WORD))
            } else {
                i64::from(t.accel)
            };
        }
        if t.vel_loaded {
            p.vmax = if ctrl & traj_ctl::VEL_RELATIVE != 0 {
                (p.vmax + i64::from(t.vel as i32)).clamp(0, i64::from(VEL_ACC_MAX_WORD))
            } else {
                i64::from(t.vel)
            };
        }
        let velocity_mode = ctrl & traj_ctl::VELOCITY_MODE != 0;
        let forward = ctrl & traj_ctl::FORWARD != 0;
        if t.pos_loaded {
            let base = match p.mode {
                ProfileMode::Velocity { .. } | ProfileMode::Stopping => p.pos_fp >> 16 << 16,
                _ => p.target_fp,
            };
            p.target_fp = if ctrl & traj_ctl::POS_RELATIVE != 0 {
                wrap48(base.wrapping_add(i64::from(t.pos) << 16))
            } else {
                i64::from(t.pos) << 16
            };
        }
        p.mode = if velocity_mode {
            ProfileMode::Velocity { forward }
        } else {
            ProfileMode::Position
        };
        self.sig_velocity_mode = velocity_mode;
        self.sig_forward = forward && velocity_mode;
        self.motor_off = false;
        self.on_target = false;
    }
}
