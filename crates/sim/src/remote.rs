//! Commands from another process over iceoryx2: change the force reference (1-DOF or per
//! axis), the impedance `M, B, K`, the adaptation gains and the reference model, or request a
//! stop, while a `sim run --live` runs (`sim command SERVICE …`, or any iceoryx2 client in any
//! language).
//!
//! # Service
//! Request-response, `ipc` service type, name `<live service>/cmd` ([`command_service_name`];
//! the live service is `irb6/<scenario>/<pid>` unless given). Request type
//! [`Irb6CommandV1`], response type [`Irb6CommandReplyV1`]. QoS (every side must ask for the
//! same: [`open_command_service`] does):
//!
//! | setting | value |
//! |---|---|
//! | request / response type names | `Irb6CommandV1` / `Irb6CommandReplyV1` |
//! | max active requests per client | [`MAX_ACTIVE_REQUESTS`] = 4 |
//! | max response buffer | 2 |
//! | max clients / servers | [`MAX_CLIENTS`] = 8 / 1 |
//! | safe overflow (requests, responses) | on, on |
//!
//! # Life of a command
//! The run loop polls the server once per firmware cycle, **between** cycles
//! ([`crate::observe::CycleObserver::between_cycles`]), without blocking (at most
//! [`MAX_PER_CYCLE`] requests per cycle). Each request is checked by [`validate`] (non-finite
//! values, documented ranges [`CommandLimits`], the Lyapunov condition (3.31) `wp/wd < 2ζω`)
//! and then [`apply`]-ed to the firmware (which may still refuse it, e.g. an impedance change
//! outside force control). A rejected command is never applied; the reply carries a typed
//! reason ([`reason`] code, the value and its allowed interval, a UTF-8 text). An accepted
//! command takes effect at the start of the next firmware cycle: the record with
//! `run_seq = reply.effective_run_seq` is the first one that shows it. Every command (accepted
//! or not) is recorded in `run.mcap` (`/irb6/v<i>/commands` + a `foxglove.Log` line).
//!
//! Only the firmware scenarios (`firmware_1dof`, `firmware_3axis`) poll commands; the
//! chapter-4 scenarios have no firmware (a client gets no reply and times out).
//!
//! # Layout (little-endian, `#[repr(C)]`, alignment 8, no padding; pinned by tests)
//! [`Irb6CommandV1`] (96 bytes): `seq: u64` (chosen by the sender, echoed), `kind: u32`
//! ([`kind`]), `arg: u32` (axis 0 = x, 1 = y, 2 = z, or the stop kind 0 smooth / 1 abrupt /
//! 2 motor off), `values: [f64; 10]` (by kind, units below).
//!
//! | kind | code | `arg` | `values` |
//! |---|---|---|---|
//! | `SET_FORCE` | 1 | – | `[0]` pressing force along −z, N (1-DOF and 3-axis: x, y kept) |
//! | `SET_FORCE_AXES` | 2 | – | `[0..3]` reference `fR` (x, y, z) base axes, N |
//! | `SET_IMPEDANCE` | 3 | axis | `[0..3]` `M` N·s²/mm, `B` N·s/mm, `K` N/mm |
//! | `SET_GAINS` | 4 | axis | `[0..10]` `a1 a2 b1 b2 c1 c2 wp wd ζ ω` (rad/s) |
//! | `STOP` | 5 | stop kind | – |
//!
//! [`Irb6CommandReplyV1`] (248 bytes): `seq: u64`, `received_run_seq: u64` (the last record
//! before the command was read), `effective_run_seq: u64` (first record showing it),
//! `effective_index: u64` (that record's index in the variant's trace), `value: f64`,
//! `min: f64`, `max: f64` (the offending value and its interval, NaN if not applicable),
//! `status: u32` (0 accepted, 1 rejected), `reason: u32` ([`reason`]), `kind: u32`,
//! `variant: u32`, `message: [u8; 176]` (UTF-8, NUL-padded).

use std::time::{Duration, Instant};

use firmware::{Axis, CommandError, Firmware, FirmwareConfig, StateRecord, StopKind};
use iceoryx2::port::server::Server;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::request_response::PortFactory;
use mrac::{ConfigError, ImpedanceParams, MracConfig, MracGains};

use crate::error::SimError;
use crate::observe::CycleObserver;
use crate::scenario::Variant;

pub use payload::{Irb6CommandReplyV1, Irb6CommandV1};

/// Requests the server reads per cycle at most (the rest wait for the next cycle).
pub const MAX_PER_CYCLE: usize = 4;
/// Outstanding requests per client.
pub const MAX_ACTIVE_REQUESTS: usize = 4;
/// Clients the service is created for.
pub const MAX_CLIENTS: usize = 8;

/// `kind` codes of [`Irb6CommandV1`].
pub mod kind {
    /// Pressing force along −z, N (`values[0]`).
    pub const SET_FORCE: u32 = 1;
    /// Reference force per axis, base axes, N (`values[0..3]`).
    pub const SET_FORCE_AXES: u32 = 2;
    /// Impedance of axis `arg`: `M, B, K` (`values[0..3]`).
    pub const SET_IMPEDANCE: u32 = 3;
    /// Gains and reference model of axis `arg` (`values[0..10]`).
    pub const SET_GAINS: u32 = 4;
    /// Stop (`arg` = 0 smooth, 1 abrupt, 2 motor off).
    pub const STOP: u32 = 5;
}

/// `reason` codes of [`Irb6CommandReplyV1`] (0 = accepted).
pub mod reason {
    /// Accepted.
    pub const NONE: u32 = 0;
    /// A value is NaN or ±∞.
    pub const NON_FINITE: u32 = 1;
    /// A value is outside its documented interval.
    pub const OUT_OF_RANGE: u32 = 2;
    /// The gains violate the Lyapunov condition (3.31) `wp/wd < 2ζω`.
    pub const LYAPUNOV: u32 = 3;
    /// Another force-controller configuration error.
    pub const CONTROLLER: u32 = 4;
    /// The firmware refused it (e.g. not in force control).
    pub const FIRMWARE: u32 = 5;
    /// Unknown `kind`.
    pub const UNKNOWN_KIND: u32 = 6;
    /// `arg` is not a valid axis or stop kind.
    pub const BAD_ARG: u32 = 7;
}

#[allow(unsafe_code)] // the `ZeroCopySend` derive emits an `unsafe impl` (plain-data check)
mod payload {
    use iceoryx2::prelude::ZeroCopySend;

    /// A command request (module docs: layout and kinds).
    #[repr(C)]
    #[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
    #[type_name("Irb6CommandV1")]
    pub struct Irb6CommandV1 {
        /// Sender's sequence number, echoed in the reply.
        pub seq: u64,
        /// [`super::kind`] code.
        pub kind: u32,
        /// Axis (0 x, 1 y, 2 z) or stop kind (0 smooth, 1 abrupt, 2 motor off).
        pub arg: u32,
        /// Parameters by kind (module docs).
        pub values: [f64; 10],
    }

    /// Length of [`Irb6CommandReplyV1::message`], bytes.
    pub const MESSAGE_LEN: usize = 176;

    /// The reply to one command (module docs: layout).
    #[repr(C)]
    #[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
    #[type_name("Irb6CommandReplyV1")]
    pub struct Irb6CommandReplyV1 {
        /// The request's `seq`.
        pub seq: u64,
        /// `run_seq` of the last record before the command was read.
        pub received_run_seq: u64,
        /// `run_seq` of the first record that shows the change (accepted commands).
        pub effective_run_seq: u64,
        /// That record's index in the variant's trace (CSV row, state message).
        pub effective_index: u64,
        /// The offending value (rejections), else NaN.
        pub value: f64,
        /// Smallest allowed value (range rejections), else NaN.
        pub min: f64,
        /// Largest allowed value (range rejections), else NaN.
        pub max: f64,
        /// 0 accepted, 1 rejected.
        pub status: u32,
        /// [`super::reason`] code.
        pub reason: u32,
        /// The request's `kind`.
        pub kind: u32,
        /// Variant index in the scenario.
        pub variant: u32,
        /// Human-readable outcome, UTF-8, NUL-padded.
        pub message: [u8; MESSAGE_LEN],
    }

    impl Default for Irb6CommandReplyV1 {
        fn default() -> Self {
            Self {
                seq: 0,
                received_run_seq: 0,
                effective_run_seq: 0,
                effective_index: 0,
                value: f64::NAN,
                min: f64::NAN,
                max: f64::NAN,
                status: 0,
                reason: 0,
                kind: 0,
                variant: 0,
                message: [0; MESSAGE_LEN],
            }
        }
    }

    impl Irb6CommandReplyV1 {
        /// The message text (up to the first NUL; invalid UTF-8 is cut at the last valid
        /// character).
        #[must_use]
        pub fn message_str(&self) -> &str {
            let n = self
                .message
                .iter()
                .position(|&b| b == 0)
                .unwrap_or(MESSAGE_LEN);
            match core::str::from_utf8(&self.message[..n]) {
                Ok(s) => s,
                Err(e) => core::str::from_utf8(&self.message[..e.valid_up_to()]).unwrap_or(""),
            }
        }
    }
}

/// A validated command (what [`validate`] returns and [`apply`] applies).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RemoteCommand {
    /// Pressing force along −z, N (3-axis: the x, y references are kept).
    SetForce {
        /// Pressing force (≥ 0), N.
        pressing_n: f64,
    },
    /// Reference force `fR` per axis, base axes, N.
    SetForceAxes {
        /// `fR` (x, y, z), N.
        reference_n: [f64; 3],
    },
    /// Impedance of one axis.
    SetImpedance {
        /// The axis.
        axis: Axis,
        /// `M, B, K`.
        params: ImpedanceParams,
    },
    /// Gains and reference model of one axis (other MRAC settings of the running axis kept).
    SetGains {
        /// The axis.
        axis: Axis,
        /// `a1 … wd`.
        gains: MracGains,
        /// Reference-model damping ratio `ζ`.
        zeta: f64,
        /// Reference-model natural frequency `ω`, rad/s.
        omega_rad_s: f64,
    },
    /// Stop the motion.
    Stop(StopKind),
}

/// Why a command was rejected (typed; [`std::fmt::Display`] says what and where).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rejection {
    /// A value is NaN or ±∞.
    NonFinite {
        /// The parameter (with its unit in the name).
        field: &'static str,
        /// The value.
        value: f64,
    },
    /// A value is outside its interval.
    OutOfRange {
        /// The parameter (with its unit in the name).
        field: &'static str,
        /// The value.
        value: f64,
        /// Smallest allowed value.
        min: f64,
        /// Largest allowed value.
        max: f64,
    },
    /// (3.31) `wp/wd < 2ζω` violated.
    Lyapunov {
        /// `wp/wd`, 1/s.
        wp_over_wd: f64,
        /// `2ζω`, 1/s.
        two_zeta_omega: f64,
    },
    /// Another MRAC / impedance configuration error.
    Controller(ConfigError),
    /// The firmware refused the command.
    Firmware(CommandError),
    /// Unknown `kind` code.
    UnknownKind(u32),
    /// `arg` is not a valid axis / stop kind for `kind`.
    BadArg {
        /// The kind.
        kind: u32,
        /// The argument.
        arg: u32,
    },
}

impl Rejection {
    /// The [`reason`] code.
    #[must_use]
    pub const fn code(&self) -> u32 {
        match self {
            Self::NonFinite { .. } => reason::NON_FINITE,
            Self::OutOfRange { .. } => reason::OUT_OF_RANGE,
            Self::Lyapunov { .. } => reason::LYAPUNOV,
            Self::Controller(_) => reason::CONTROLLER,
            Self::Firmware(_) => reason::FIRMWARE,
            Self::UnknownKind(_) => reason::UNKNOWN_KIND,
            Self::BadArg { .. } => reason::BAD_ARG,
        }
    }

    /// (value, min, max) for the reply (NaN where not applicable).
    #[must_use]
    pub const fn value_range(&self) -> (f64, f64, f64) {
        match *self {
            Self::NonFinite { value, .. } => (value, f64::NAN, f64::NAN),
            Self::OutOfRange {
                value, min, max, ..
            } => (value, min, max),
            Self::Lyapunov {
                wp_over_wd,
                two_zeta_omega,
            } => (wp_over_wd, f64::NAN, two_zeta_omega),
            _ => (f64::NAN, f64::NAN, f64::NAN),
        }
    }
}

impl std::fmt::Display for Rejection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Self::NonFinite { field, value } => write!(f, "`{field}` = {value} is not finite"),
            Self::OutOfRange {
                field,
                value,
                min,
                max,
            } => write!(f, "`{field}` = {value} is outside [{min}, {max}]"),
            Self::Lyapunov {
                wp_over_wd,
                two_zeta_omega,
            } => write!(
                f,
                "Lyapunov condition (3.31) wp/wd < 2*zeta*omega violated: wp/wd = {wp_over_wd} 1/s >= 2*zeta*omega = {two_zeta_omega} 1/s"
            ),
            Self::Controller(e) => write!(f, "force controller: {e}"),
            Self::Firmware(e) => write!(f, "firmware: {e}"),
            Self::UnknownKind(k) => write!(f, "unknown command kind {k}"),
            Self::BadArg { kind, arg } => write!(f, "command kind {kind}: invalid arg {arg}"),
        }
    }
}

impl std::error::Error for Rejection {}

/// The accepted intervals of [`validate`] (inclusive; documented defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandLimits {
    /// `|fR|` per axis at most (default: the firmware's force limit
    /// `firmware::SupervisorLimits::force_limit_n`, 150 N, which also bounds the firmware's own
    /// reference-force check; [`CommandLimits::from_firmware`] follows a configured one), N.
    pub force_limit_n: f64,
    /// `M` interval, N·s²/mm (default 0.01 … 100).
    pub mass_n_s2_per_mm: (f64, f64),
    /// `B` interval, N·s/mm (default 0 … 1000).
    pub damping_n_s_per_mm: (f64, f64),
    /// `K` interval, N/mm (default 0.01 … 1000).
    pub stiffness_n_per_mm: (f64, f64),
    /// Each of `a1 … c2` at most (default 100; and > 0).
    pub gain_max: f64,
    /// `wp`, `wd` at most (default 1000; and > 0).
    pub weight_max: f64,
    /// `ζ` interval (default 0.05 … 10).
    pub zeta: (f64, f64),
    /// `ω` interval, rad/s (default 0.1 … 200).
    pub omega_rad_s: (f64, f64),
}

impl Default for CommandLimits {
    fn default() -> Self {
        Self {
            // one source of truth: the firmware supervisor's default force limit
            force_limit_n: firmware::SupervisorLimits::default().force_limit_n,
            mass_n_s2_per_mm: (0.01, 100.0),
            damping_n_s_per_mm: (0.0, 1000.0),
            stiffness_n_per_mm: (0.01, 1000.0),
            gain_max: 100.0,
            weight_max: 1000.0,
            zeta: (0.05, 10.0),
            omega_rad_s: (0.1, 200.0),
        }
    }
}

impl CommandLimits {
    /// The defaults with the firmware's force limit.
    #[must_use]
    pub fn from_firmware(cfg: &FirmwareConfig) -> Self {
        Self {
            force_limit_n: cfg.limits.force_limit_n,
            ..Self::default()
        }
    }
}

fn in_range(field: &'static str, value: f64, (min, max): (f64, f64)) -> Result<f64, Rejection> {
    if !value.is_finite() {
        return Err(Rejection::NonFinite { field, value });
    }
    if value < min || value > max {
        return Err(Rejection::OutOfRange {
            field,
            value,
            min,
            max,
        });
    }
    Ok(value)
}

fn positive_max(field: &'static str, value: f64, max: f64) -> Result<f64, Rejection> {
    let v = in_range(field, value, (0.0, max))?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(Rejection::OutOfRange {
            field,
            value,
            min: f64::MIN_POSITIVE,
            max,
        })
    }
}

fn axis_of(kind: u32, arg: u32) -> Result<Axis, Rejection> {
    match arg {
        0 => Ok(Axis::X),
        1 => Ok(Axis::Y),
        2 => Ok(Axis::Z),
        _ => Err(Rejection::BadArg { kind, arg }),
    }
}

fn controller(e: ConfigError) -> Rejection {
    match e {
        ConfigError::LyapunovCondition {
            wp_over_wd,
            two_zeta_omega,
        } => Rejection::Lyapunov {
            wp_over_wd,
            two_zeta_omega,
        },
        e => Rejection::Controller(e),
    }
}

const FORCE_AXES: [&str; 3] = ["fr_x_n", "fr_y_n", "fr_z_n"];
const GAIN_NAMES: [&str; 8] = ["a1", "a2", "b1", "b2", "c1", "c2", "wp", "wd_s"];

/// Checks a raw command without touching anything: finite values, the [`CommandLimits`]
/// intervals, valid axis / stop kind, and for gains the Lyapunov condition (3.31)
/// `wp/wd < 2ζω` (through `mrac::MracConfigBuilder::build`). Reusable by any command source
/// (fault injection feeds it bad setpoints).
///
/// # Errors
/// The first violated rule as a [`Rejection`].
pub fn validate(cmd: &Irb6CommandV1, limits: &CommandLimits) -> Result<RemoteCommand, Rejection> {
    let v = &cmd.values;
    let f = limits.force_limit_n;
    match cmd.kind {
        kind::SET_FORCE => Ok(RemoteCommand::SetForce {
            pressing_n: in_range("pressing_force_n", v[0], (0.0, f))?,
        }),
        kind::SET_FORCE_AXES => {
            let mut reference_n = [0.0; 3];
            for k in 0..3 {
                reference_n[k] = in_range(FORCE_AXES[k], v[k], (-f, f))?;
            }
            Ok(RemoteCommand::SetForceAxes { reference_n })
        }
        kind::SET_IMPEDANCE => {
            let axis = axis_of(cmd.kind, cmd.arg)?;
            let m = in_range("mass_n_s2_per_mm", v[0], limits.mass_n_s2_per_mm)?;
            let b = in_range("damping_n_s_per_mm", v[1], limits.damping_n_s_per_mm)?;
            let k = in_range("stiffness_n_per_mm", v[2], limits.stiffness_n_per_mm)?;
            let params = ImpedanceParams::new(m, b, k).map_err(controller)?;
            Ok(RemoteCommand::SetImpedance { axis, params })
        }
        kind::SET_GAINS => {
            let axis = axis_of(cmd.kind, cmd.arg)?;
            let mut g = [0.0; 8];
            for i in 0..8 {
                let max = if i < 6 {
                    limits.gain_max
                } else {
                    limits.weight_max
                };
                g[i] = positive_max(GAIN_NAMES[i], v[i], max)?;
            }
            let zeta = in_range("zeta", v[8], limits.zeta)?;
            let omega_rad_s = in_range("omega_rad_s", v[9], limits.omega_rad_s)?;
            let gains = MracGains {
                a1: g[0],
                a2: g[1],
                b1: g[2],
                b2: g[3],
                c1: g[4],
                c2: g[5],
                wp: g[6],
                wd: g[7],
            };
            MracConfig::builder()
                .gains(gains)
                .reference_model(zeta, omega_rad_s)
                .build()
                .map_err(controller)?;
            Ok(RemoteCommand::SetGains {
                axis,
                gains,
                zeta,
                omega_rad_s,
            })
        }
        kind::STOP => Ok(RemoteCommand::Stop(match cmd.arg {
            0 => StopKind::Smooth,
            1 => StopKind::Abrupt,
            2 => StopKind::MotorOff,
            arg => {
                return Err(Rejection::BadArg {
                    kind: cmd.kind,
                    arg,
                });
            }
        })),
        k => Err(Rejection::UnknownKind(k)),
    }
}

/// Hands a validated command to the firmware (between cycles: it takes effect at the start
/// of the next [`Firmware::cycle`]). `rec` is the last record (its x, y references are kept
/// by [`RemoteCommand::SetForce`]). Gains replace only the gains and reference model of the
/// running axis's MRAC configuration (initial gains, bounds, sign kept).
///
/// # Errors
/// [`Rejection::Firmware`] if the firmware refuses (e.g. [`CommandError::WrongMode`]), or
/// [`Rejection::Controller`]/[`Rejection::Lyapunov`] if the merged configuration is invalid.
/// Nothing is changed then.
pub fn apply(fw: &mut Firmware, rec: &StateRecord, cmd: &RemoteCommand) -> Result<(), Rejection> {
    let fwe = Rejection::Firmware;
    match *cmd {
        RemoteCommand::SetForce { pressing_n } => {
            let mut fr = rec.force_ref_n;
            if fw.mode() == firmware::Mode::ForceZ1Dof {
                fr = [0.0; 3];
            }
            fr[2] = -pressing_n;
            fw.set_force_reference_n(fr).map_err(fwe)
        }
        RemoteCommand::SetForceAxes { reference_n } => {
            fw.set_force_reference_n(reference_n).map_err(fwe)
        }
        RemoteCommand::SetImpedance { axis, params } => {
            if fw.mode() == firmware::Mode::ForceZ1Dof && axis != Axis::Z {
                return Err(fwe(CommandError::WrongMode));
            }
            fw.set_impedance(axis, params).map_err(fwe)
        }
        RemoteCommand::SetGains {
            axis,
            gains,
            zeta,
            omega_rad_s,
        } => {
            let current = fw
                .axis_config(axis)
                .ok_or(Rejection::Firmware(CommandError::WrongMode))?
                .mrac;
            let cfg = current
                .to_builder()
                .gains(gains)
                .reference_model(zeta, omega_rad_s)
                .build()
                .map_err(controller)?;
            fw.set_gains(axis, cfg).map_err(fwe)
        }
        RemoteCommand::Stop(kind) => {
            fw.request_stop(kind);
            Ok(())
        }
    }
}

/// What the server does with one request, for any command source (the command service,
/// fault injection of a bad setpoint): [`validate`], then [`apply`] between cycles. On `Err`
/// nothing was changed.
///
/// # Errors
/// The [`Rejection`] of [`validate`] or [`apply`].
pub fn handle(
    fw: &mut Firmware,
    rec: &StateRecord,
    limits: &CommandLimits,
    request: &Irb6CommandV1,
) -> Result<RemoteCommand, Rejection> {
    let c = validate(request, limits)?;
    apply(fw, rec, &c)?;
    Ok(c)
}

/// One command the server handled (recorded in `run.mcap`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandEvent {
    /// The request as received.
    pub request: Irb6CommandV1,
    /// `run_seq` of the last record before it was read.
    pub received_run_seq: u64,
    /// `time_s` of that record, s.
    pub time_s: f64,
    /// The validated command, or why it was rejected.
    pub outcome: Result<RemoteCommand, Rejection>,
}

/// Capacity of [`CommandEvents`] (one cycle's commands).
pub const EVENTS_CAPACITY: usize = 8;

/// The commands handled in one cycle boundary (fixed capacity, no allocation).
#[derive(Debug, Clone, Copy, Default)]
pub struct CommandEvents {
    events: [Option<CommandEvent>; EVENTS_CAPACITY],
    len: usize,
}

impl CommandEvents {
    /// Adds `ev`; `false` (not stored) when full.
    pub fn push(&mut self, ev: CommandEvent) -> bool {
        if self.len < EVENTS_CAPACITY {
            self.events[self.len] = Some(ev);
            self.len += 1;
            true
        } else {
            false
        }
    }

    /// The stored events, in order.
    pub fn iter(&self) -> impl Iterator<Item = &CommandEvent> {
        self.events[..self.len].iter().flatten()
    }

    /// `true` if none.
    #[must_use]
    pub const fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// The name of the command service of the live service `live`: `<live>/cmd`.
#[must_use]
pub fn command_service_name(live: &str) -> String {
    format!("{live}/cmd")
}

/// The command service's port factory.
pub type CommandService = PortFactory<ipc::Service, Irb6CommandV1, (), Irb6CommandReplyV1, ()>;

fn ice_err(e: impl std::fmt::Display) -> SimError {
    SimError::Config {
        component: "iceoryx2",
        message: e.to_string(),
    }
}

fn builder<'a>(
    node: &'a Node<ipc::Service>,
    sn: &'a ServiceName,
) -> iceoryx2::service::builder::request_response::Builder<
    Irb6CommandV1,
    (),
    Irb6CommandReplyV1,
    (),
    ipc::Service,
> {
    node.service_builder(sn)
        .request_response::<Irb6CommandV1, Irb6CommandReplyV1>()
        .enable_safe_overflow_for_requests(true)
        .enable_safe_overflow_for_responses(true)
        .max_active_requests_per_client(MAX_ACTIVE_REQUESTS)
        .max_response_buffer_size(2)
        .max_clients(MAX_CLIENTS)
        .max_servers(1)
}

/// Opens or creates the command service `name` with the documented QoS (module docs);
/// `create = false` only opens (a client of a run that is not there fails at once).
///
/// # Errors
/// [`SimError::Config`] (component `iceoryx2`) for an invalid name, a missing service
/// (`create = false`) or one with other types / QoS.
pub fn open_command_service(
    node: &Node<ipc::Service>,
    name: &str,
    create: bool,
) -> Result<CommandService, SimError> {
    let sn: ServiceName = name
        .try_into()
        .map_err(|e| ice_err(format!("service name `{name}`: {e:?}")))?;
    let b = builder(node, &sn);
    if create {
        b.open_or_create()
            .map_err(|e| ice_err(format!("command service `{name}`: {e:?}")))
    } else {
        b.open().map_err(|e| {
            ice_err(format!(
                "command service `{name}`: {e:?} (is `sim run --live` running?)"
            ))
        })
    }
}

/// Writes `text` into a reply's message buffer (truncated at a character boundary).
fn set_message(reply: &mut Irb6CommandReplyV1, args: std::fmt::Arguments<'_>) {
    struct Buf<'a>(&'a mut [u8], usize);
    impl std::fmt::Write for Buf<'_> {
        fn write_str(&mut self, s: &str) -> std::fmt::Result {
            for ch in s.chars() {
                let mut b = [0; 4];
                let e = ch.encode_utf8(&mut b).as_bytes();
                // keep one NUL at the end
                if self.1 + e.len() >= self.0.len() {
                    return Err(std::fmt::Error);
                }
                self.0[self.1..self.1 + e.len()].copy_from_slice(e);
                self.1 += e.len();
            }
            Ok(())
        }
    }
    reply.message = [0; payload::MESSAGE_LEN];
    let _ = std::fmt::write(&mut Buf(&mut reply.message, 0), args);
}

/// What the command server did.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct CommandStats {
    /// The command service name.
    pub service: String,
    /// Commands accepted.
    pub accepted: u64,
    /// Commands rejected.
    pub rejected: u64,
    /// Replies that could not be sent (client gone).
    pub reply_failed: u64,
}

impl std::fmt::Display for CommandStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "commands on `{}`: {} accepted, {} rejected",
            self.service, self.accepted, self.rejected
        )?;
        if self.reply_failed > 0 {
            write!(f, " ({} replies undeliverable)", self.reply_failed)?;
        }
        Ok(())
    }
}

/// The command server of a live run (a [`CycleObserver`] polled between cycles).
#[derive(Debug)]
pub struct CommandServer {
    server: Server<ipc::Service, Irb6CommandV1, (), Irb6CommandReplyV1, ()>,
    _service: CommandService,
    _node: Node<ipc::Service>,
    limits: Option<CommandLimits>,
    run_seq: u64,
    index: u64,
    variant: u32,
    stats: CommandStats,
}

impl CommandServer {
    /// Creates (or opens) the command service `name` (see [`command_service_name`]) and its
    /// server.
    ///
    /// # Errors
    /// [`SimError::Config`] (component `iceoryx2`).
    pub fn new(name: &str) -> Result<Self, SimError> {
        let node = crate::live::node()?;
        let service = open_command_service(&node, name, true)?;
        let server = service
            .server_builder()
            .create()
            .map_err(|e| ice_err(format!("server on `{name}`: {e:?}")))?;
        Ok(Self {
            server,
            _service: service,
            _node: node,
            limits: None,
            run_seq: 0,
            index: 0,
            variant: 0,
            stats: CommandStats {
                service: name.to_owned(),
                ..CommandStats::default()
            },
        })
    }

    /// Counts so far.
    #[must_use]
    pub fn stats(&self) -> &CommandStats {
        &self.stats
    }
}

impl CycleObserver for CommandServer {
    fn begin_variant(&mut self, index: usize, _variant: &Variant) {
        self.variant = u32::try_from(index).unwrap_or(u32::MAX);
        self.index = 0;
    }

    fn cycle(&mut self, _rec: &StateRecord, _contact_normal_n: f64) {
        self.run_seq += 1;
        self.index += 1;
    }

    fn between_cycles(&mut self, fw: &mut Firmware, rec: &StateRecord, out: &mut CommandEvents) {
        let limits = *self
            .limits
            .get_or_insert_with(|| CommandLimits::from_firmware(fw.config()));
        for _ in 0..MAX_PER_CYCLE {
            let Ok(Some(active)) = self.server.receive() else {
                return;
            };
            let request = *active.payload();
            let outcome = handle(fw, rec, &limits, &request);
            let mut reply = Irb6CommandReplyV1 {
                seq: request.seq,
                received_run_seq: self.run_seq.saturating_sub(1),
                effective_run_seq: self.run_seq,
                effective_index: self.index,
                kind: request.kind,
                variant: self.variant,
                ..Irb6CommandReplyV1::default()
            };
            match &outcome {
                Ok(c) => {
                    self.stats.accepted += 1;
                    set_message(
                        &mut reply,
                        format_args!(
                            "accepted: {} (effective from run_seq {})",
                            Describe(c),
                            self.run_seq
                        ),
                    );
                }
                Err(r) => {
                    self.stats.rejected += 1;
                    reply.status = 1;
                    reply.reason = r.code();
                    (reply.value, reply.min, reply.max) = r.value_range();
                    set_message(&mut reply, format_args!("rejected: {r}"));
                }
            }
            let sent = active
                .loan_uninit()
                .map_err(|_| ())
                .and_then(|s| s.write_payload(reply).send().map_err(|_| ()));
            if sent.is_err() {
                self.stats.reply_failed += 1;
            }
            out.push(CommandEvent {
                request,
                received_run_seq: reply.received_run_seq,
                time_s: rec.time_s,
                outcome,
            });
        }
    }
}

/// A short text of a validated command.
pub struct Describe<'a>(pub &'a RemoteCommand);

impl std::fmt::Display for Describe<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self.0 {
            RemoteCommand::SetForce { pressing_n } => write!(f, "set-force {pressing_n} N"),
            RemoteCommand::SetForceAxes { reference_n: r } => {
                write!(f, "set-force-axes ({}, {}, {}) N", r[0], r[1], r[2])
            }
            RemoteCommand::SetImpedance { axis, params: p } => write!(
                f,
                "set-impedance {axis:?} M {} B {} K {}",
                p.mass_n_s2_per_mm(),
                p.damping_n_s_per_mm(),
                p.stiffness_n_per_mm()
            ),
            RemoteCommand::SetGains {
                axis,
                gains: g,
                zeta,
                omega_rad_s,
            } => write!(
                f,
                "set-gains {axis:?} a1 {} a2 {} b1 {} b2 {} c1 {} c2 {} wp {} wd {} zeta {zeta} omega {omega_rad_s}",
                g.a1, g.a2, g.b1, g.b2, g.c1, g.c2, g.wp, g.wd
            ),
            RemoteCommand::Stop(k) => write!(f, "stop {k:?}"),
        }
    }
}

/// A client of a live run's command service (`sim command`, tests).
#[derive(Debug)]
pub struct CommandClient {
    client: iceoryx2::port::client::Client<ipc::Service, Irb6CommandV1, (), Irb6CommandReplyV1, ()>,
    _service: CommandService,
    _node: Node<ipc::Service>,
}

impl CommandClient {
    /// Opens the command service `name` (it must exist: the run creates it).
    ///
    /// # Errors
    /// [`SimError::Config`] (component `iceoryx2`) if the service is not there.
    pub fn new(name: &str) -> Result<Self, SimError> {
        let node = crate::live::node()?;
        let service = open_command_service(&node, name, false)?;
        let client = service
            .client_builder()
            .create()
            .map_err(|e| ice_err(format!("client on `{name}`: {e:?}")))?;
        Ok(Self {
            client,
            _service: service,
            _node: node,
        })
    }

    /// Sends `cmd` and waits up to `timeout` for the reply.
    ///
    /// # Errors
    /// [`SimError::Config`] on a send error or when no reply came within `timeout`.
    pub fn send(
        &self,
        cmd: Irb6CommandV1,
        timeout: Duration,
    ) -> Result<Irb6CommandReplyV1, SimError> {
        let pending = self
            .client
            .send_copy(cmd)
            .map_err(|e| ice_err(format!("send: {e:?}")))?;
        let t0 = Instant::now();
        loop {
            if let Some(r) = pending
                .receive()
                .map_err(|e| ice_err(format!("receive: {e:?}")))?
            {
                return Ok(*r.payload());
            }
            if t0.elapsed() >= timeout {
                return Err(ice_err(format!(
                    "no reply within {:.1} s (the run may have ended, or its scenario has no firmware)",
                    timeout.as_secs_f64()
                )));
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}

/// Parses the words of `sim command SERVICE …` into a request with sequence `seq`:
/// `set-force F_N` | `set-force-axes FX_N FY_N FZ_N` | `set-impedance AXIS M B K` |
/// `set-gains AXIS a1 a2 b1 b2 c1 c2 wp wd zeta omega` | `stop [smooth|abrupt|motor-off]`
/// (AXIS = x, y, z). Numbers are Rust `f64` text (`nan`, `inf` accepted: the run rejects
/// them, which is how the rejection path is exercised).
///
/// # Errors
/// [`SimError::Config`] (component `command`) naming the word that is wrong.
pub fn parse_command(words: &[String], seq: u64) -> Result<Irb6CommandV1, SimError> {
    let bad = |message: String| SimError::Config {
        component: "command",
        message,
    };
    let (verb, rest) = words.split_first().ok_or_else(|| {
        bad(
            "missing command: set-force, set-force-axes, set-impedance, set-gains or stop"
                .to_owned(),
        )
    })?;
    let nums = |w: &[String], names: &[&str]| -> Result<Vec<f64>, SimError> {
        if w.len() != names.len() {
            return Err(bad(format!(
                "`{verb}` takes {} values ({}), got {}",
                names.len(),
                names.join(" "),
                w.len()
            )));
        }
        w.iter()
            .zip(names)
            .map(|(x, n)| {
                x.parse::<f64>()
                    .map_err(|e| bad(format!("`{verb}` {n} = `{x}`: {e}")))
            })
            .collect()
    };
    let axis = |w: Option<&String>| -> Result<u32, SimError> {
        match w.map(String::as_str) {
            Some("x") => Ok(0),
            Some("y") => Ok(1),
            Some("z") => Ok(2),
            other => Err(bad(format!(
                "`{verb}` axis must be x, y or z, got {other:?}"
            ))),
        }
    };
    let mut c = Irb6CommandV1 {
        seq,
        ..Irb6CommandV1::default()
    };
    let fill = |c: &mut Irb6CommandV1, v: &[f64]| c.values[..v.len()].copy_from_slice(v);
    match verb.as_str() {
        "set-force" => {
            c.kind = kind::SET_FORCE;
            fill(&mut c, &nums(rest, &["pressing_force_n"])?);
        }
        "set-force-axes" => {
            c.kind = kind::SET_FORCE_AXES;
            fill(&mut c, &nums(rest, &["fx_n", "fy_n", "fz_n"])?);
        }
        "set-impedance" => {
            c.kind = kind::SET_IMPEDANCE;
            c.arg = axis(rest.first())?;
            fill(&mut c, &nums(&rest[1..], &["m", "b", "k"])?);
        }
        "set-gains" => {
            c.kind = kind::SET_GAINS;
            c.arg = axis(rest.first())?;
            let names = [
                "a1", "a2", "b1", "b2", "c1", "c2", "wp", "wd", "zeta", "omega",
            ];
            fill(&mut c, &nums(&rest[1..], &names)?);
        }
        "stop" => {
            c.kind = kind::STOP;
            c.arg = match rest.first().map(String::as_str) {
                None | Some("smooth") => 0,
                Some("abrupt") => 1,
                Some("motor-off") => 2,
                Some(o) => {
                    return Err(bad(format!("stop kind `{o}`: smooth, abrupt or motor-off")));
                }
            };
        }
        o => {
            return Err(bad(format!(
                "unknown command `{o}`: set-force, set-force-axes, set-impedance, set-gains or stop"
            )));
        }
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::mem::{align_of, offset_of, size_of};

    fn cmd(kind: u32, arg: u32, v: &[f64]) -> Irb6CommandV1 {
        let mut c = Irb6CommandV1 {
            seq: 1,
            kind,
            arg,
            ..Irb6CommandV1::default()
        };
        c.values[..v.len()].copy_from_slice(v);
        c
    }

    #[test]
    fn layouts_are_documented() {
        assert_eq!(size_of::<Irb6CommandV1>(), 96);
        assert_eq!(align_of::<Irb6CommandV1>(), 8);
        assert_eq!(offset_of!(Irb6CommandV1, kind), 8);
        assert_eq!(offset_of!(Irb6CommandV1, arg), 12);
        assert_eq!(offset_of!(Irb6CommandV1, values), 16);
        assert_eq!(size_of::<Irb6CommandReplyV1>(), 248);
        assert_eq!(offset_of!(Irb6CommandReplyV1, value), 32);
        assert_eq!(offset_of!(Irb6CommandReplyV1, status), 56);
        assert_eq!(offset_of!(Irb6CommandReplyV1, variant), 68);
        assert_eq!(offset_of!(Irb6CommandReplyV1, message), 72);
    }

    #[test]
    fn validation_rejects_with_typed_reasons() {
        let l = CommandLimits::default();
        assert_eq!(
            validate(&cmd(kind::SET_FORCE, 0, &[30.0]), &l),
            Ok(RemoteCommand::SetForce { pressing_n: 30.0 })
        );
        let nan = validate(&cmd(kind::SET_FORCE, 0, &[f64::NAN]), &l).unwrap_err();
        assert_eq!(nan.code(), reason::NON_FINITE);
        let big = validate(&cmd(kind::SET_FORCE, 0, &[151.0]), &l).unwrap_err();
        assert_eq!(
            big,
            Rejection::OutOfRange {
                field: "pressing_force_n",
                value: 151.0,
                min: 0.0,
                max: 150.0
            }
        );
        let inf = validate(
            &cmd(kind::SET_FORCE_AXES, 0, &[0.0, f64::INFINITY, -40.0]),
            &l,
        )
        .unwrap_err();
        assert!(matches!(
            inf,
            Rejection::NonFinite {
                field: "fr_y_n",
                ..
            }
        ));
        // impedance: K = 0 out of range, axis 3 invalid
        let k0 = validate(&cmd(kind::SET_IMPEDANCE, 2, &[1.0, 6.32, 0.0]), &l).unwrap_err();
        assert!(matches!(
            k0,
            Rejection::OutOfRange {
                field: "stiffness_n_per_mm",
                ..
            }
        ));
        let ax = validate(&cmd(kind::SET_IMPEDANCE, 3, &[1.0, 6.32, 10.0]), &l).unwrap_err();
        assert_eq!(ax, Rejection::BadArg { kind: 3, arg: 3 });
        // gains: the thesis's §4 set passes; wp/wd = 5/0.1 = 50 ≥ 2·1·20 = 40 violates (3.31)
        let g = [0.11, 0.03, 3e-5, 5e-5, 1e-8, 1e-8, 5.0, 2.0, 1.0, 20.0];
        assert!(validate(&cmd(kind::SET_GAINS, 2, &g), &l).is_ok());
        let mut bad = g;
        bad[7] = 0.1;
        let ly = validate(&cmd(kind::SET_GAINS, 2, &bad), &l).unwrap_err();
        assert_eq!(
            ly,
            Rejection::Lyapunov {
                wp_over_wd: 50.0,
                two_zeta_omega: 40.0
            }
        );
        assert_eq!(ly.code(), reason::LYAPUNOV);
        assert!(ly.to_string().contains("(3.31)"), "{ly}");
        // just inside (3.31): wp/wd = 39.9 < 40
        bad[7] = 5.0 / 39.9;
        assert!(validate(&cmd(kind::SET_GAINS, 2, &bad), &l).is_ok());
        let neg = validate(&cmd(kind::SET_GAINS, 2, &[-1.0]), &l).unwrap_err();
        assert_eq!(neg.code(), reason::OUT_OF_RANGE);
        assert_eq!(
            validate(&cmd(kind::STOP, 1, &[]), &l),
            Ok(RemoteCommand::Stop(StopKind::Abrupt))
        );
        assert_eq!(
            validate(&cmd(kind::STOP, 9, &[]), &l).unwrap_err().code(),
            reason::BAD_ARG
        );
        assert_eq!(
            validate(&cmd(99, 0, &[]), &l),
            Err(Rejection::UnknownKind(99))
        );
    }

    #[test]
    fn cli_words_parse() {
        let w = |s: &str| s.split(' ').map(str::to_owned).collect::<Vec<_>>();
        let c = parse_command(&w("set-force 30"), 7).unwrap();
        assert_eq!((c.seq, c.kind, c.values[0]), (7, kind::SET_FORCE, 30.0));
        let c = parse_command(&w("set-force-axes 10 -5 -40"), 1).unwrap();
        assert_eq!(c.values[..3], [10.0, -5.0, -40.0]);
        let c = parse_command(&w("set-impedance y 1 5 3"), 1).unwrap();
        assert_eq!((c.kind, c.arg, c.values[2]), (kind::SET_IMPEDANCE, 1, 3.0));
        let c = parse_command(&w("set-gains z 1 2 3 4 5 6 7 8 9 10"), 1).unwrap();
        assert_eq!((c.arg, c.values[9]), (2, 10.0));
        assert!(parse_command(&w("set-force nan"), 1).unwrap().values[0].is_nan());
        assert_eq!(parse_command(&w("stop motor-off"), 1).unwrap().arg, 2);
        for bad in [
            "set-force",
            "set-force x",
            "set-impedance w 1 2 3",
            "stop hard",
            "jump 1",
        ] {
            assert!(parse_command(&w(bad), 1).is_err(), "{bad}");
        }
    }

    #[test]
    fn reply_message_is_truncated_utf8() {
        let mut r = Irb6CommandReplyV1::default();
        set_message(&mut r, format_args!("{}", "ζ".repeat(200)));
        let s = r.message_str();
        assert!(s.len() < payload::MESSAGE_LEN && s.chars().all(|c| c == 'ζ'));
        set_message(&mut r, format_args!("ok {}", 5));
        assert_eq!(r.message_str(), "ok 5");
    }
}
