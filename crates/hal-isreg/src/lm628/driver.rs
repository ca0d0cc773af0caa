//! LM628 host driver over any [`IoBus`] (no_std, no allocation).
//!
//! The driver holds only the chip's two port addresses and a retry budget; every method borrows
//! the bus, so several channels share one bus. Each word transfer waits for the busy bit first
//! (docs/reference/hardware.md §1.1); the wait is bounded by [`Lm628Driver::retry_budget`] status polls and
//! fails with [`DriverError::BusyTimeout`] — it never hangs.

use core::fmt;

use super::{
    ChipPorts, ERROR_THRESHOLD_MAX, FilterParams, POSITION_MAX_COUNTS, POSITION_MIN_COUNTS,
    StopKind, TrajMode, VEL_ACC_MAX_WORD, opcode, status, traj_ctl,
};
use crate::bus::IoBus;
use crate::units::{Quantity, UnitError};

/// Default number of status polls before a busy wait gives up (≈ 10 ms at 1 µs per poll).
pub const DEFAULT_RETRY_BUDGET: u32 = 10_000;

/// Errors of the LM628 driver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DriverError {
    /// The busy bit did not clear within the retry budget.
    BusyTimeout {
        /// Command port of the chip.
        port: u16,
        /// Number of status polls spent.
        polls: u32,
    },
    /// After RESET the status never read 0x84/0xC4 within the retry budget.
    ResetTimeout {
        /// Command port of the chip.
        port: u16,
        /// The last status byte read.
        last_status: u8,
    },
    /// After `RSTI 0` following a reset the status was not 0x80/0xC0.
    UnexpectedStatus {
        /// Command port of the chip.
        port: u16,
        /// The status byte read.
        status: u8,
    },
    /// A value given to the driver is outside the LM628 range.
    Value(UnitError),
}

impl fmt::Display for DriverError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::BusyTimeout { port, polls } => write!(
                f,
                "LM628 at port {port:#06x} stayed busy for {polls} status polls"
            ),
            Self::ResetTimeout { port, last_status } => write!(
                f,
                "LM628 at port {port:#06x} did not finish reset (last status {last_status:#04x}, expected 0x84 or 0xC4)"
            ),
            Self::UnexpectedStatus { port, status } => write!(
                f,
                "LM628 at port {port:#06x}: status {status:#04x} after RSTI, expected 0x80 or 0xC0"
            ),
            Self::Value(e) => write!(f, "LM628 driver: {e}"),
        }
    }
}

impl core::error::Error for DriverError {}

impl From<UnitError> for DriverError {
    fn from(e: UnitError) -> Self {
        Self::Value(e)
    }
}

/// A value with its absolute/relative flag, for LTRJ.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Load<T> {
    /// The value (word format).
    pub value: T,
    /// `true` = relative load.
    pub relative: bool,
}

impl<T> Load<T> {
    /// An absolute load.
    pub const fn absolute(value: T) -> Self {
        Self {
            value,
            relative: false,
        }
    }
    /// A relative load.
    pub const fn relative(value: T) -> Self {
        Self {
            value,
            relative: true,
        }
    }
}

/// One LTRJ command: mode, optional stop, and the quantities to load.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Trajectory {
    /// Position or velocity mode.
    pub mode: TrajMode,
    /// A stop request (then nothing else needs loading).
    pub stop: Option<StopKind>,
    /// Acceleration, 16.16 counts/sample² (relative = signed increment).
    pub accel: Option<Load<u32>>,
    /// Velocity, 16.16 counts/sample (relative = signed increment).
    pub velocity: Option<Load<u32>>,
    /// Target position, counts (position mode).
    pub position: Option<Load<i32>>,
}

impl Trajectory {
    /// A position-mode move to an absolute target with the given acceleration and velocity words.
    #[must_use]
    pub const fn position_move(accel: u32, velocity: u32, target_counts: i32) -> Self {
        Self {
            mode: TrajMode::Position,
            stop: None,
            accel: Some(Load::absolute(accel)),
            velocity: Some(Load::absolute(velocity)),
            position: Some(Load::absolute(target_counts)),
        }
    }

    /// A velocity-mode command (new speed word and direction; acceleration unchanged).
    #[must_use]
    pub const fn velocity(velocity: u32, forward: bool) -> Self {
        Self {
            mode: TrajMode::Velocity { forward },
            stop: None,
            accel: None,
            velocity: Some(Load::absolute(velocity)),
            position: None,
        }
    }

    /// A stop request in the given mode.
    #[must_use]
    pub const fn stop(mode: TrajMode, kind: StopKind) -> Self {
        Self {
            mode,
            stop: Some(kind),
            accel: None,
            velocity: None,
            position: None,
        }
    }

    /// The LTRJ control word.
    #[must_use]
    pub fn control_word(&self) -> u16 {
        let mut c = 0u16;
        if let TrajMode::Velocity { forward } = self.mode {
            c |= traj_ctl::VELOCITY_MODE;
            if forward {
                c |= traj_ctl::FORWARD;
            }
        }
        c |= match self.stop {
            Some(StopKind::Smooth) => traj_ctl::STOP_SMOOTH,
            Some(StopKind::Abrupt) => traj_ctl::STOP_ABRUPT,
            Some(StopKind::MotorOff) => traj_ctl::MOTOR_OFF,
            None => 0,
        };
        if let Some(l) = self.accel {
            c |= traj_ctl::LOAD_ACCEL
                | if l.relative {
                    traj_ctl::ACCEL_RELATIVE
                } else {
                    0
                };
        }
        if let Some(l) = self.velocity {
            c |= traj_ctl::LOAD_VEL
                | if l.relative {
                    traj_ctl::VEL_RELATIVE
                } else {
                    0
                };
        }
        if let Some(l) = self.position {
            c |= traj_ctl::LOAD_POS
                | if l.relative {
                    traj_ctl::POS_RELATIVE
                } else {
                    0
                };
        }
        c
    }

    /// Checks the LM628 ranges of the absolute loads.
    ///
    /// # Errors
    /// [`UnitError::OutOfRange`] for a velocity/acceleration above 0x3FFFFFFF or an absolute
    /// position outside ±2^30.
    pub fn validate(&self) -> Result<(), UnitError> {
        for l in [self.accel, self.velocity].into_iter().flatten() {
            if !l.relative && l.value > VEL_ACC_MAX_WORD {
                return Err(UnitError::OutOfRange {
                    quantity: Quantity::VelAccWord,
                    value: f64::from(l.value),
                    limit: f64::from(VEL_ACC_MAX_WORD),
                });
            }
        }
        if let Some(p) = self.position {
            if !p.relative && !(POSITION_MIN_COUNTS..=POSITION_MAX_COUNTS).contains(&p.value) {
                return Err(UnitError::OutOfRange {
                    quantity: Quantity::PositionCounts,
                    value: f64::from(p.value),
                    limit: f64::from(POSITION_MAX_COUNTS),
                });
            }
        }
        Ok(())
    }
}

/// Parameters of [`Lm628Driver::init`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InitParams {
    /// MSKI mask (bits 1–6 enable sources onto HI).
    pub interrupt_mask: u16,
    /// PID coefficients and derivative sampling code.
    pub filter: FilterParams,
    /// Optional position-error threshold: (counts, `true` = LPES motor off, `false` = LPEI).
    pub error_threshold: Option<(u16, bool)>,
}

/// Host driver of one LM628.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Lm628Driver {
    /// The chip's ports.
    pub ports: ChipPorts,
    /// Maximum number of status polls per busy wait (and for the reset wait).
    pub retry_budget: u32,
}

impl Lm628Driver {
    /// A driver for the chip at `ports` with [`DEFAULT_RETRY_BUDGET`].
    #[must_use]
    pub const fn new(ports: ChipPorts) -> Self {
        Self {
            ports,
            retry_budget: DEFAULT_RETRY_BUDGET,
        }
    }

    /// Reads the status byte (RDSTAT; no handshake needed).
    pub fn read_status<B: IoBus + ?Sized>(&self, bus: &mut B) -> u8 {
        bus.read_u8(self.ports.command)
    }

    /// Polls the status until the busy bit is 0; returns that status byte.
    ///
    /// # Errors
    /// [`DriverError::BusyTimeout`] after `retry_budget` polls.
    #[inline]
    pub fn wait_ready<B: IoBus + ?Sized>(&self, bus: &mut B) -> Result<u8, DriverError> {
        let mut polls = 0u32;
        loop {
            let s = bus.read_u8(self.ports.command);
            polls += 1;
            if s & status::BUSY == 0 {
                return Ok(s);
            }
            if polls >= self.retry_budget.max(1) {
                return Err(DriverError::BusyTimeout {
                    port: self.ports.command,
                    polls,
                });
            }
        }
    }

    /// Writes one command byte after the busy handshake.
    ///
    /// # Errors
    /// [`DriverError::BusyTimeout`].
    #[inline]
    pub fn command<B: IoBus + ?Sized>(&self, bus: &mut B, op: u8) -> Result<(), DriverError> {
        self.wait_ready(bus)?;
        bus.write_u8(self.ports.command, op);
        Ok(())
    }

    /// Writes one data word (high byte first) after the busy handshake.
    ///
    /// # Errors
    /// [`DriverError::BusyTimeout`].
    #[inline]
    pub fn write_word<B: IoBus + ?Sized>(&self, bus: &mut B, w: u16) -> Result<(), DriverError> {
        self.wait_ready(bus)?;
        bus.write_word_msb_first(self.ports.data, w);
        Ok(())
    }

    /// Reads one data word (high byte first) after the busy handshake.
    ///
    /// # Errors
    /// [`DriverError::BusyTimeout`].
    #[inline]
    pub fn read_word<B: IoBus + ?Sized>(&self, bus: &mut B) -> Result<u16, DriverError> {
        self.wait_ready(bus)?;
        Ok(bus.read_word_msb_first(self.ports.data))
    }

    fn write_long<B: IoBus + ?Sized>(&self, bus: &mut B, v: u32) -> Result<(), DriverError> {
        self.write_word(bus, (v >> 16) as u16)?;
        self.write_word(bus, v as u16)
    }

    fn read_long<B: IoBus + ?Sized>(&self, bus: &mut B) -> Result<u32, DriverError> {
        let hi = self.read_word(bus)?;
        let lo = self.read_word(bus)?;
        Ok((u32::from(hi) << 16) | u32::from(lo))
    }

    fn cmd_word<B: IoBus + ?Sized>(&self, bus: &mut B, op: u8, w: u16) -> Result<(), DriverError> {
        self.command(bus, op)?;
        self.write_word(bus, w)
    }

    fn cmd_read1<B: IoBus + ?Sized>(&self, bus: &mut B, op: u8) -> Result<u16, DriverError> {
        self.command(bus, op)?;
        self.read_word(bus)
    }

    fn cmd_read2<B: IoBus + ?Sized>(&self, bus: &mut B, op: u8) -> Result<u32, DriverError> {
        self.command(bus, op)?;
        self.read_long(bus)
    }

    /// RESET, then waits for status 0x84/0xC4, then `RSTI 0` and checks for 0x80/0xC0
    /// (the sequence of public LM629 drivers, docs/reference/hardware.md §1.1, C3).
    ///
    /// # Errors
    /// [`DriverError::BusyTimeout`], [`DriverError::ResetTimeout`],
    /// [`DriverError::UnexpectedStatus`].
    pub fn reset<B: IoBus + ?Sized>(&self, bus: &mut B) -> Result<(), DriverError> {
        self.command(bus, opcode::RESET)?;
        let mut last = 0u8;
        let mut ok = false;
        for _ in 0..self.retry_budget.max(1) {
            last = bus.read_u8(self.ports.command);
            if last == 0x84 || last == 0xC4 {
                ok = true;
                break;
            }
        }
        if !ok {
            return Err(DriverError::ResetTimeout {
                port: self.ports.command,
                last_status: last,
            });
        }
        self.rsti(bus, 0x0000)?;
        let s = self.wait_ready(bus)?;
        if s == 0x80 || s == 0xC0 {
            Ok(())
        } else {
            Err(DriverError::UnexpectedStatus {
                port: self.ports.command,
                status: s,
            })
        }
    }

    /// The initialisation sequence: reset → PORT12 → MSKI → (LPEI/LPES) → LFIL → UDF.
    ///
    /// # Errors
    /// Any error of the steps; a threshold above 0x7FFF is [`DriverError::Value`].
    pub fn init<B: IoBus + ?Sized>(&self, bus: &mut B, p: &InitParams) -> Result<(), DriverError> {
        self.reset(bus)?;
        self.port12(bus)?;
        self.mski(bus, p.interrupt_mask)?;
        if let Some((thr, stop)) = p.error_threshold {
            if stop {
                self.lpes(bus, thr)?;
            } else {
                self.lpei(bus, thr)?;
            }
        }
        self.lfil(bus, &p.filter)?;
        self.udf(bus)
    }

    /// PORT8: 8-bit output.
    ///
    /// # Errors
    /// [`DriverError::BusyTimeout`].
    pub fn port8<B: IoBus + ?Sized>(&self, bus: &mut B) -> Result<(), DriverError> {
        self.command(bus, opcode::PORT8)
    }

    /// PORT12: 12-bit output (ISREG-2 needs it after every reset).
    ///
    /// # Errors
    /// [`DriverError::BusyTimeout`].
    pub fn port12<B: IoBus + ?Sized>(&self, bus: &mut B) -> Result<(), DriverError> {
        self.command(bus, opcode::PORT12)
    }

    /// DFH: define the current position as home.
    ///
    /// # Errors
    /// [`DriverError::BusyTimeout`].
    pub fn dfh<B: IoBus + ?Sized>(&self, bus: &mut B) -> Result<(), DriverError> {
        self.command(bus, opcode::DFH)
    }

    /// SIP: arm index capture.
    ///
    /// # Errors
    /// [`DriverError::BusyTimeout`].
    pub fn sip<B: IoBus + ?Sized>(&self, bus: &mut B) -> Result<(), DriverError> {
        self.command(bus, opcode::SIP)
    }

    /// UDF: apply the loaded filter at the next sample.
    ///
    /// # Errors
    /// [`DriverError::BusyTimeout`].
    pub fn udf<B: IoBus + ?Sized>(&self, bus: &mut B) -> Result<(), DriverError> {
        self.command(bus, opcode::UDF)
    }

    /// STT: start the loaded trajectory.
    ///
    /// # Errors
    /// [`DriverError::BusyTimeout`].
    pub fn stt<B: IoBus + ?Sized>(&self, bus: &mut B) -> Result<(), DriverError> {
        self.command(bus, opcode::STT)
    }

    fn check_threshold(thr: u16) -> Result<(), DriverError> {
        if thr > ERROR_THRESHOLD_MAX {
            return Err(DriverError::Value(UnitError::OutOfRange {
                quantity: Quantity::ErrorThresholdCounts,
                value: f64::from(thr),
                limit: f64::from(ERROR_THRESHOLD_MAX),
            }));
        }
        Ok(())
    }

    /// LPEI: position-error threshold, interrupt only.
    ///
    /// # Errors
    /// Threshold above 0x7FFF, or [`DriverError::BusyTimeout`].
    pub fn lpei<B: IoBus + ?Sized>(&self, bus: &mut B, thr: u16) -> Result<(), DriverError> {
        Self::check_threshold(thr)?;
        self.cmd_word(bus, opcode::LPEI, thr)
    }

    /// LPES: position-error threshold, motor off on excess.
    ///
    /// # Errors
    /// Threshold above 0x7FFF, or [`DriverError::BusyTimeout`].
    pub fn lpes<B: IoBus + ?Sized>(&self, bus: &mut B, thr: u16) -> Result<(), DriverError> {
        Self::check_threshold(thr)?;
        self.cmd_word(bus, opcode::LPES, thr)
    }

    fn check_pos(p: i64) -> Result<(), DriverError> {
        if !(i64::from(POSITION_MIN_COUNTS)..=i64::from(POSITION_MAX_COUNTS)).contains(&p) {
            return Err(DriverError::Value(UnitError::OutOfRange {
                quantity: Quantity::PositionCounts,
                value: p as f64,
                limit: f64::from(POSITION_MAX_COUNTS),
            }));
        }
        Ok(())
    }

    /// SBPA: absolute breakpoint.
    ///
    /// # Errors
    /// Position outside ±2^30, or [`DriverError::BusyTimeout`].
    pub fn sbpa<B: IoBus + ?Sized>(&self, bus: &mut B, pos: i32) -> Result<(), DriverError> {
        Self::check_pos(i64::from(pos))?;
        self.command(bus, opcode::SBPA)?;
        self.write_long(bus, pos as u32)
    }

    /// SBPR: breakpoint relative to the target position.
    ///
    /// # Errors
    /// Offset outside ±2^30, or [`DriverError::BusyTimeout`].
    pub fn sbpr<B: IoBus + ?Sized>(&self, bus: &mut B, offset: i32) -> Result<(), DriverError> {
        Self::check_pos(i64::from(offset))?;
        self.command(bus, opcode::SBPR)?;
        self.write_long(bus, offset as u32)
    }

    /// MSKI: interrupt mask (bits 1–6: 1 = enable onto HI).
    ///
    /// # Errors
    /// [`DriverError::BusyTimeout`].
    pub fn mski<B: IoBus + ?Sized>(&self, bus: &mut B, mask: u16) -> Result<(), DriverError> {
        self.cmd_word(bus, opcode::MSKI, mask)
    }

    /// RSTI: reset interrupt flags (bits 1–6: 0 = reset that flag).
    ///
    /// # Errors
    /// [`DriverError::BusyTimeout`].
    pub fn rsti<B: IoBus + ?Sized>(&self, bus: &mut B, keep: u16) -> Result<(), DriverError> {
        self.cmd_word(bus, opcode::RSTI, keep)
    }

    /// LFIL with all four coefficients (control word 0x??0F); call [`Self::udf`] to apply.
    ///
    /// # Errors
    /// [`DriverError::BusyTimeout`].
    pub fn lfil<B: IoBus + ?Sized>(
        &self,
        bus: &mut B,
        f: &FilterParams,
    ) -> Result<(), DriverError> {
        self.command(bus, opcode::LFIL)?;
        self.write_word(bus, f.control_word_all())?;
        for w in [f.kp, f.ki, f.kd, f.il] {
            self.write_word(bus, w)?;
        }
        Ok(())
    }

    /// LFIL with an explicit control word: only the coefficients selected by bits 3–0 are sent
    /// (in the order kp, ki, kd, il), the `ds` comes from bits 15–8.
    ///
    /// # Errors
    /// [`DriverError::BusyTimeout`].
    pub fn lfil_selective<B: IoBus + ?Sized>(
        &self,
        bus: &mut B,
        control: u16,
        f: &FilterParams,
    ) -> Result<(), DriverError> {
        self.command(bus, opcode::LFIL)?;
        self.write_word(bus, control)?;
        let sel = [(3, f.kp), (2, f.ki), (1, f.kd), (0, f.il)];
        for (bit, w) in sel {
            if control & (1 << bit) != 0 {
                self.write_word(bus, w)?;
            }
        }
        Ok(())
    }

    /// LTRJ: loads a trajectory (validated first); call [`Self::stt`] to start it.
    ///
    /// # Errors
    /// Range errors ([`DriverError::Value`]) or [`DriverError::BusyTimeout`].
    pub fn ltrj<B: IoBus + ?Sized>(&self, bus: &mut B, t: &Trajectory) -> Result<(), DriverError> {
        t.validate()?;
        self.command(bus, opcode::LTRJ)?;
        self.write_word(bus, t.control_word())?;
        if let Some(l) = t.accel {
            self.write_long(bus, l.value)?;
        }
        if let Some(l) = t.velocity {
            self.write_long(bus, l.value)?;
        }
        if let Some(l) = t.position {
            self.write_long(bus, l.value as u32)?;
        }
        Ok(())
    }

    /// RDSIGS: the signals register.
    ///
    /// # Errors
    /// [`DriverError::BusyTimeout`].
    pub fn read_signals<B: IoBus + ?Sized>(&self, bus: &mut B) -> Result<u16, DriverError> {
        self.cmd_read1(bus, opcode::RDSIGS)
    }

    /// RDIP: the index register, counts.
    ///
    /// # Errors
    /// [`DriverError::BusyTimeout`].
    pub fn read_index_position<B: IoBus + ?Sized>(&self, bus: &mut B) -> Result<i32, DriverError> {
        Ok(self.cmd_read2(bus, opcode::RDIP)? as i32)
    }

    /// RDDP: desired position, counts.
    ///
    /// # Errors
    /// [`DriverError::BusyTimeout`].
    pub fn read_desired_position<B: IoBus + ?Sized>(
        &self,
        bus: &mut B,
    ) -> Result<i32, DriverError> {
        Ok(self.cmd_read2(bus, opcode::RDDP)? as i32)
    }

    /// RDRP: actual position, counts.
    ///
    /// # Errors
    /// [`DriverError::BusyTimeout`].
    pub fn read_real_position<B: IoBus + ?Sized>(&self, bus: &mut B) -> Result<i32, DriverError> {
        Ok(self.cmd_read2(bus, opcode::RDRP)? as i32)
    }

    /// RDDV: desired velocity, signed 16.16 counts/sample.
    ///
    /// # Errors
    /// [`DriverError::BusyTimeout`].
    pub fn read_desired_velocity<B: IoBus + ?Sized>(
        &self,
        bus: &mut B,
    ) -> Result<i32, DriverError> {
        Ok(self.cmd_read2(bus, opcode::RDDV)? as i32)
    }

    /// RDRV: actual velocity, integer counts/sample.
    ///
    /// # Errors
    /// [`DriverError::BusyTimeout`].
    pub fn read_real_velocity<B: IoBus + ?Sized>(&self, bus: &mut B) -> Result<i16, DriverError> {
        Ok(self.cmd_read1(bus, opcode::RDRV)? as i16)
    }

    /// RDSUM: the integration term (within ±il).
    ///
    /// # Errors
    /// [`DriverError::BusyTimeout`].
    pub fn read_integration_sum<B: IoBus + ?Sized>(&self, bus: &mut B) -> Result<i16, DriverError> {
        Ok(self.cmd_read1(bus, opcode::RDSUM)? as i16)
    }
}

/// Loads one trajectory per channel, then issues the STTs back to back so that all channels
/// start in the same LM628 sample (no sample boundary can fall between STTs written within one
/// sample period; the emulator latches each STT for its next sample).
///
/// # Errors
/// The first error of any channel (nothing is started if a load fails).
pub fn load_and_start<B: IoBus + ?Sized>(
    bus: &mut B,
    channels: &[(Lm628Driver, Trajectory)],
) -> Result<(), DriverError> {
    for (d, t) in channels {
        t.validate()?;
        let _ = d;
    }
    for (d, t) in channels {
        d.ltrj(bus, t)?;
    }
    start_all(bus, channels.iter().map(|(d, _)| d))
}

/// Issues STT to every given chip, back to back.
///
/// # Errors
/// The first [`DriverError::BusyTimeout`].
pub fn start_all<'a, B: IoBus + ?Sized>(
    bus: &mut B,
    chips: impl IntoIterator<Item = &'a Lm628Driver>,
) -> Result<(), DriverError> {
    for d in chips {
        d.stt(bus)?;
    }
    Ok(())
}

/// Starts several chips with **one** STT byte written to a shared-CS broadcast command port
/// (see `XtBusConfig::broadcast_command_port`): waits until every chip is ready, then writes
/// STT once, so all chips latch it in the same bus cycle.
///
/// # Errors
/// The first [`DriverError::BusyTimeout`] (nothing is written then).
pub fn start_all_shared_cs<'a, B: IoBus + ?Sized>(
    bus: &mut B,
    chips: impl IntoIterator<Item = &'a Lm628Driver>,
    broadcast_port: u16,
) -> Result<(), DriverError> {
    for d in chips {
        d.wait_ready(bus)?;
    }
    bus.write_u8(broadcast_port, opcode::STT);
    Ok(())
}
