//! The host interface (docs/reference/hardware.md §1.1): the command port (command byte / status byte), the
//! data port (16-bit words, high byte first), the busy handshake, and the execution of every
//! command once its words are in.

use super::*;

impl Lm628Emu {
    fn begin_command(&mut self, op: u8, now_ns: u64) {
        match self.xfer {
            Xfer::Write { op: prev, .. } | Xfer::Read { op: prev, .. } => {
                self.violation(now_ns, Violation::CommandAborted { opcode: prev });
            }
            Xfer::Idle => {}
        }
        self.xfer = Xfer::Idle;
        let Some((words, write)) = command_words(op) else {
            self.flags |= status::COMMAND_ERROR;
            self.violation(now_ns, Violation::UnknownOpcode(op));
            return;
        };
        self.push_log(now_ns, LogEvent::Command(op));
        self.busy_until_ns = now_ns.saturating_add(u64::from(self.cfg.busy_ns));
        if words == 0 {
            self.execute_simple(op, now_ns);
        } else if write {
            self.xfer = Xfer::Write {
                op,
                got: 0,
                need: words,
                hi: None,
            };
        } else {
            let (w, count) = self.read_words(op);
            self.xfer = Xfer::Read {
                op,
                words: w,
                count,
                idx: 0,
                low_next: false,
            };
        }
    }

    fn read_words(&self, op: u8) -> ([u16; 2], u8) {
        let split = |v: i32| {
            let u = v as u32;
            ([(u >> 16) as u16, u as u16], 2u8)
        };
        match op {
            opcode::RDDV => split(self.desired_velocity_fp()),
            opcode::RDDP => split(self.desired_position()),
            opcode::RDIP => split(self.index_reg),
            opcode::RDRP => split(self.actual),
            opcode::RDRV => ([sat16(i64::from(self.actual_velocity)) as u16, 0], 1),
            opcode::RDSIGS => ([self.signals(), 0], 1),
            opcode::RDSUM => ([self.i_term as u16, 0], 1),
            _ => ([0, 0], 0),
        }
    }

    fn execute_simple(&mut self, op: u8, now_ns: u64) {
        match op {
            opcode::RESET => {
                self.do_reset_state();
                self.reset_until_ns = now_ns.saturating_add(u64::from(self.cfg.reset_ns));
                self.busy_until_ns = 0;
            }
            opcode::PORT8 | opcode::PORT12 => {
                if self.is_moving() {
                    self.violation(now_ns, Violation::PortSizeDuringMotion);
                }
                self.output_8bit = op == opcode::PORT8;
                // re-express the current output in the new width
                let u = if self.motor_off { 0 } else { self.u };
                self.output = if self.output_8bit {
                    (0x80 + (u >> 8)) as u16 & 0xFF
                } else {
                    (0x800 + (u >> 4)) as u16 & 0xFFF
                };
            }
            opcode::DFH => {
                let shift = i64::from(self.actual) << 16;
                self.profile.pos_fp = wrap48(self.profile.pos_fp.wrapping_sub(shift));
                self.profile.target_fp = wrap48(self.profile.target_fp.wrapping_sub(shift));
                self.actual = 0;
                self.actual_at_last_sample = 0;
                self.bp_prev_src = match self.cfg.breakpoint_source {
                    BreakpointSource::Desired => self.desired_position(),
                    BreakpointSource::Actual => 0,
                };
            }
            opcode::SIP => self.acquire_index = true,
            opcode::UDF => self.udf_pending = true,
            opcode::STT => self.stt(now_ns),
            _ => {}
        }
    }

    fn stt(&mut self, now_ns: u64) {
        if self.tbuf.ctrl & traj_ctl::STOP_BITS != 0 {
            // Stops are never refused; the buffered loads stay for the next STT.
            self.pending_start = Some(self.tbuf);
            self.tbuf.ctrl &= !traj_ctl::STOP_BITS;
            return;
        }
        let moving = self.is_moving();
        let changed = match self.cfg.accel_change {
            AccelChangeRule::AnyLoad => self.tbuf.accel_loaded_in_motion,
            AccelChangeRule::ValueDiffers => {
                self.tbuf.accel_loaded && i64::from(self.tbuf.accel) != self.profile.accel
            }
        };
        if moving && changed && self.tbuf.accel_loaded {
            self.flags |= status::COMMAND_ERROR;
            self.violation(now_ns, Violation::SttAccelChanged);
            return;
        }
        self.pending_start = Some(self.tbuf);
        self.tbuf.accel_loaded = false;
        self.tbuf.vel_loaded = false;
        self.tbuf.pos_loaded = false;
        self.tbuf.accel_loaded_in_motion = false;
        self.accel_loaded_sig = false;
    }

    #[inline]
    fn w(&self, i: usize) -> u16 {
        self.wbuf[i.min(6)]
    }

    #[inline]
    fn wlong(&self, i: usize) -> u32 {
        (u32::from(self.w(i)) << 16) | u32::from(self.w(i + 1))
    }

    fn execute_write(&mut self, op: u8, now_ns: u64) {
        match op {
            opcode::LPEI | opcode::LPES => {
                let v = self.w(0);
                if v > crate::lm628::ERROR_THRESHOLD_MAX {
                    self.violation(now_ns, Violation::ValueOutOfRange { opcode: op });
                }
                self.err_threshold = v;
                self.turn_off_on_error = op == opcode::LPES;
            }
            opcode::MSKI => self.mask = (self.w(0) as u8) & status::INTERRUPT_FLAGS,
            opcode::RSTI => {
                let keep = (self.w(0) as u8) | !status::INTERRUPT_FLAGS;
                self.flags &= keep;
            }
            opcode::SBPA | opcode::SBPR => {
                let v = self.wlong(0) as i32;
                let bp = if op == opcode::SBPR {
                    i64::from(self.target_position()) + i64::from(v)
                } else {
                    i64::from(v)
                };
                if !(i64::from(crate::lm628::POSITION_MIN_COUNTS)
                    ..=i64::from(crate::lm628::POSITION_MAX_COUNTS))
                    .contains(&bp)
                {
                    self.violation(now_ns, Violation::ValueOutOfRange { opcode: op });
                }
                self.breakpoint = Some(self.wrap_counts(bp));
                self.bp_prev_src = match self.cfg.breakpoint_source {
                    BreakpointSource::Desired => self.desired_position(),
                    BreakpointSource::Actual => self.actual,
                };
            }
            opcode::LFIL => {
                let ctl = self.w(0);
                let mut i = 1usize;
                self.fbuf.ds = (ctl >> 8) as u8;
                if ctl & crate::lm628::filter_ctl::LOAD_KP != 0 {
                    self.fbuf.kp = self.w(i);
                    i += 1;
                }
                if ctl & crate::lm628::filter_ctl::LOAD_KI != 0 {
                    self.fbuf.ki = self.w(i);
                    i += 1;
                }
                if ctl & crate::lm628::filter_ctl::LOAD_KD != 0 {
                    self.fbuf.kd = self.w(i);
                    i += 1;
                }
                if ctl & crate::lm628::filter_ctl::LOAD_IL != 0 {
                    self.fbuf.il = self.w(i);
                }
            }
            opcode::LTRJ => {
                let ctl = self.w(0);
                if (ctl & traj_ctl::STOP_BITS).count_ones() > 1 {
                    self.violation(now_ns, Violation::MultipleStopBits(ctl));
                }
                let mut i = 1usize;
                let mut oor = false;
                if ctl & traj_ctl::LOAD_ACCEL != 0 {
                    let mut a = self.wlong(i);
                    i += 2;
                    if ctl & traj_ctl::ACCEL_RELATIVE == 0 && a > VEL_ACC_MAX_WORD {
                        a = VEL_ACC_MAX_WORD;
                        oor = true;
                    }
                    self.tbuf.accel = a;
                    self.tbuf.accel_loaded = true;
                    self.accel_loaded_sig = true;
                    if self.is_moving() {
                        self.tbuf.accel_loaded_in_motion = true;
                    }
                }
                if ctl & traj_ctl::LOAD_VEL != 0 {
                    let mut v = self.wlong(i);
                    i += 2;
                    if ctl & traj_ctl::VEL_RELATIVE == 0 && v > VEL_ACC_MAX_WORD {
                        v = VEL_ACC_MAX_WORD;
                        oor = true;
                    }
                    self.tbuf.vel = v;
                    self.tbuf.vel_loaded = true;
                }
                if ctl & traj_ctl::LOAD_POS != 0 {
                    let p = self.wlong(i) as i32;
                    if ctl & traj_ctl::POS_RELATIVE == 0
                        && !(crate::lm628::POSITION_MIN_COUNTS..=crate::lm628::POSITION_MAX_COUNTS)
                            .contains(&p)
                    {
                        oor = true;
                    }
                    self.tbuf.pos = p;
                    self.tbuf.pos_loaded = true;
                }
                if oor {
                    self.violation(now_ns, Violation::ValueOutOfRange { opcode: op });
                }
                // stop bits, mode and relative flags replace the previous control word
                self.tbuf.ctrl = ctl;
            }
            _ => {}
        }
    }

    /// Command-port read (status byte) at bus time `now_ns`.
    #[inline]
    pub fn read_command_port(&mut self, now_ns: u64) -> u8 {
        self.status_at(now_ns)
    }

    /// Command-port write (command byte) at bus time `now_ns`.
    pub fn write_command_port(&mut self, value: u8, now_ns: u64) {
        if now_ns < self.reset_until_ns {
            self.violation(now_ns, Violation::AccessDuringReset);
            return;
        }
        if now_ns < self.busy_until_ns {
            self.violation(now_ns, Violation::WriteWhileBusy { data_port: false });
            return;
        }
        self.begin_command(value, now_ns);
    }

    /// Data-port write at bus time `now_ns`.
    #[inline]
    pub fn write_data_port(&mut self, value: u8, now_ns: u64) {
        if now_ns < self.reset_until_ns {
            self.violation(now_ns, Violation::AccessDuringReset);
            return;
        }
        if now_ns < self.busy_until_ns {
            self.violation(now_ns, Violation::WriteWhileBusy { data_port: true });
            return;
        }
        self.latch = value;
        match &mut self.xfer {
            Xfer::Idle => {
                self.flags |= status::COMMAND_ERROR;
                self.violation(now_ns, Violation::DataWithoutCommand { write: true });
            }
            Xfer::Read { op, .. } => {
                let op = *op;
                self.flags |= status::COMMAND_ERROR;
                self.violation(now_ns, Violation::WriteDuringRead { opcode: op });
            }
            Xfer::Write { op, got, need, hi } => match hi.take() {
                None => *hi = Some(value),
                Some(h) => {
                    let word = u16::from_be_bytes([h, value]);
                    let idx = usize::from(*got).min(6);
                    *got += 1;
                    if *got == 1 && (*op == opcode::LFIL || *op == opcode::LTRJ) {
                        *need = 1 + if *op == opcode::LFIL {
                            lfil_extra_words(word)
                        } else {
                            ltrj_extra_words(word)
                        };
                    }
                    let done = if *got >= *need { Some(*op) } else { None };
                    self.wbuf[idx] = word;
                    self.busy_until_ns = now_ns.saturating_add(u64::from(self.cfg.busy_ns));
                    self.push_log(now_ns, LogEvent::WordWritten(word));
                    if let Some(op) = done {
                        self.xfer = Xfer::Idle;
                        self.execute_write(op, now_ns);
                    }
                }
            },
        }
    }

    /// Data-port read at bus time `now_ns`.
    #[inline]
    pub fn read_data_port(&mut self, now_ns: u64) -> u8 {
        if now_ns < self.reset_until_ns || now_ns < self.busy_until_ns {
            self.violation(now_ns, Violation::ReadWhileBusy);
            return self.latch;
        }
        match &mut self.xfer {
            Xfer::Idle => {
                self.flags |= status::COMMAND_ERROR;
                self.violation(now_ns, Violation::DataWithoutCommand { write: false });
                self.latch
            }
            Xfer::Write { op, .. } => {
                let op = *op;
                self.flags |= status::COMMAND_ERROR;
                self.violation(now_ns, Violation::ReadDuringWrite { opcode: op });
                self.latch
            }
            Xfer::Read {
                words,
                count,
                idx,
                low_next,
                ..
            } => {
                let w = words[usize::from(*idx).min(1)];
                if *low_next {
                    let b = w as u8;
                    *low_next = false;
                    *idx += 1;
                    let finished = *idx >= *count;
                    self.latch = b;
                    self.busy_until_ns = now_ns.saturating_add(u64::from(self.cfg.busy_ns));
                    self.push_log(now_ns, LogEvent::WordRead(w));
                    if finished {
                        self.xfer = Xfer::Idle;
                    }
                    b
                } else {
                    *low_next = true;
                    let b = (w >> 8) as u8;
                    self.latch = b;
                    b
                }
            }
        }
    }
}

impl PortDevice for Lm628Emu {
    fn port_count(&self) -> u16 {
        2
    }

    fn read_port(&mut self, offset: u16, now_ns: u64) -> u8 {
        if offset == 0 {
            self.read_command_port(now_ns)
        } else {
            self.read_data_port(now_ns)
        }
    }

    fn write_port(&mut self, offset: u16, value: u8, now_ns: u64) {
        if offset == 0 {
            self.write_command_port(value, now_ns);
        } else {
            self.write_data_port(value, now_ns);
        }
    }
}
