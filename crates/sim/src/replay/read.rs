//! Reading a recording for the replay: the scenario it ran (`irb6_run` metadata), and per
//! variant the bus trace segments (`/irb6/v<i>/bus`) and the state messages
//! (`/irb6/v<i>/state`, kept as their protobuf bytes for the bit-for-bit comparison).

use std::path::Path;

use std::sync::OnceLock;

use hal_isreg::trace::{BusAccess, SegmentHeader, decode_segment};
use serde_json::Value;

use crate::error::SimError;
use crate::outputs::record::decode::Descriptors;
use crate::outputs::record::{STATE_SCHEMA_NAME, composite_of, state_descriptor};
use crate::scenario::MAX_RECORDING_BYTES;

/// One trace segment: its header and its accesses.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Segment {
    /// The header (kind, cycle index, bus time, count, overflow flag).
    pub header: SegmentHeader,
    /// The accesses, in order.
    pub accesses: Vec<BusAccess>,
}

/// What one variant recorded.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VariantRecording {
    /// The bus trace: start-up, set-up cycles, experiment cycles, in order.
    pub segments: Vec<Segment>,
    /// The state messages (protobuf bytes), one per experiment cycle, in order.
    pub states: Vec<Vec<u8>>,
}

/// A recording read for the replay.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Recording {
    /// The scenario's name (`irb6_run` metadata `scenario`).
    pub scenario: String,
    /// Per variant (index = the scenario's variant index).
    pub variants: Vec<VariantRecording>,
    /// Remote commands were handled during the run (`/irb6/v<i>/commands`): they are not in
    /// the bus trace, so such a run cannot be replayed.
    pub has_commands: bool,
}

fn bad(path: &Path, message: impl std::fmt::Display) -> SimError {
    SimError::Recording {
        path: path.to_path_buf(),
        message: message.to_string(),
    }
}

/// `/irb6/v<i>/<what>` → `(i, what)`.
fn topic(t: &str) -> Option<(usize, &str)> {
    let rest = t.strip_prefix("/irb6/v")?;
    let (i, what) = rest.split_once('/')?;
    Some((i.parse().ok()?, what))
}

/// Reads `path` (a `run.mcap` of `sim run --record-bus`).
///
/// # Errors
/// [`SimError::Io`] if it cannot be read; [`SimError::Recording`] naming the file for a damaged
/// MCAP file, a malformed trace segment (with its topic and sequence number) or a recording
/// without the `irb6_run` metadata.
pub fn read_recording(path: &Path) -> Result<Recording, SimError> {
    let buf = crate::scenario::read_bounded_file(path, "recording", MAX_RECORDING_BYTES)?;
    let mut rec = Recording::default();
    for r in mcap::read::LinearReader::new(&buf).map_err(|e| bad(path, e))? {
        if let mcap::records::Record::Metadata(m) = r.map_err(|e| bad(path, e))?
            && m.name == "irb6_run"
        {
            rec.scenario = m.metadata.get("scenario").cloned().unwrap_or_default();
        }
    }
    if rec.scenario.is_empty() {
        return Err(bad(path, "no `irb6_run` metadata with a scenario name"));
    }
    for m in mcap::MessageStream::new(&buf).map_err(|e| bad(path, e))? {
        let m = m.map_err(|e| bad(path, e))?;
        let Some((i, what)) = topic(&m.channel.topic) else {
            continue;
        };
        if rec.variants.len() <= i {
            rec.variants.resize_with(i + 1, VariantRecording::default);
        }
        let v = &mut rec.variants[i];
        match what {
            "bus" => {
                let (header, it) = decode_segment(&m.data).map_err(|e| {
                    bad(
                        path,
                        format!("{} message {}: {e}", m.channel.topic, m.sequence),
                    )
                })?;
                v.segments.push(Segment {
                    header,
                    accesses: it.collect(),
                });
            }
            "state" => v.states.push(m.data.into_owned()),
            "commands" => rec.has_commands = true,
            _ => {}
        }
    }
    Ok(rec)
}

/// The state messages' schema, parsed once.
fn state_types() -> &'static Descriptors {
    static TYPES: OnceLock<Descriptors> = OnceLock::new();
    TYPES.get_or_init(|| {
        Descriptors::new(&state_descriptor()).expect("the recorder's own descriptor set parses")
    })
}

/// A state message (`irb6.State`, protobuf) decoded by its schema; `None` if it does not decode.
#[must_use]
pub fn state_value(msg: &[u8]) -> Option<Value> {
    state_types().decode(STATE_SCHEMA_NAME, msg).ok()
}

/// Field `key` of a decoded state message as text (a number, `null` for a non-finite value,
/// or an array `[…]`). A protobuf `double` carries the exact bits and `serde_json` prints the
/// shortest text that reads back to them, so equal texts are equal values.
#[must_use]
pub fn raw_field(state: &Value, key: &str) -> Option<String> {
    state.get(key).map(Value::to_string)
}

/// The numbers of field `key` (a scalar, an array or a vector of named components) of a
/// state message (`null` = NaN; missing, or a message that does not decode = NaN).
#[must_use]
pub fn raw_numbers<const N: usize>(msg: &[u8], key: &str) -> [f64; N] {
    let mut out = [f64::NAN; N];
    let Some(v) = state_value(msg) else {
        return out;
    };
    match v.get(key) {
        Some(Value::Array(a)) => {
            for (o, x) in out.iter_mut().zip(a) {
                *o = x.as_f64().unwrap_or(f64::NAN);
            }
        }
        // an axis or force vector: its components in the record's order
        Some(Value::Object(m)) => {
            for (o, k) in out.iter_mut().zip(components(key)) {
                *o = m.get(*k).and_then(Value::as_f64).unwrap_or(f64::NAN);
            }
        }
        Some(x) => out[0] = x.as_f64().unwrap_or(f64::NAN),
        None => {}
    }
    out
}

/// The component names of record field `key` when the state message writes it as a vector
/// of named components (`x_mm` → `x`, `y`, `z`); empty for another field.
fn components(key: &str) -> &'static [&'static str] {
    let f = firmware::StateRecord::FIELDS.iter().find(|f| f.name == key);
    f.and_then(|f| composite_of(f.elem, f.scalar, f.len))
        .map_or(&[], |c| c.components)
}
