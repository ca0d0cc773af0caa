//! Error types: small `Copy` enums with a `Display` that names the value and its unit.

use core::fmt;

use hal_isreg::adc::AdcError;
use hal_isreg::lm628::driver::DriverError;
use kinematics::KinematicsError;

/// A rejected [`crate::FirmwareConfig`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ConfigError {
    /// A value that must be finite and > 0 is not.
    NotPositive {
        /// The field.
        field: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A value is outside its allowed interval.
    OutOfRange {
        /// The field.
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// Smallest allowed value.
        min: f64,
        /// Largest allowed value.
        max: f64,
    },
    /// A field contains NaN or ±∞.
    NonFinite {
        /// The field.
        field: &'static str,
    },
    /// A motor is mapped to a channel that does not exist (0…5).
    InvalidChannel {
        /// Motor index 0…4.
        motor: u8,
        /// The channel given.
        channel: u8,
    },
    /// Two motors share one LM628 channel.
    DuplicateChannel {
        /// The channel.
        channel: u8,
    },
    /// A force-control servo gain set has an integral term (§3 forbids it).
    IntegralInForceMode {
        /// Motor index 0…4.
        motor: u8,
        /// The rejected `ki`.
        ki: u16,
    },
    /// A workspace box with `min ≥ max` (or non-finite) on an axis.
    EmptyWorkspace {
        /// Axis 0 = x, 1 = y, 2 = z.
        axis: u8,
    },
    /// The force filter cannot be designed.
    Filter(mrac::ConfigError),
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NotPositive { field, value } => {
                write!(
                    f,
                    "firmware config `{field}` must be finite and > 0, got {value}"
                )
            }
            Self::OutOfRange {
                field,
                value,
                min,
                max,
            } => write!(
                f,
                "firmware config `{field}` = {value} is outside [{min}, {max}]"
            ),
            Self::NonFinite { field } => write!(f, "firmware config `{field}` must be finite"),
            Self::InvalidChannel { motor, channel } => write!(
                f,
                "motor {} mapped to LM628 channel {channel}, which does not exist (0..=5)",
                motor + 1
            ),
            Self::DuplicateChannel { channel } => {
                write!(f, "LM628 channel {channel} is assigned to two motors")
            }
            Self::IntegralInForceMode { motor, ki } => write!(
                f,
                "force-mode servo gains of motor {} have ki = {ki}; force control needs ki = 0 (§3)",
                motor + 1
            ),
            Self::EmptyWorkspace { axis } => {
                write!(
                    f,
                    "workspace box axis {axis} has min >= max or is not finite (mm)"
                )
            }
            Self::Filter(e) => write!(f, "force filter: {e}"),
        }
    }
}

impl core::error::Error for ConfigError {}

/// A failed [`crate::Firmware::startup`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StartupError {
    /// Nothing answers at a channel's command port (open bus reads 0xFF).
    BoardMissing {
        /// The LM628 channel.
        channel: u8,
        /// Its command port.
        port: u16,
    },
    /// The LM628 driver failed on a channel (busy timeout, reset status).
    Lm628 {
        /// The LM628 channel.
        channel: u8,
        /// The driver error.
        error: DriverError,
    },
    /// The A/D card failed during taring.
    Adc(AdcError),
    /// A force channel saturated while taring (the sensor is loaded or broken).
    TareSaturated {
        /// Axis 0 = Fx, 1 = Fy, 2 = Fz, 3 = Mz.
        axis: u8,
    },
    /// A resolver module signals loss of track at start-up.
    LossOfTrack {
        /// Motor index 0…4.
        motor: u8,
    },
    /// The home position is not a valid joint configuration (kinematics error).
    Kinematics(KinematicsError),
}

impl fmt::Display for StartupError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::BoardMissing { channel, port } => write!(
                f,
                "no ISREG-2 board answers for LM628 channel {channel} at port {port:#06x}"
            ),
            Self::Lm628 { channel, error } => write!(f, "LM628 channel {channel}: {error}"),
            Self::Adc(e) => write!(f, "force-sensor taring: {e}"),
            Self::TareSaturated { axis } => {
                write!(f, "force-sensor axis {axis} saturated while taring (±10 V)")
            }
            Self::LossOfTrack { motor } => {
                write!(
                    f,
                    "resolver module of motor {} signals loss of track",
                    motor + 1
                )
            }
            Self::Kinematics(e) => write!(f, "home pose: {e}"),
        }
    }
}

impl core::error::Error for StartupError {}

/// A rejected command (nothing was changed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CommandError {
    /// [`crate::Firmware::startup`] has not succeeded yet.
    NotStarted,
    /// A fault is latched: clear it with [`crate::Firmware::clear_faults`] first.
    FaultLatched,
    /// A motion is running: stop it first ([`crate::Firmware::request_stop`]).
    Busy,
    /// The command needs another mode (e.g. an impedance change outside force control).
    WrongMode,
    /// A value is NaN or ±∞.
    NonFinite {
        /// The parameter.
        field: &'static str,
    },
    /// A value is outside its allowed interval.
    OutOfRange {
        /// The parameter.
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// Smallest allowed value.
        min: f64,
        /// Largest allowed value.
        max: f64,
    },
    /// The target is not reachable or violates the joint limits.
    Kinematics(KinematicsError),
    /// A force-controller parameter set was rejected.
    Controller(mrac::ConfigError),
    /// A path point leaves the workspace box.
    OutsideWorkspace {
        /// Axis 0 = x, 1 = y, 2 = z.
        axis: u8,
        /// The coordinate, mm.
        value_mm: f64,
    },
    /// The 1-DOF chain (4.1)–(4.4) needs joint 2 at 0 (it is `q2`, rad).
    OneDofNeedsJoint2AtZero {
        /// Current `q2`, rad.
        q2_rad: f64,
    },
}

impl fmt::Display for CommandError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NotStarted => write!(f, "firmware not started (call startup first)"),
            Self::FaultLatched => write!(f, "a supervisor fault is latched; clear it first"),
            Self::Busy => write!(f, "a motion is running; stop it first"),
            Self::WrongMode => write!(f, "command not valid in the current mode"),
            Self::NonFinite { field } => write!(f, "command parameter `{field}` must be finite"),
            Self::OutOfRange {
                field,
                value,
                min,
                max,
            } => write!(
                f,
                "command parameter `{field}` = {value} is outside [{min}, {max}]"
            ),
            Self::Kinematics(e) => write!(f, "target: {e}"),
            Self::Controller(e) => write!(f, "force controller: {e}"),
            Self::OutsideWorkspace { axis, value_mm } => write!(
                f,
                "path leaves the workspace on axis {axis} at {value_mm} mm"
            ),
            Self::OneDofNeedsJoint2AtZero { q2_rad } => write!(
                f,
                "1-DOF force control needs joint 2 at 0 rad, it is at {q2_rad} rad"
            ),
        }
    }
}

impl core::error::Error for CommandError {}
