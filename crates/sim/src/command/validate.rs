//! Validation of a raw command against [`CommandLimits`] and the Lyapunov condition (3.31),
//! and its application to the firmware between cycles: the same code for every command
//! source (the iceoryx2 command service, fault injection).

use firmware::{Axis, CommandError, Firmware, FirmwareConfig, StateRecord, StopKind};
use mrac::{ConfigError, ImpedanceParams, MracConfig, MracGains};

use super::protocol::{Irb6CommandV1, kind, reason};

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
    /// The command does not fit the running mode (reason code [`reason::FIRMWARE`]).
    NotInMode {
        /// The command.
        command: &'static str,
        /// The running mode.
        mode: &'static str,
        /// What fits instead.
        hint: &'static str,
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
            Self::Firmware(_) | Self::NotInMode { .. } => reason::FIRMWARE,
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
            Self::NotInMode {
                command,
                mode,
                hint,
            } => write!(
                f,
                "`{command}` does not fit the running mode {mode}: {hint}"
            ),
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
            if fw.mode() == firmware::Mode::ForceZ1Dof {
                return Err(one_dof("set-force-axes", "use `set-force F_N` (along -z)"));
            }
            fw.set_force_reference_n(reference_n).map_err(fwe)
        }
        RemoteCommand::SetImpedance { axis, params } => {
            if fw.mode() == firmware::Mode::ForceZ1Dof && axis != Axis::Z {
                return Err(one_dof(
                    "set-impedance x|y",
                    "only axis z is force-controlled",
                ));
            }
            fw.set_impedance(axis, params).map_err(fwe)
        }
        RemoteCommand::SetGains {
            axis,
            gains,
            zeta,
            omega_rad_s,
        } => {
            if fw.mode() == firmware::Mode::ForceZ1Dof && axis != Axis::Z {
                return Err(one_dof("set-gains x|y", "only axis z is force-controlled"));
            }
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

/// A command that does not fit the §5.1 1-DOF mode (joint 3 along z only).
const fn one_dof(command: &'static str, hint: &'static str) -> Rejection {
    Rejection::NotInMode {
        command,
        mode: "ForceZ1Dof (1-DOF along z)",
        hint,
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
