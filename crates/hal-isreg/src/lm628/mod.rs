//! National Semiconductor LM628 precision motion controller: register map, command set,
//! host driver and (feature `emulator`) a sample-accurate chip emulator.
//!
//! Every fact here comes from `docs/reference/hardware.md` §1; points marked **UNVERIFIED** there are
//! parameters or documented choices (see `docs/errata/hardware.md`).

pub mod driver;
#[cfg(feature = "emulator")]
pub mod emu;
#[cfg(feature = "emulator")]
mod profile;

/// LM628 opcodes (docs/reference/hardware.md §1.2). There are no others.
pub mod opcode {
    /// Reset the chip (0 data bytes).
    pub const RESET: u8 = 0x00;
    /// Start trajectory (0 bytes).
    pub const STT: u8 = 0x01;
    /// Define home: actual position = 0 (0 bytes).
    pub const DFH: u8 = 0x02;
    /// Set index position capture (0 bytes).
    pub const SIP: u8 = 0x03;
    /// Update filter: copy the filter input buffers to the working set (0 bytes).
    pub const UDF: u8 = 0x04;
    /// 8-bit output port (0 bytes).
    pub const PORT8: u8 = 0x05;
    /// 12-bit output port (0 bytes).
    pub const PORT12: u8 = 0x06;
    /// Read desired velocity, 16.16 signed (4 bytes read).
    pub const RDDV: u8 = 0x07;
    /// Read desired position (4 bytes read).
    pub const RDDP: u8 = 0x08;
    /// Read index position (4 bytes read).
    pub const RDIP: u8 = 0x09;
    /// Read real (actual) position (4 bytes read).
    pub const RDRP: u8 = 0x0A;
    /// Read real velocity, integer counts/sample (2 bytes read).
    pub const RDRV: u8 = 0x0B;
    /// Read signals register (2 bytes read).
    pub const RDSIGS: u8 = 0x0C;
    /// Read integration-term sum (2 bytes read).
    pub const RDSUM: u8 = 0x0D;
    /// Load position-error threshold, stop motor on excess (2 bytes written).
    pub const LPES: u8 = 0x1A;
    /// Load position-error threshold for interrupt only (2 bytes written).
    pub const LPEI: u8 = 0x1B;
    /// Mask interrupts (2 bytes written).
    pub const MSKI: u8 = 0x1C;
    /// Reset interrupt flags (2 bytes written).
    pub const RSTI: u8 = 0x1D;
    /// Load filter parameters (2–10 bytes written).
    pub const LFIL: u8 = 0x1E;
    /// Load trajectory parameters (2–14 bytes written).
    pub const LTRJ: u8 = 0x1F;
    /// Set breakpoint, absolute (4 bytes written).
    pub const SBPA: u8 = 0x20;
    /// Set breakpoint, relative to the target position (4 bytes written).
    pub const SBPR: u8 = 0x21;
}

/// Status byte bits (docs/reference/hardware.md §1.3).
pub mod status {
    /// Busy handshake bit.
    pub const BUSY: u8 = 1 << 0;
    /// Command error (interrupt flag).
    pub const COMMAND_ERROR: u8 = 1 << 1;
    /// Trajectory complete (interrupt flag).
    pub const TRAJECTORY_COMPLETE: u8 = 1 << 2;
    /// Index pulse observed (interrupt flag).
    pub const INDEX: u8 = 1 << 3;
    /// Position counter wrap-around (interrupt flag).
    pub const WRAPAROUND: u8 = 1 << 4;
    /// Excessive position error (interrupt flag).
    pub const POSITION_ERROR: u8 = 1 << 5;
    /// Breakpoint reached (interrupt flag).
    pub const BREAKPOINT: u8 = 1 << 6;
    /// Motor off.
    pub const MOTOR_OFF: u8 = 1 << 7;
    /// The six interrupt flags (bits 1–6).
    pub const INTERRUPT_FLAGS: u8 = 0x7E;
    /// Status after a completed reset (docs/reference/hardware.md §1.1; 0xC4 is also accepted from real chips).
    pub const AFTER_RESET: u8 = 0x84;
    /// Status after `RSTI 0x0000` following a reset (0xC0 also accepted).
    pub const AFTER_RESET_RSTI: u8 = 0x80;
}

/// Signals register bits (RDSIGS, docs/reference/hardware.md §1.3).
pub mod signals {
    /// Acquire next index (set by SIP, cleared at the index).
    pub const ACQUIRE_INDEX: u16 = 1 << 0;
    /// 8-bit output mode (set by reset and PORT8, cleared by PORT12).
    pub const OUTPUT_8BIT: u16 = 1 << 8;
    /// Turn-off-on-error mode (set by LPES, cleared by LPEI).
    pub const TURN_OFF_ON_ERROR: u16 = 1 << 9;
    /// On target: the trajectory generator has finished (cleared by the next STT).
    pub const ON_TARGET: u16 = 1 << 10;
    /// Velocity mode (takes effect at STT).
    pub const VELOCITY_MODE: u16 = 1 << 11;
    /// Forward direction (velocity mode; takes effect at STT).
    pub const FORWARD: u16 = 1 << 12;
    /// UDF executed (lasts one sample).
    pub const UDF_EXECUTED: u16 = 1 << 13;
    /// Acceleration loaded but not yet used by an STT (UNVERIFIED meaning).
    pub const ACCEL_LOADED: u16 = 1 << 14;
    /// Host interrupt output (HI) is active.
    pub const HOST_INTERRUPT: u16 = 1 << 15;
}

/// Filter control word bits (LFIL first word, docs/reference/hardware.md §1.5).
pub mod filter_ctl {
    /// Load kp.
    pub const LOAD_KP: u16 = 1 << 3;
    /// Load ki.
    pub const LOAD_KI: u16 = 1 << 2;
    /// Load kd.
    pub const LOAD_KD: u16 = 1 << 1;
    /// Load il (integration limit).
    pub const LOAD_IL: u16 = 1 << 0;
    /// Shift of the derivative sampling code ds (bits 15–8).
    pub const DS_SHIFT: u16 = 8;
}

/// Trajectory control word bits (LTRJ first word, docs/reference/hardware.md §1.6).
pub mod traj_ctl {
    /// Forward direction (velocity mode only).
    pub const FORWARD: u16 = 1 << 12;
    /// Velocity mode (0 = position mode).
    pub const VELOCITY_MODE: u16 = 1 << 11;
    /// Stop smoothly with the programmed acceleration.
    pub const STOP_SMOOTH: u16 = 1 << 10;
    /// Stop abruptly (maximum deceleration).
    pub const STOP_ABRUPT: u16 = 1 << 9;
    /// Turn the motor off (output = zero code).
    pub const MOTOR_OFF: u16 = 1 << 8;
    /// Acceleration will be loaded (2 words follow).
    pub const LOAD_ACCEL: u16 = 1 << 5;
    /// Loaded acceleration is relative.
    pub const ACCEL_RELATIVE: u16 = 1 << 4;
    /// Velocity will be loaded (2 words follow).
    pub const LOAD_VEL: u16 = 1 << 3;
    /// Loaded velocity is relative.
    pub const VEL_RELATIVE: u16 = 1 << 2;
    /// Position will be loaded (2 words follow).
    pub const LOAD_POS: u16 = 1 << 1;
    /// Loaded position is relative.
    pub const POS_RELATIVE: u16 = 1 << 0;
    /// The three mutually exclusive stop bits.
    pub const STOP_BITS: u16 = STOP_SMOOTH | STOP_ABRUPT | MOTOR_OFF;
}

/// Interrupt source bits for MSKI / RSTI (low byte bits 1–6, docs/reference/hardware.md §1.2).
pub mod irq {
    /// Command error.
    pub const COMMAND_ERROR: u16 = 1 << 1;
    /// Trajectory complete.
    pub const TRAJECTORY_COMPLETE: u16 = 1 << 2;
    /// Index pulse.
    pub const INDEX: u16 = 1 << 3;
    /// Wrap-around.
    pub const WRAPAROUND: u16 = 1 << 4;
    /// Excessive position error.
    pub const POSITION_ERROR: u16 = 1 << 5;
    /// Breakpoint.
    pub const BREAKPOINT: u16 = 1 << 6;
    /// All six sources.
    pub const ALL: u16 = 0x7E;
}

/// Lowest legal value of 32-bit position / breakpoint data (0xC0000000 = −2^30).
pub const POSITION_MIN_COUNTS: i32 = -(1 << 30);
/// Highest legal value of 32-bit position / breakpoint data (0x3FFFFFFF = 2^30 − 1).
pub const POSITION_MAX_COUNTS: i32 = (1 << 30) - 1;
/// Highest legal 16.16 velocity / acceleration word (0x3FFFFFFF).
pub const VEL_ACC_MAX_WORD: u32 = 0x3FFF_FFFF;
/// Highest legal position-error threshold (LPEI/LPES).
pub const ERROR_THRESHOLD_MAX: u16 = 0x7FFF;

/// Number of data **words** a command carries before any control word is seen, and whether they
/// are written (`true`) or read (`false`). LFIL and LTRJ report 1 (their control word); the rest
/// follows from it. `None` for an unknown opcode.
#[must_use]
pub const fn command_words(op: u8) -> Option<(u8, bool)> {
    use opcode::*;
    Some(match op {
        RESET | STT | DFH | SIP | UDF | PORT8 | PORT12 => (0, true),
        RDDV | RDDP | RDIP | RDRP => (2, false),
        RDRV | RDSIGS | RDSUM => (1, false),
        LPES | LPEI | MSKI | RSTI => (1, true),
        LFIL | LTRJ => (1, true),
        SBPA | SBPR => (2, true),
        _ => return None,
    })
}

/// Number of words after the LFIL control word (one per selected coefficient).
#[must_use]
pub const fn lfil_extra_words(control: u16) -> u8 {
    (control & 0x000F).count_ones() as u8
}

/// Number of words after the LTRJ control word (two per loaded quantity).
#[must_use]
pub const fn ltrj_extra_words(control: u16) -> u8 {
    let mut n = 0;
    if control & traj_ctl::LOAD_ACCEL != 0 {
        n += 2;
    }
    if control & traj_ctl::LOAD_VEL != 0 {
        n += 2;
    }
    if control & traj_ctl::LOAD_POS != 0 {
        n += 2;
    }
    n
}

/// The I/O ports of one LM628: command/status port (PS = 0) and data port (PS = 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChipPorts {
    /// Command port: write = command byte, read = status byte.
    pub command: u16,
    /// Data port: 16-bit words, high byte first.
    pub data: u16,
}

/// The four PID coefficients and the derivative sampling code of one LFIL.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FilterParams {
    /// Proportional gain kp.
    pub kp: u16,
    /// Integral gain ki.
    pub ki: u16,
    /// Derivative gain kd.
    pub kd: u16,
    /// Integration limit il (clamp of the ki product).
    pub il: u16,
    /// Derivative sampling code ds: the derivative interval is (ds + 1)·T_s.
    pub ds: u8,
}

impl FilterParams {
    /// The LFIL control word that loads all four coefficients with this `ds`.
    #[must_use]
    pub const fn control_word_all(&self) -> u16 {
        ((self.ds as u16) << filter_ctl::DS_SHIFT) | 0x000F
    }
}

/// Trajectory mode selected by LTRJ (takes effect at STT).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrajMode {
    /// Position mode: trapezoid (or triangle) profile to the target position.
    Position,
    /// Velocity mode in the given direction.
    Velocity {
        /// `true` = forward (positive counts).
        forward: bool,
    },
}

/// Stop request of an LTRJ (bits 8–10; at most one).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopKind {
    /// Decelerate with the programmed acceleration.
    Smooth,
    /// Stop at once (maximum deceleration).
    Abrupt,
    /// Turn the motor off (zero-code output).
    MotorOff,
}
