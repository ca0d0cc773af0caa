//! Reading a recording for the replay: the scenario it ran (`irb6_run` metadata), and per
//! variant the bus trace segments (`/irb6/v<i>/bus`) and the state messages
//! (`/irb6/v<i>/state`, kept as their JSON bytes for the bit-for-bit comparison).

use std::path::Path;

use hal_isreg::trace::{BusAccess, SegmentHeader, decode_segment};

use crate::error::SimError;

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
    /// The state messages (JSON bytes), one per experiment cycle, in order.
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
    SimError::Output {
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
/// [`SimError::Io`] if it cannot be read; [`SimError::Output`] naming the file for a damaged
/// MCAP file, a malformed trace segment (with its topic and sequence number) or a recording
/// without the `irb6_run` metadata.
pub fn read_recording(path: &Path) -> Result<Recording, SimError> {
    let buf = std::fs::read(path).map_err(|source| SimError::Io {
        path: path.to_path_buf(),
        source,
    })?;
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

/// The text of field `key`'s value in a state message as the recorder wrote it (a number,
/// `null` or an array `[…]`): compared and parsed from the text, the values are exact (a JSON
/// parser's `f64` may be off by one unit in the last place).
#[must_use]
pub fn raw_field<'a>(msg: &'a [u8], key: &str) -> Option<&'a str> {
    let pat = format!("\"{key}\":");
    let at = msg.windows(pat.len()).position(|w| w == pat.as_bytes())?;
    let rest = &msg[at + pat.len()..];
    let end = if rest.first() == Some(&b'[') {
        rest.iter().position(|&c| c == b']')? + 1
    } else {
        rest.iter()
            .position(|&c| c == b',' || c == b'}')
            .unwrap_or(rest.len())
    };
    std::str::from_utf8(&rest[..end]).ok()
}

/// The numbers of field `key` (a scalar or an array) of a state message, parsed exactly
/// (`null` = NaN; missing = NaN).
#[must_use]
pub fn raw_numbers<const N: usize>(msg: &[u8], key: &str) -> [f64; N] {
    let mut out = [f64::NAN; N];
    if let Some(t) = raw_field(msg, key) {
        let t = t.trim_start_matches('[').trim_end_matches(']');
        for (o, x) in out.iter_mut().zip(t.split(',')) {
            *o = x.trim().parse().unwrap_or(f64::NAN);
        }
    }
    out
}
