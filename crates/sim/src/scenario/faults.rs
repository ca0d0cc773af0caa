//! The `[[faults]]` tables of a scenario: every fault kind, its parameters and their ranges,
//! and its specified outcome ([`Injection::expected`]). Parsed with the scenario
//! ([`crate::scenario::Scenario::faults`]); run by the fault campaign (`sim faults`,
//! `sim::studies::faults`), which injects each kind where it happens on the real machine.
//!
//! ```toml
//! [[faults]]
//! time_s = 2.0                # experiment time, s (applied at the next cycle boundary)
//! kind = "sensor_spike"       # one of KINDS
//! channel = 2                 # JR3 channel 0…3 (Fx, Fy, Fz, Mz); motors are `motor = 1…5`
//! volts = -6.0
//! cycles = 1
//! ```
//!
//! Where each kind is injected on the machine and its specified detection → reaction are the
//! table of the campaign (`sim::studies::faults`, module docs).

use firmware::{FaultKind, Reaction};
use serde::Deserialize;
use toml::Spanned;

use crate::error::SimError;

/// One injected fault: what, and when (experiment time, s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaultSpec {
    /// Experiment time of the injection (from the experiment command), s; applied at the
    /// first cycle boundary at or after it.
    pub time_s: f64,
    /// What is injected.
    pub injection: Injection,
}

/// What a fault injects (see the module table). Motors are 1…5, JR3 channels 0…3
/// (Fx, Fy, Fz, Mz).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Injection {
    /// Non-finite JR3 output on `channel`.
    SensorNan {
        /// JR3 A/D channel 0…3 (Fx, Fy, Fz, Mz).
        channel: usize,
    },
    /// `volts` added to `channel` for `cycles` cycles.
    SensorSpike {
        /// JR3 A/D channel 0…3 (Fx, Fy, Fz, Mz).
        channel: usize,
        /// Voltage, V (a spike adds it; saturation holds it).
        volts: f64,
        /// Number of firmware cycles it lasts.
        cycles: u32,
    },
    /// `channel` held at `volts`.
    SensorSaturation {
        /// JR3 A/D channel 0…3 (Fx, Fy, Fz, Mz).
        channel: usize,
        /// Voltage, V (a spike adds it; saturation holds it).
        volts: f64,
    },
    /// All A/D inputs frozen at their current values.
    SensorStuck,
    /// The A/D busy bit never clears.
    AdcBusyStuck,
    /// A bias ramp of `volts_per_s` on `channel`.
    SensorBiasDrift {
        /// JR3 A/D channel 0…3 (Fx, Fy, Fz, Mz).
        channel: usize,
        /// Ramp rate of the bias, V/s.
        volts_per_s: f64,
    },
    /// Sine winding of `motor`'s resolver lost.
    ResolverSignalLoss {
        /// Motor 1…5.
        motor: usize,
    },
    /// Excitation of `motor`'s resolver lost.
    ResolverExcitationLoss {
        /// Motor 1…5.
        motor: usize,
    },
    /// Sine/cosine gain mismatch of `motor`'s resolver (relative, e.g. 0.5).
    ResolverAmplitudeMismatch {
        /// Motor 1…5.
        motor: usize,
        /// Relative gain difference of the two windings (gains 1 ± mismatch/2).
        mismatch: f64,
    },
    /// `edges` encoder edges lost on `motor`.
    EncoderLostEdges {
        /// Motor 1…5.
        motor: usize,
        /// Number of encoder edges (counts).
        edges: i32,
    },
    /// `edges` encoder edges duplicated on `motor`.
    EncoderDuplicatedEdges {
        /// Motor 1…5.
        motor: usize,
        /// Number of encoder edges (counts).
        edges: i32,
    },
    /// `motor`'s joint jams.
    JointBlocked {
        /// Motor 1…5.
        motor: usize,
    },
    /// A protocol error on `motor`'s LM628 (a data byte with no command).
    Lm628CommandError {
        /// Motor 1…5.
        motor: usize,
    },
    /// `motor`'s LM628 is reset mid-run.
    Lm628Reset {
        /// Motor 1…5.
        motor: usize,
    },
    /// `motor`'s LM628 stays busy.
    Lm628BusyStuck {
        /// Motor 1…5.
        motor: usize,
    },
    /// The bus slowed to `io_cycle_ns` per access for `cycles` cycles.
    CycleOverrun {
        /// Time of one bus access while slowed, ns.
        io_cycle_ns: u32,
        /// Number of firmware cycles it lasts.
        cycles: u32,
    },
    /// A NaN reference force through the command API.
    SetpointNan,
    /// A reference force of `force_n` (z) through the command API.
    SetpointOutOfRange {
        /// The z reference force given, N.
        force_n: f64,
    },
    /// The table ends under the tool.
    SurfaceEdge,
    /// The table's stiffness is multiplied by `factor`.
    StiffnessChange {
        /// Multiplier of the surface stiffness.
        factor: f64,
    },
    /// The MCAP sink reports "no space left on device" from now on.
    RecordingDiskFull,
    /// The MCAP sink reports an I/O error from now on.
    RecordingWriteError,
    /// The live subscriber (another process when available) is killed.
    SubscriberKilled,
}

/// The specified outcome of a fault (module table).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Expected {
    /// The firmware supervisor detects this kind and applies its [`FaultKind::reaction`].
    Fault(FaultKind),
    /// The command API rejects the command at once; the run continues unchanged.
    Rejected,
    /// Not a fault for the firmware: the run continues (the injection is logged).
    Continue,
    /// The recorder's writer fails; the robot continues; the run reports the error.
    RecordingError,
}

impl Expected {
    /// Short text for reports.
    #[must_use]
    pub fn text(self) -> String {
        match self {
            Self::Fault(k) => format!("{} → {}", k.name(), reaction_name(k.reaction())),
            Self::Rejected => "rejected → continue".to_owned(),
            Self::Continue => "continue".to_owned(),
            Self::RecordingError => "recording error → continue, run reports it".to_owned(),
        }
    }
}

/// Name of a reaction.
#[must_use]
pub const fn reaction_name(r: Reaction) -> &'static str {
    match r {
        Reaction::SmoothStop => "smooth stop",
        Reaction::AbruptStop => "abrupt stop",
        Reaction::MotorOff => "motor off",
    }
}

impl Injection {
    /// The kind's name as written in `[[faults]]`.
    #[must_use]
    pub const fn name(&self) -> &'static str {
        match self {
            Self::SensorNan { .. } => "sensor_nan",
            Self::SensorSpike { .. } => "sensor_spike",
            Self::SensorSaturation { .. } => "sensor_saturation",
            Self::SensorStuck => "sensor_stuck",
            Self::AdcBusyStuck => "adc_busy_stuck",
            Self::SensorBiasDrift { .. } => "sensor_bias_drift",
            Self::ResolverSignalLoss { .. } => "resolver_signal_loss",
            Self::ResolverExcitationLoss { .. } => "resolver_excitation_loss",
            Self::ResolverAmplitudeMismatch { .. } => "resolver_amplitude_mismatch",
            Self::EncoderLostEdges { .. } => "encoder_lost_edges",
            Self::EncoderDuplicatedEdges { .. } => "encoder_duplicated_edges",
            Self::JointBlocked { .. } => "joint_blocked",
            Self::Lm628CommandError { .. } => "lm628_command_error",
            Self::Lm628Reset { .. } => "lm628_reset",
            Self::Lm628BusyStuck { .. } => "lm628_busy_stuck",
            Self::CycleOverrun { .. } => "cycle_overrun",
            Self::SetpointNan => "setpoint_nan",
            Self::SetpointOutOfRange { .. } => "setpoint_out_of_range",
            Self::SurfaceEdge => "surface_edge",
            Self::StiffnessChange { .. } => "stiffness_change",
            Self::RecordingDiskFull => "recording_disk_full",
            Self::RecordingWriteError => "recording_write_error",
            Self::SubscriberKilled => "subscriber_killed",
        }
    }

    /// The specified outcome (module table).
    #[must_use]
    pub const fn expected(&self) -> Expected {
        match self {
            Self::SensorNan { .. } | Self::SensorSaturation { .. } => {
                Expected::Fault(FaultKind::SensorSaturated)
            }
            Self::SensorSpike { .. } => Expected::Fault(FaultKind::ForceLimit),
            Self::SensorStuck => Expected::Fault(FaultKind::SensorStuck),
            Self::AdcBusyStuck => Expected::Fault(FaultKind::SensorTimeout),
            Self::ResolverSignalLoss { .. }
            | Self::ResolverExcitationLoss { .. }
            | Self::ResolverAmplitudeMismatch { .. } => Expected::Fault(FaultKind::LossOfTrack),
            Self::EncoderLostEdges { .. } | Self::JointBlocked { .. } => {
                Expected::Fault(FaultKind::PositionError)
            }
            Self::Lm628CommandError { .. } => Expected::Fault(FaultKind::CommandError),
            Self::Lm628Reset { .. } => Expected::Fault(FaultKind::UnexpectedMotorOff),
            Self::Lm628BusyStuck { .. } => Expected::Fault(FaultKind::BusTimeout),
            Self::CycleOverrun { .. } => Expected::Fault(FaultKind::CycleOverrun),
            Self::SurfaceEdge => Expected::Fault(FaultKind::ContactLost),
            Self::SetpointNan | Self::SetpointOutOfRange { .. } => Expected::Rejected,
            Self::SensorBiasDrift { .. }
            | Self::EncoderDuplicatedEdges { .. }
            | Self::StiffnessChange { .. }
            | Self::SubscriberKilled => Expected::Continue,
            Self::RecordingDiskFull | Self::RecordingWriteError => Expected::RecordingError,
        }
    }

    /// A recording fault (the MCAP sink fails): the runner swaps the recorder's sink.
    #[must_use]
    pub const fn is_recording(&self) -> bool {
        matches!(self, Self::RecordingDiskFull | Self::RecordingWriteError)
    }
}

/// One `[[faults]]` table as written (validated by [`parse_faults`]).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawFault {
    time_s: Spanned<f64>,
    kind: Spanned<String>,
    #[serde(default)]
    channel: Option<Spanned<i64>>,
    #[serde(default)]
    motor: Option<Spanned<i64>>,
    #[serde(default)]
    volts: Option<Spanned<f64>>,
    #[serde(default)]
    volts_per_s: Option<Spanned<f64>>,
    #[serde(default)]
    cycles: Option<Spanned<i64>>,
    #[serde(default)]
    mismatch: Option<Spanned<f64>>,
    #[serde(default)]
    edges: Option<Spanned<i64>>,
    #[serde(default)]
    io_cycle_ns: Option<Spanned<i64>>,
    #[serde(default)]
    force_n: Option<Spanned<f64>>,
    #[serde(default)]
    factor: Option<Spanned<f64>>,
}

/// Every kind name with the parameters it takes.
pub const KINDS: &[(&str, &[&str])] = &[
    ("sensor_nan", &["channel"]),
    ("sensor_spike", &["channel", "volts", "cycles"]),
    ("sensor_saturation", &["channel", "volts"]),
    ("sensor_stuck", &[]),
    ("adc_busy_stuck", &[]),
    ("sensor_bias_drift", &["channel", "volts_per_s"]),
    ("resolver_signal_loss", &["motor"]),
    ("resolver_excitation_loss", &["motor"]),
    ("resolver_amplitude_mismatch", &["motor", "mismatch"]),
    ("encoder_lost_edges", &["motor", "edges"]),
    ("encoder_duplicated_edges", &["motor", "edges"]),
    ("joint_blocked", &["motor"]),
    ("lm628_command_error", &["motor"]),
    ("lm628_reset", &["motor"]),
    ("lm628_busy_stuck", &["motor"]),
    ("cycle_overrun", &["io_cycle_ns", "cycles"]),
    ("setpoint_nan", &[]),
    ("setpoint_out_of_range", &["force_n"]),
    ("surface_edge", &[]),
    ("stiffness_change", &["factor"]),
    ("recording_disk_full", &[]),
    ("recording_write_error", &[]),
    ("subscriber_killed", &[]),
];

fn line_of(text: &str, span: &std::ops::Range<usize>) -> usize {
    let end = span.start.min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// Where a `[[faults]]` table is (for error locations): the file, its text, the table index.
struct Loc<'a> {
    file: &'a str,
    text: &'a str,
    index: usize,
}

impl Loc<'_> {
    /// A located [`SimError::Invalid`] for `faults[i].<field>`.
    fn bad(
        &self,
        span: &std::ops::Range<usize>,
        field: &str,
        value: String,
        unit: &'static str,
        reason: &'static str,
    ) -> SimError {
        SimError::Invalid {
            file: self.file.to_owned(),
            line: line_of(self.text, span),
            field: format!("faults[{}].{field}", self.index),
            value,
            unit,
            reason,
        }
    }
}

/// The parameters of one table, each checked against its range (or its default if absent).
struct Params<'a> {
    raw: &'a RawFault,
    loc: Loc<'a>,
}

impl Params<'_> {
    fn int(
        &self,
        v: &Option<Spanned<i64>>,
        field: &str,
        default: i64,
        range: std::ops::RangeInclusive<i64>,
        unit: &'static str,
        reason: &'static str,
    ) -> Result<i64, SimError> {
        match v {
            None => Ok(default),
            Some(s) if range.contains(s.get_ref()) => Ok(*s.get_ref()),
            Some(s) => Err(self
                .loc
                .bad(&s.span(), field, s.get_ref().to_string(), unit, reason)),
        }
    }

    fn real(
        &self,
        v: &Option<Spanned<f64>>,
        field: &str,
        default: f64,
        ok: fn(f64) -> bool,
        unit: &'static str,
        reason: &'static str,
    ) -> Result<f64, SimError> {
        match v {
            None => Ok(default),
            Some(s) if s.get_ref().is_finite() && ok(*s.get_ref()) => Ok(*s.get_ref()),
            Some(s) => Err(self
                .loc
                .bad(&s.span(), field, s.get_ref().to_string(), unit, reason)),
        }
    }

    fn channel(&self) -> Result<usize, SimError> {
        self.int(
            &self.raw.channel,
            "channel",
            2,
            0..=3,
            "A/D channel",
            "must be 0…3 (Fx, Fy, Fz, Mz)",
        )
        .map(|c| c as usize)
    }

    fn motor(&self) -> Result<usize, SimError> {
        self.int(&self.raw.motor, "motor", 1, 1..=5, "motor", "must be 1…5")
            .map(|m| m as usize)
    }

    fn cycles(&self) -> Result<u32, SimError> {
        self.int(
            &self.raw.cycles,
            "cycles",
            1,
            1..=100_000,
            "cycles",
            "must be 1…100000",
        )
        .map(|c| c as u32)
    }

    /// `volts` (sensor spike, saturation) with its default.
    fn volts(&self, default: f64) -> Result<f64, SimError> {
        self.real(
            &self.raw.volts,
            "volts",
            default,
            |v| v.abs() <= 20.0,
            "V",
            "must be within ±20 V",
        )
    }

    /// Rejects a parameter the kind does not take (`allowed`: [`KINDS`]).
    fn only(&self, allowed: &[&str]) -> Result<(), SimError> {
        let r = self.raw;
        let given: [(&str, Option<std::ops::Range<usize>>); 10] = [
            ("channel", r.channel.as_ref().map(Spanned::span)),
            ("motor", r.motor.as_ref().map(Spanned::span)),
            ("volts", r.volts.as_ref().map(Spanned::span)),
            ("volts_per_s", r.volts_per_s.as_ref().map(Spanned::span)),
            ("cycles", r.cycles.as_ref().map(Spanned::span)),
            ("mismatch", r.mismatch.as_ref().map(Spanned::span)),
            ("edges", r.edges.as_ref().map(Spanned::span)),
            ("io_cycle_ns", r.io_cycle_ns.as_ref().map(Spanned::span)),
            ("force_n", r.force_n.as_ref().map(Spanned::span)),
            ("factor", r.factor.as_ref().map(Spanned::span)),
        ];
        for (name, span) in &given {
            if let Some(s) = span
                && !allowed.contains(name)
            {
                return Err(self.loc.bad(
                    s,
                    name,
                    "(given)".to_owned(),
                    "-",
                    "this fault kind does not take this parameter",
                ));
            }
        }
        Ok(())
    }

    /// The injection of a JR3 / A/D kind (`sensor_*`, `adc_*`), `None` for other kinds.
    fn sensor(&self, kind: &str) -> Result<Option<Injection>, SimError> {
        let r = self.raw;
        Ok(Some(match kind {
            "sensor_nan" => Injection::SensorNan {
                channel: self.channel()?,
            },
            "sensor_spike" => Injection::SensorSpike {
                channel: self.channel()?,
                volts: self.volts(-6.0)?,
                cycles: self.cycles()?,
            },
            "sensor_saturation" => Injection::SensorSaturation {
                channel: self.channel()?,
                volts: self.volts(10.0)?,
            },
            "sensor_stuck" => Injection::SensorStuck,
            "adc_busy_stuck" => Injection::AdcBusyStuck,
            "sensor_bias_drift" => Injection::SensorBiasDrift {
                channel: self.channel()?,
                volts_per_s: self.real(
                    &r.volts_per_s,
                    "volts_per_s",
                    0.05,
                    |v| v.abs() <= 10.0,
                    "V/s",
                    "must be within ±10 V/s",
                )?,
            },
            _ => return Ok(None),
        }))
    }

    /// The injection of a motor kind (resolver, encoder, joint, LM628), `None` for others.
    fn motor_kind(&self, kind: &str) -> Result<Option<Injection>, SimError> {
        let r = self.raw;
        Ok(Some(match kind {
            "resolver_signal_loss" => Injection::ResolverSignalLoss {
                motor: self.motor()?,
            },
            "resolver_excitation_loss" => Injection::ResolverExcitationLoss {
                motor: self.motor()?,
            },
            "resolver_amplitude_mismatch" => Injection::ResolverAmplitudeMismatch {
                motor: self.motor()?,
                mismatch: self.real(
                    &r.mismatch,
                    "mismatch",
                    0.5,
                    |v| v > 0.0 && v < 2.0,
                    "1",
                    "must be in (0, 2) (relative gain difference)",
                )?,
            },
            "encoder_lost_edges" | "encoder_duplicated_edges" => {
                let lost = kind == "encoder_lost_edges";
                let default = if lost { 3000 } else { 40 };
                let edges = self.int(
                    &r.edges,
                    "edges",
                    default,
                    1..=1_000_000,
                    "edges",
                    "must be 1…1000000",
                )? as i32;
                if lost {
                    Injection::EncoderLostEdges {
                        motor: self.motor()?,
                        edges,
                    }
                } else {
                    Injection::EncoderDuplicatedEdges {
                        motor: self.motor()?,
                        edges,
                    }
                }
            }
            "joint_blocked" => Injection::JointBlocked {
                motor: self.motor()?,
            },
            "lm628_command_error" => Injection::Lm628CommandError {
                motor: self.motor()?,
            },
            "lm628_reset" => Injection::Lm628Reset {
                motor: self.motor()?,
            },
            "lm628_busy_stuck" => Injection::Lm628BusyStuck {
                motor: self.motor()?,
            },
            _ => return Ok(None),
        }))
    }

    /// The injection of every other kind (bus, command service, surface, recording, live).
    fn system(&self, kind: &str) -> Result<Injection, SimError> {
        let r = self.raw;
        Ok(match kind {
            "cycle_overrun" => Injection::CycleOverrun {
                io_cycle_ns: self.int(
                    &r.io_cycle_ns,
                    "io_cycle_ns",
                    250_000,
                    1..=1_000_000,
                    "ns",
                    "must be 1…1000000 ns per bus access",
                )? as u32,
                cycles: self.cycles()?,
            },
            "setpoint_nan" => Injection::SetpointNan,
            "setpoint_out_of_range" => Injection::SetpointOutOfRange {
                // any finite value: the firmware decides (that is what is tested)
                force_n: self.real(
                    &r.force_n,
                    "force_n",
                    -1000.0,
                    |_| true,
                    "N",
                    "must be finite",
                )?,
            },
            "surface_edge" => Injection::SurfaceEdge,
            "stiffness_change" => Injection::StiffnessChange {
                factor: self.real(
                    &r.factor,
                    "factor",
                    0.1,
                    |v| v > 0.0 && v <= 100.0,
                    "1",
                    "must be in (0, 100]",
                )?,
            },
            "recording_disk_full" => Injection::RecordingDiskFull,
            "recording_write_error" => Injection::RecordingWriteError,
            _ => Injection::SubscriberKilled,
        })
    }
}

/// Validates one `[[faults]]` table.
fn parse_fault(loc: Loc<'_>, r: &RawFault, duration_s: f64) -> Result<FaultSpec, SimError> {
    let t = *r.time_s.get_ref();
    if !(t.is_finite() && t >= 0.0 && t < duration_s) {
        return Err(loc.bad(
            &r.time_s.span(),
            "time_s",
            format!("{t}"),
            "s",
            "must be finite and inside the run [0, duration_s)",
        ));
    }
    let kind = r.kind.get_ref().as_str();
    let Some((_, allowed)) = KINDS.iter().find(|(k, _)| *k == kind) else {
        return Err(loc.bad(
            &r.kind.span(),
            "kind",
            format!("\"{kind}\""),
            "name",
            "unknown fault kind; the known kinds are the first column of `sim faults`'s table (KINDS in crates/sim/src/scenario/faults.rs)",
        ));
    };
    let p = Params { raw: r, loc };
    p.only(allowed)?;
    let injection = match p.sensor(kind)? {
        Some(i) => i,
        None => match p.motor_kind(kind)? {
            Some(i) => i,
            None => p.system(kind)?,
        },
    };
    Ok(FaultSpec {
        time_s: t,
        injection,
    })
}

/// Validates the `[[faults]]` tables of a scenario (`file`/`text` for error locations).
///
/// # Errors
/// [`SimError::Invalid`] naming file, line, `faults[i].<field>`, the value, its unit and why:
/// an unknown kind, a parameter the kind does not take, a value out of range, a time outside
/// `[0, duration_s)`.
pub(crate) fn parse_faults(
    file: &str,
    text: &str,
    raw: &[RawFault],
    duration_s: f64,
) -> Result<Vec<FaultSpec>, SimError> {
    let mut out = Vec::with_capacity(raw.len());
    for (index, r) in raw.iter().enumerate() {
        let loc = Loc { file, text, index };
        out.push(parse_fault(loc, r, duration_s)?);
    }
    Ok(out)
}

/// Every kind of [`KINDS`] once, at experiment time `time_s`, with its default parameters
/// (motor 1, the Fz channel): the campaign of `sim faults`.
#[must_use]
pub fn every_kind_at(time_s: f64) -> Vec<FaultSpec> {
    let raw: Vec<RawFault> = KINDS
        .iter()
        .map(|(k, _)| RawFault {
            time_s: Spanned::new(0..0, time_s),
            kind: Spanned::new(0..0, (*k).to_owned()),
            channel: None,
            motor: None,
            volts: None,
            volts_per_s: None,
            cycles: None,
            mismatch: None,
            edges: None,
            io_cycle_ns: None,
            force_n: None,
            factor: None,
        })
        .collect();
    parse_faults("campaign", "", &raw, f64::INFINITY).unwrap_or_default()
}
