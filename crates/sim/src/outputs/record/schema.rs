//! The JSON of the recorded messages and their schemas: the state of a cycle (every
//! [`StateRecord`] field by name, in order, with its unit), a handled command, the
//! `foxglove.Log` schema, and the text of a firmware mode.

use firmware::{Elem, FieldInfo, FieldValue, FieldVisitor, Mode, StateRecord, flags};
use serde_json::{Value, json};

/// Name of the state schema.
pub const STATE_SCHEMA_NAME: &str = "irb6.State";

/// Foxglove's `foxglove.Log` JSON schema (as published in foxglove/schemas).
pub const LOG_SCHEMA: &str = r#"{
  "title": "foxglove.Log",
  "description": "A log message",
  "type": "object",
  "properties": {
    "timestamp": {
      "type": "object",
      "title": "time",
      "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}
      },
      "description": "Timestamp of log message"
    },
    "level": {
      "title": "foxglove.LogLevel",
      "description": "Log level",
      "oneOf": [
        {"title": "UNKNOWN", "const": 0},
        {"title": "DEBUG", "const": 1},
        {"title": "INFO", "const": 2},
        {"title": "WARNING", "const": 3},
        {"title": "ERROR", "const": 4},
        {"title": "FATAL", "const": 5}
      ]
    },
    "message": {"type": "string", "description": "Log message"},
    "name": {"type": "string", "description": "Process or node name"},
    "file": {"type": "string", "description": "Filename"},
    "line": {"type": "integer", "minimum": 0, "description": "Line number in the file"}
  }
}"#;

/// The name of a `firmware::Mode` code (`unknown` for another code).
pub(super) fn mode_name(code: u32) -> &'static str {
    const MODES: [(Mode, &str); 10] = [
        (Mode::Off, "Off"),
        (Mode::Idle, "Idle"),
        (Mode::JointPtp, "JointPtp"),
        (Mode::CartesianPtp, "CartesianPtp"),
        (Mode::CartesianPath, "CartesianPath"),
        (Mode::ForceZ1Dof, "ForceZ1Dof"),
        (Mode::Force3Axis, "Force3Axis"),
        (Mode::PidForce, "PidForce"),
        (Mode::Stopped, "Stopped"),
        (Mode::Fault, "Fault"),
    ];
    MODES
        .iter()
        .find(|(m, _)| m.code() == code)
        .map_or("unknown", |(_, n)| n)
}

/// Name of the command schema.
pub const COMMAND_SCHEMA_NAME: &str = "irb6.Command";

/// The JSON message of one handled command (see [`command_schema`]).
#[must_use]
pub fn command_json(ev: &crate::command::CommandEvent) -> Value {
    let r = &ev.request;
    let num = |x: f64| if x.is_finite() { json!(x) } else { Value::Null };
    let (accepted, reason, reason_code, describe) = match &ev.outcome {
        Ok(c) => (
            true,
            String::new(),
            0,
            crate::command::Describe(c).to_string(),
        ),
        Err(e) => (false, e.to_string(), e.code(), String::new()),
    };
    json!({
        "seq": r.seq,
        "kind": r.kind,
        "arg": r.arg,
        "values": r.values.iter().map(|&x| num(x)).collect::<Vec<_>>(),
        "received_run_seq": ev.received_run_seq,
        "effective_run_seq": ev.received_run_seq + 1,
        "time_s": num(ev.time_s),
        "accepted": accepted,
        "reason_code": reason_code,
        "reason": reason,
        "command": describe,
    })
}

/// The JSON schema of the `/irb6/v<i>/commands` messages.
#[must_use]
pub fn command_schema() -> String {
    let int = json!({"type": "integer", "minimum": 0});
    let s = json!({
        "title": COMMAND_SCHEMA_NAME,
        "description": "A remote command handled between two firmware cycles (sim::remote)",
        "type": "object",
        "properties": {
            "seq": {"type": "integer", "minimum": 0, "description": "sender's sequence number"},
            "kind": {"type": "integer", "minimum": 0, "description": "sim::remote::kind code"},
            "arg": int,
            "values": {"type": "array", "items": {"type": ["number", "null"]},
                       "minItems": 10, "maxItems": 10,
                       "description": "raw parameters (null = non-finite)"},
            "received_run_seq": {"type": "integer", "minimum": 0,
                                 "description": "run_seq of the last cycle before the command was read"},
            "effective_run_seq": {"type": "integer", "minimum": 0,
                                  "description": "run_seq of the first cycle that shows it (accepted)"},
            "time_s": {"type": ["number", "null"], "description": "time of the received_run_seq cycle, s"},
            "accepted": {"type": "boolean"},
            "reason_code": {"type": "integer", "minimum": 0, "description": "sim::remote::reason code"},
            "reason": {"type": "string", "description": "why it was rejected (empty if accepted)"},
            "command": {"type": "string", "description": "the validated command (empty if rejected)"},
        },
        "required": ["seq", "kind", "arg", "values", "received_run_seq", "effective_run_seq",
                     "time_s", "accepted", "reason_code", "reason", "command"],
        "additionalProperties": false,
    });
    serde_json::to_string_pretty(&s).unwrap_or_default()
}

/// A field the recorder adds after the record's: a count/flag or a float.
#[derive(Clone, Copy)]
enum Extra {
    /// An integer (written as is).
    U(u64),
    /// A float (`null` if non-finite).
    F(f64),
}

/// The fields after [`StateRecord::FIELDS`] in a state message: flags decoded from the record,
/// then the recorder's own (`variant`, `run_seq`, `contact_normal_n`), with a description.
fn extra_fields(
    r: &StateRecord,
    variant: usize,
    run_seq: u64,
    contact_n: f64,
) -> [(&'static str, Extra, &'static str); 6] {
    use Extra::{F, U};
    [
        (
            "contact_z",
            U(u64::from(r.flags & flags::CONTACT_Z != 0)),
            "CONTACT_Z flag (0/1)",
        ),
        (
            "in_fault",
            U(u64::from(r.mode == Mode::Fault.code())),
            "mode is Fault (0/1)",
        ),
        (
            "motors_off",
            U(u64::from(r.flags & flags::MOTORS_OFF != 0)),
            "MOTORS_OFF flag (0/1)",
        ),
        (
            "variant",
            U(variant as u64),
            "variant index in the scenario",
        ),
        ("run_seq", U(run_seq), "cycle index over the whole run"),
        (
            "contact_normal_n",
            F(contact_n),
            "plant's true contact normal force, N",
        ),
    ]
}

fn push_f64(buf: &mut Vec<u8>, x: f64) {
    // serde_json writes the shortest text that reads back to the same f64 (ryu: "1e-7",
    // "0.5", "3.0") and `null` for a non-finite value (JSON has no NaN; the schema allows
    // null for floats)
    let _ = serde_json::to_writer(&mut *buf, &x);
}

fn push_u64(buf: &mut Vec<u8>, x: u64) {
    use std::io::Write as _;
    let _ = write!(buf, "{x}");
}

/// Writes `"name":` (with a leading comma after the first field).
fn push_key(buf: &mut Vec<u8>, name: &str) {
    if buf.len() > 1 {
        buf.push(b',');
    }
    buf.push(b'"');
    buf.extend_from_slice(name.as_bytes());
    buf.extend_from_slice(b"\":");
}

/// Writes `[a,b,…]` or, for a scalar field, the one value.
fn push_values<T: Copy>(buf: &mut Vec<u8>, scalar: bool, xs: &[T], push: fn(&mut Vec<u8>, T)) {
    if scalar {
        xs.iter().for_each(|&x| push(buf, x));
        return;
    }
    buf.push(b'[');
    for (k, &x) in xs.iter().enumerate() {
        if k > 0 {
            buf.push(b',');
        }
        push(buf, x);
    }
    buf.push(b']');
}

/// Writes each record field as it is visited (the field table is the one source).
struct JsonFields<'a>(&'a mut Vec<u8>);

impl FieldVisitor for JsonFields<'_> {
    fn field(&mut self, info: &FieldInfo, value: FieldValue<'_>) {
        push_key(self.0, info.name);
        match value {
            FieldValue::F64(v) => push_values(self.0, info.scalar, v, push_f64),
            FieldValue::U64(v) => push_values(self.0, info.scalar, v, push_u64),
            FieldValue::U32(v) => push_values(self.0, info.scalar, v, |b, x| {
                push_u64(b, u64::from(x));
            }),
        }
    }
}

/// Writes the JSON message of one cycle (see [`state_schema`]) into `buf` (cleared first):
/// every [`StateRecord`] field in order, then the [`extra_fields`]; no allocation once `buf`
/// has grown to a message's size.
pub fn write_state_json(
    buf: &mut Vec<u8>,
    rec: &StateRecord,
    variant: usize,
    run_seq: u64,
    contact_n: f64,
) {
    buf.clear();
    buf.push(b'{');
    rec.visit(&mut JsonFields(buf));
    for (name, value, _) in extra_fields(rec, variant, run_seq, contact_n) {
        push_key(buf, name);
        match value {
            Extra::U(x) => push_u64(buf, x),
            Extra::F(x) => push_f64(buf, x),
        }
    }
    buf.push(b'}');
}

/// The JSON message of one cycle as a [`Value`] (parsed back from [`write_state_json`]).
#[must_use]
pub fn state_json(rec: &StateRecord, variant: usize, run_seq: u64, contact_n: f64) -> Value {
    let mut buf = Vec::new();
    write_state_json(&mut buf, rec, variant, run_seq, contact_n);
    serde_json::from_slice(&buf).unwrap_or(Value::Null)
}

/// The JSON schema (draft 2020-12 keywords, Foxglove `jsonschema` encoding) of the state
/// messages: every field required, float fields `number` or `null` (= a non-finite value),
/// integer fields `integer` ≥ 0, arrays of fixed length.
#[must_use]
pub fn state_schema() -> String {
    let mut props = serde_json::Map::new();
    let mut required = Vec::new();
    for f in StateRecord::FIELDS {
        props.insert(
            f.name.to_owned(),
            field_schema(f.elem, f.scalar, f.len, f.description),
        );
        required.push(Value::from(f.name));
    }
    for (name, value, desc) in extra_fields(&StateRecord::default(), 0, 0, 0.0) {
        let elem = match value {
            Extra::U(_) => Elem::U64,
            Extra::F(_) => Elem::F64,
        };
        props.insert(name.to_owned(), field_schema(elem, true, 1, desc));
        required.push(Value::from(name));
    }
    let s = json!({
        "title": STATE_SCHEMA_NAME,
        "description": "One controller cycle of the IRb 6 twin (firmware::StateRecord + recorder fields)",
        "type": "object",
        "properties": props,
        "required": required,
        "additionalProperties": false,
    });
    serde_json::to_string_pretty(&s).unwrap_or_default()
}

/// The schema of one field: a float (`number` or `null`) or an integer ≥ 0, or a fixed-length
/// array of them.
fn field_schema(elem: Elem, scalar: bool, len: usize, desc: &str) -> Value {
    let item = match elem {
        Elem::F64 => json!({"type": ["number", "null"]}),
        Elem::U64 | Elem::U32 => json!({"type": "integer", "minimum": 0}),
    };
    if scalar {
        let mut v = item;
        v["description"] = Value::from(desc);
        return v;
    }
    json!({"type": "array", "items": item, "minItems": len, "maxItems": len, "description": desc})
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn state_json_has_every_schema_field_and_nan_is_null() {
        let mut r = StateRecord {
            time_s: 1.5,
            ..StateRecord::default()
        };
        r.f_mm[2] = f64::NAN;
        let v = state_json(&r, 1, 7, 2.0);
        let schema: Value = serde_json::from_str(&state_schema()).unwrap();
        let req = schema["required"].as_array().unwrap();
        let obj = v.as_object().unwrap();
        assert_eq!(req.len(), obj.len());
        for k in req {
            assert!(obj.contains_key(k.as_str().unwrap()), "{k}");
        }
        assert_eq!(v["f_mm"][2], Value::Null);
        let mut r2 = r;
        r2.f_mm[2] = 1e-7;
        r2.e_n[1] = -123.456_789_012_345_67;
        r2.kd_mm_s_per_n[0] = 3.0;
        r2.velocity_word[3] = u32::MAX;
        let v2 = state_json(&r2, 0, u64::MAX, 0.1);
        assert_eq!(v2["f_mm"][2].as_f64(), Some(1e-7));
        // exact text (Rust's shortest round-trip form; serde_json's parser may be 1 ulp off)
        let mut buf = Vec::new();
        write_state_json(&mut buf, &r2, 0, 0, 0.1);
        let text = String::from_utf8(buf).unwrap();
        let e = "\"e_n\":[0.0,-123.45678901234567,0.0]";
        assert!(text.contains(e), "{text}");
        assert_eq!("-123.45678901234567".parse::<f64>(), Ok(r2.e_n[1]));
        assert_eq!(v2["kd_mm_s_per_n"][0].as_f64(), Some(3.0));
        assert_eq!(v2["velocity_word"][3].as_u64(), Some(u64::from(u32::MAX)));
        assert_eq!(v2["run_seq"].as_u64(), Some(u64::MAX));
        assert_eq!(v["run_seq"], 7);
        assert_eq!(v["q_rad"].as_array().unwrap().len(), 5);
        assert_eq!(schema["properties"]["q_rad"]["maxItems"], 5);
        assert_eq!(mode_name(Mode::Fault.code()), "Fault");
        assert_eq!(mode_name(99), "unknown");
    }
}
