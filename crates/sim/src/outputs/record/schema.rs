//! The project's own recorded messages and their protobuf schemas ([`super::proto`]): the
//! state of a cycle (`irb6.State`: every [`StateRecord`] field by name, in order, with its
//! unit), a handled command (`irb6.Command`), and the text of a firmware mode.

use firmware::{Elem, FieldInfo, FieldValue, FieldVisitor, Mode, StateRecord, flags};

use super::proto::{
    Composite, FieldHead, Packed, ProtoField, ProtoType, descriptor_set, max_field_bytes,
    put_double, put_doubles, put_string, put_uint,
};

/// Name of the state schema (protobuf message `irb6.State`).
pub const STATE_SCHEMA_NAME: &str = "irb6.State";

/// The name of a `firmware::Mode` code (`unknown` for another code).
pub(super) fn mode_name(code: u32) -> &'static str {
    const MODES: [(Mode, &str); 11] = [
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
        (Mode::External, "External"),
    ];
    MODES
        .iter()
        .find(|(m, _)| m.code() == code)
        .map_or("unknown", |(_, n)| n)
}

/// Name of the command schema (protobuf message `irb6.Command`).
pub const COMMAND_SCHEMA_NAME: &str = "irb6.Command";

/// The fields of an `irb6.Command` message (one handled remote command).
#[must_use]
pub fn command_fields() -> [ProtoField; 11] {
    use ProtoType::{Bool, Double, String as Str, Uint32, Uint64};
    let one = ProtoField::one;
    [
        one("seq", Uint64, "sender's sequence number"),
        one("kind", Uint32, "sim::command kind code"),
        one("arg", Uint32, "argument (axis index, …)"),
        ProtoField {
            name: "values",
            ty: Double,
            len: 10,
            composite: None,
            description: "raw parameters as received (non-finite kept as is)",
        },
        one(
            "received_run_seq",
            Uint64,
            "run_seq of the last cycle before the command was read",
        ),
        one(
            "effective_run_seq",
            Uint64,
            "run_seq of the first cycle that shows it (accepted)",
        ),
        one("time_s", Double, "time of the received_run_seq cycle, s"),
        one("accepted", Bool, "the command passed validation"),
        one(
            "reason_code",
            Uint32,
            "sim::command rejection code (0 = accepted)",
        ),
        one("reason", Str, "why it was rejected (empty if accepted)"),
        one("command", Str, "the validated command (empty if rejected)"),
    ]
}

/// The `FileDescriptorSet` of `irb6.Command` ([`command_fields`]).
#[must_use]
pub fn command_descriptor() -> Vec<u8> {
    descriptor_set("irb6", "Command", &command_fields())
}

/// Writes the `irb6.Command` message of one handled command into `buf` (cleared first).
pub fn write_command_proto(buf: &mut Vec<u8>, ev: &crate::command::CommandEvent) {
    let r = &ev.request;
    let (accepted, reason, reason_code, describe) = match &ev.outcome {
        Ok(c) => (
            true,
            String::new(),
            0,
            crate::command::Describe(c).to_string(),
        ),
        Err(e) => (false, e.to_string(), e.code(), String::new()),
    };
    buf.clear();
    put_uint(buf, 1, r.seq);
    put_uint(buf, 2, u64::from(r.kind));
    put_uint(buf, 3, u64::from(r.arg));
    put_doubles(buf, 4, &r.values);
    put_uint(buf, 5, ev.received_run_seq);
    put_uint(buf, 6, ev.received_run_seq + 1);
    put_double(buf, 7, ev.time_s);
    put_uint(buf, 8, u64::from(accepted));
    put_uint(buf, 9, u64::from(reason_code));
    put_string(buf, 10, &reason);
    put_string(buf, 11, &describe);
}

/// Name of the wrench schema (protobuf message `irb6.Wrench`).
pub const WRENCH_SCHEMA_NAME: &str = "irb6.Wrench";

/// The fields of an `irb6.Wrench` message: the JR3 force of one cycle as plot-friendly
/// scalars (base axes; in the 1-DOF mode the z entries are the 1-DOF axis, positive =
/// pressing, as in [`StateRecord`]).
#[must_use]
pub fn wrench_fields() -> [ProtoField; 11] {
    use ProtoType::{Double, String as Str};
    let one = ProtoField::one;
    [
        one("frame_id", Str, "frame of the force axes"),
        one(
            "fx_n",
            Double,
            "measured Fx (tared, gravity-compensated), N",
        ),
        one("fy_n", Double, "measured Fy, N"),
        one("fz_n", Double, "measured Fz, N"),
        one("mz_n_m", Double, "measured Mz, N m"),
        one(
            "fx_filtered_n",
            Double,
            "filtered Fx (controller input F), N",
        ),
        one("fy_filtered_n", Double, "filtered Fy, N"),
        one("fz_filtered_n", Double, "filtered Fz, N"),
        one("fx_ref_n", Double, "reference Fx (fR), N"),
        one("fy_ref_n", Double, "reference Fy, N"),
        one("fz_ref_n", Double, "reference Fz, N"),
    ]
}

/// The `FileDescriptorSet` of `irb6.Wrench` ([`wrench_fields`]).
#[must_use]
pub fn wrench_descriptor() -> Vec<u8> {
    descriptor_set("irb6", "Wrench", &wrench_fields())
}

/// Writes the `irb6.Wrench` message of one cycle into `buf` (cleared first; no allocation once
/// `buf` has grown to a message's size).
pub fn write_wrench_proto(buf: &mut Vec<u8>, frame_id: &str, rec: &StateRecord) {
    buf.clear();
    put_string(buf, 1, frame_id);
    let at = buf.len();
    buf.resize(at + WRENCH_VALUES_MAX_BYTES, 0);
    let n = at + encode_wrench_values(&mut buf[at..], rec);
    buf.truncate(n);
}

/// Largest encoding of a wrench message's ten doubles (one-byte keys).
const WRENCH_VALUES_MAX_BYTES: usize = 10 * max_field_bytes(1);

/// Field 1 (`frame_id`) of a variant's `irb6.Wrench` messages, encoded once when the variant
/// begins: every message of the variant starts with these bytes.
#[derive(Debug, Clone, Default)]
pub(super) struct WrenchFrame(Vec<u8>);

impl WrenchFrame {
    /// The encoded `frame_id` field of `frame_id`.
    pub(super) fn new(frame_id: &str) -> Self {
        let mut b = Vec::with_capacity(frame_id.len() + 4);
        put_string(&mut b, 1, frame_id);
        Self(b)
    }

    /// Largest encoding of a wrench message with this frame.
    pub(super) fn max_message_bytes(&self) -> usize {
        self.0.len() + WRENCH_VALUES_MAX_BYTES
    }
}

/// Writes the wrench message of [`write_wrench_proto`] into the start of `out` (at least
/// [`WrenchFrame::max_message_bytes`] long) and returns its length.
pub(super) fn encode_wrench(out: &mut [u8], frame: &WrenchFrame, rec: &StateRecord) -> usize {
    let at = frame.0.len();
    out[..at].copy_from_slice(&frame.0);
    at + encode_wrench_values(&mut out[at..], rec)
}

/// The wrench's ten doubles (fields 2–11) into the start of `out`; returns their length.
fn encode_wrench_values(out: &mut [u8], rec: &StateRecord) -> usize {
    let mut w = Packed::new(out);
    let values = [
        rec.force_n[0],
        rec.force_n[1],
        rec.force_n[2],
        rec.force_n[3],
        rec.force_filtered_n[0],
        rec.force_filtered_n[1],
        rec.force_filtered_n[2],
        rec.force_ref_n[0],
        rec.force_ref_n[1],
        rec.force_ref_n[2],
    ];
    for (k, x) in values.into_iter().enumerate() {
        w.double(k as u32 + 2, x);
    }
    w.len()
}

/// A field the recorder adds after the record's: a count/flag or a float.
#[derive(Clone, Copy)]
pub(super) enum Extra {
    /// An integer (written as is).
    U(u64),
    /// A float (any bit pattern).
    F(f64),
}

/// The fields after [`StateRecord::FIELDS`] in a state message: flags decoded from the record,
/// then the recorder's own (`variant`, `run_seq`, `contact_normal_n`), with a description.
pub(super) fn extra_fields(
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

/// The axis vectors of the state message (`x_mm`, `f_mm`, … `[x, y, z]` in the record):
/// message `irb6.Vec3`, plotted as `.x_mm.z`.
pub const VEC3: Composite = Composite {
    name: "Vec3",
    components: &["x", "y", "z"],
};

/// The JR3 force vectors of the state message (`force_n`, `force_raw_n`: `[Fx, Fy, Fz, Mz]`
/// in the record, N and N·m): message `irb6.ForceTorque`, plotted as `.force_n.fz`.
pub const FORCE_TORQUE: Composite = Composite {
    name: "ForceTorque",
    components: &["fx", "fy", "fz", "mz"],
};

/// How a record field of `len` `f64`s is written: as a [`Composite`] of named components
/// (the 3-entry axis vectors, the 4-entry force vectors), or `None` (a packed array: the
/// 5-entry joint and motor vectors, or a single value).
#[must_use]
pub const fn composite_of(elem: Elem, scalar: bool, len: usize) -> Option<&'static Composite> {
    match (elem, scalar, len) {
        (Elem::F64, false, 3) => Some(&VEC3),
        (Elem::F64, false, 4) => Some(&FORCE_TORQUE),
        _ => None,
    }
}

/// The fields of an `irb6.State` message: every [`StateRecord`] field in order (field
/// `k + 1` = `StateRecord::FIELDS[k]`; the axis and force vectors as [`Composite`]s, the
/// joint vectors as packed arrays), then the recorder's fields (`contact_z`, `in_fault`,
/// `motors_off`, `variant`, `run_seq`, `contact_normal_n`).
#[must_use]
pub fn state_fields() -> Vec<ProtoField> {
    let mut out: Vec<ProtoField> = StateRecord::FIELDS
        .iter()
        .map(|f| ProtoField {
            name: f.name,
            ty: match f.elem {
                Elem::F64 => ProtoType::Double,
                Elem::U64 => ProtoType::Uint64,
                Elem::U32 => ProtoType::Uint32,
            },
            len: if f.scalar { 0 } else { f.len },
            composite: composite_of(f.elem, f.scalar, f.len),
            description: f.description,
        })
        .collect();
    for (name, value, description) in extra_fields(&StateRecord::default(), 0, 0, 0.0) {
        let ty = match value {
            Extra::U(_) => ProtoType::Uint64,
            Extra::F(_) => ProtoType::Double,
        };
        out.push(ProtoField::one(name, ty, description));
    }
    out
}

/// The `FileDescriptorSet` of `irb6.State` ([`state_fields`]): the schema data of the
/// `/irb6/v<i>/state` channels.
#[must_use]
pub fn state_descriptor() -> Vec<u8> {
    descriptor_set("irb6", "State", &state_fields())
}

/// Largest encoding of a state message, bytes: every record field, then the six extra fields.
pub(super) const STATE_MAX_BYTES: usize = {
    let (f, mut n, mut k) = (StateRecord::FIELDS, 6 * max_field_bytes(1), 0);
    while k < f.len() {
        n += max_field_bytes(f[k].len);
        k += 1;
    }
    n
};

/// Number of fields of `irb6.State`: the record's, then the six of [`extra_fields`].
const STATE_FIELD_COUNT: usize = StateRecord::FIELDS.len() + 6;

/// The head of every `irb6.State` field, in field order, built at compile time from the
/// record's field table (the one source) and the extra fields' types.
const STATE_HEADS: [FieldHead; STATE_FIELD_COUNT] = {
    let (f, mut heads, mut k) = (
        StateRecord::FIELDS,
        [FieldHead::new(1, ProtoType::Double, 0); STATE_FIELD_COUNT],
        0,
    );
    while k < f.len() {
        let ty = match f[k].elem {
            Elem::F64 => ProtoType::Double,
            Elem::U64 => ProtoType::Uint64,
            Elem::U32 => ProtoType::Uint32,
        };
        let elems = if f[k].scalar { 0 } else { f[k].len };
        heads[k] = if composite_of(f[k].elem, f[k].scalar, f[k].len).is_some() {
            FieldHead::message(k as u32 + 1)
        } else {
            FieldHead::new(k as u32 + 1, ty, elems)
        };
        k += 1;
    }
    // contact_z, in_fault, motors_off, variant, run_seq (uint64), contact_normal_n (double)
    while k < STATE_FIELD_COUNT {
        let ty = if k + 1 == STATE_FIELD_COUNT {
            ProtoType::Double
        } else {
            ProtoType::Uint64
        };
        heads[k] = FieldHead::new(k as u32 + 1, ty, 0);
        k += 1;
    }
    heads
};

/// The [`StateRecord`] fields a state channel writes: every field, or all but those an
/// experiment has no counterpart for (`Experiment::absent_record_fields`: the chapter-4 model
/// has no joints, LM628s or PC timing). An absent field is left out of every message, so a
/// reader gets an empty array (0 for a single value) instead of a zero reading of hardware that
/// is not there; the channel's `absent_fields` metadata names them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StateFields {
    /// bit `k`: `StateRecord::FIELDS[k]` is written
    present: u64,
}

impl StateFields {
    /// Every field.
    pub const ALL: Self = Self { present: u64::MAX };

    /// Every field but those named in `absent` (a name that is not a record field is ignored).
    #[must_use]
    pub fn without(absent: &[&str]) -> Self {
        let mut present = u64::MAX;
        for (k, f) in StateRecord::FIELDS.iter().enumerate() {
            if absent.contains(&f.name) {
                present &= !(1 << k);
            }
        }
        Self { present }
    }

    /// The fields of `sc`'s experiment.
    #[must_use]
    pub fn of(sc: &crate::scenario::Scenario) -> Self {
        Self::without(crate::experiments::of(sc.kind).absent_record_fields())
    }

    /// Whether record field `k` is written.
    #[inline(always)]
    const fn has(self, k: usize) -> bool {
        self.present & (1 << k) != 0
    }

    /// The absent fields' names, comma-separated (empty: none), for the channel metadata.
    #[must_use]
    pub fn absent_names(self) -> String {
        let names = StateRecord::FIELDS.iter().enumerate();
        let absent: Vec<&str> = names
            .filter(|(k, _)| !self.has(*k))
            .map(|f| f.1.name)
            .collect();
        absent.join(",")
    }
}

// one bit per record field
const _: () = assert!(StateRecord::FIELDS.len() <= 64);

/// Writes each record field as it is visited (the field table is the one source).
struct ProtoFields<'a> {
    w: Packed<'a>,
    index: usize,
    fields: StateFields,
}

impl FieldVisitor for ProtoFields<'_> {
    // inlined into `StateRecord::visit`: each field's head is a table constant there
    #[inline(always)]
    fn field(&mut self, info: &FieldInfo, value: FieldValue<'_>) {
        let (w, head, k) = (&mut self.w, STATE_HEADS[self.index], self.index);
        self.index += 1;
        if !self.fields.has(k) {
            return;
        }
        // a scalar is a one-element slice: written as a single value (no loop), or not at
        // all when it is its default (proto3's canonical form: `super::proto`)
        match (value, info.scalar) {
            (FieldValue::U64(&[x]), true) => w.varint_field(head, x),
            (FieldValue::U32(&[x]), true) => w.varint_field(head, u64::from(x)),
            (FieldValue::F64(&[x]), true) => w.f64_field(head, x),
            // an axis or force vector: always written (a reader sees 0, not a missing
            // vector), its zero components left out
            (FieldValue::F64(v), false) if composite_of(info.elem, false, v.len()).is_some() => {
                w.head(head);
                w.components(v);
            }
            (FieldValue::F64(v), _) => {
                w.head(head);
                w.f64_values(v);
            }
            (FieldValue::U64(v), _) => {
                w.head(head);
                w.packed_varint_values(v.iter().copied());
            }
            (FieldValue::U32(v), _) => {
                w.head(head);
                w.packed_varint_values(v.iter().map(|&x| u64::from(x)));
            }
        }
    }
}

/// Writes the `irb6.State` message of one cycle into `buf` (cleared first): the
/// [`StateRecord`] fields of `fields` in order, then the recorder's fields; no allocation once
/// `buf` has grown to a message's largest size ([`encode_state`]).
pub fn write_state_proto(buf: &mut Vec<u8>, rec: &StateRecord, at: StateAt, fields: StateFields) {
    buf.clear();
    buf.resize(STATE_MAX_BYTES, 0);
    let n = encode_state(buf, rec, at, fields);
    buf.truncate(n);
}

/// Where a state message stands in the run: its variant, its cycle index over the whole run
/// (`run_seq`) and the plant's contact normal force, N (the recorder's fields of
/// [`extra_fields`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateAt {
    /// Variant index in the scenario.
    pub variant: usize,
    /// Cycle index over the whole run.
    pub run_seq: u64,
    /// The plant's true contact normal force, N.
    pub contact_normal_n: f64,
}

/// Writes the state message of [`write_state_proto`] into the start of `out` (at least
/// [`STATE_MAX_BYTES`] long, reused from cycle to cycle: nothing is cleared) and returns its
/// length: a few stores per field ([`Packed`]).
pub(super) fn encode_state(
    out: &mut [u8],
    rec: &StateRecord,
    at: StateAt,
    fields: StateFields,
) -> usize {
    let mut v = ProtoFields {
        w: Packed::new(out),
        index: 0,
        fields,
    };
    rec.visit(&mut v);
    let (mut w, mut k) = (v.w, v.index);
    for (_, value, _) in extra_fields(rec, at.variant, at.run_seq, at.contact_normal_n) {
        match value {
            Extra::U(x) => w.varint_field(STATE_HEADS[k], x),
            Extra::F(x) => w.f64_field(STATE_HEADS[k], x),
        }
        k += 1;
    }
    w.len()
}

#[cfg(test)]
mod tests {
    use super::super::decode::Descriptors;
    use super::*;

    /// The compile-time heads are those of the schema's field list (numbers, types, lengths).
    #[test]
    fn the_state_heads_follow_the_field_list() {
        let fields = state_fields();
        assert_eq!(fields.len(), STATE_HEADS.len());
        for (k, f) in fields.iter().enumerate() {
            let want = if f.composite.is_some() {
                FieldHead::message(k as u32 + 1)
            } else {
                FieldHead::new(k as u32 + 1, f.ty, f.len)
            };
            assert_eq!(STATE_HEADS[k], want, "field {} ({})", k + 1, f.name);
        }
    }

    /// An absent field is left out (empty array, default scalar), the others are whole, and
    /// the canonical form leaves out only defaults: the decoded message is the record's.
    #[test]
    fn absent_fields_are_left_out_and_defaults_read_back() {
        let mut r = StateRecord {
            time_s: 2.0,
            manipulability: -0.0,
            cycle: 7,
            ..StateRecord::default()
        };
        r.q_rad[1] = 0.5;
        r.x_mm[2] = 3.0;
        let fields = StateFields::without(&["q_rad", "manipulability", "no_such_field"]);
        assert_eq!(fields.absent_names(), "q_rad,manipulability");
        assert_eq!(StateFields::ALL.absent_names(), "");
        let at = StateAt {
            variant: 0,
            run_seq: 0,
            contact_normal_n: 0.0,
        };
        let d = Descriptors::new(&state_descriptor()).unwrap();
        let (mut some, mut all) = (Vec::new(), Vec::new());
        write_state_proto(&mut some, &r, at, fields);
        write_state_proto(&mut all, &r, at, StateFields::ALL);
        let (v, w) = (
            d.decode(STATE_SCHEMA_NAME, &some).unwrap(),
            d.decode(STATE_SCHEMA_NAME, &all).unwrap(),
        );
        assert_eq!(v["q_rad"], serde_json::json!([]));
        assert_eq!(v["manipulability"], 0.0);
        assert_eq!(w["q_rad"], serde_json::json!([0.0, 0.5, 0.0, 0.0, 0.0]));
        // -0.0 is not the default: written, and read back with its sign
        assert!(w["manipulability"].as_f64().unwrap().is_sign_negative());
        for f in state_fields() {
            if !["q_rad", "manipulability"].contains(&f.name) {
                assert_eq!(v[f.name], w[f.name], "{}", f.name);
            }
        }
        assert_eq!(w["x_mm"], serde_json::json!({"x": 0.0, "y": 0.0, "z": 3.0}));
        // an all-zero vector is written (two bytes) and reads back as zeros, not as missing
        assert_eq!(w["f_mm"], serde_json::json!({"x": 0.0, "y": 0.0, "z": 0.0}));
        assert_eq!(
            (w["cycle"].as_u64(), w["variant"].as_u64()),
            (Some(7), Some(0))
        );
        // a scalar at its default costs nothing: the same record with time 0 is 9 bytes shorter
        let mut zero = Vec::new();
        write_state_proto(
            &mut zero,
            &StateRecord { time_s: 0.0, ..r },
            at,
            StateFields::ALL,
        );
        assert_eq!(all.len() - zero.len(), 9);
    }

    #[test]
    fn the_state_message_decodes_with_its_schema_and_keeps_nan() {
        let mut r = StateRecord {
            time_s: 1.5,
            ..StateRecord::default()
        };
        r.f_mm[2] = f64::NAN;
        r.e_n[1] = -123.456_789_012_345_67;
        r.velocity_word[3] = u32::MAX;
        let mut buf = Vec::new();
        let at = StateAt {
            variant: 1,
            run_seq: u64::MAX,
            contact_normal_n: 2.0,
        };
        write_state_proto(&mut buf, &r, at, StateFields::ALL);
        let d = Descriptors::new(&state_descriptor()).unwrap();
        let v = d.decode(STATE_SCHEMA_NAME, &buf).unwrap();
        let obj = v.as_object().unwrap();
        let fields = state_fields();
        assert_eq!(obj.len(), fields.len());
        for f in &fields {
            match f.composite {
                Some(c) => {
                    let names: Vec<_> = obj[f.name].as_object().unwrap().keys().collect();
                    assert_eq!(names.len(), c.components.len(), "{}", f.name);
                    assert!(c.components.iter().all(|k| obj[f.name].get(k).is_some()));
                }
                None if f.len > 0 => {
                    assert_eq!(obj[f.name].as_array().unwrap().len(), f.len, "{}", f.name);
                }
                None => {}
            }
        }
        assert_eq!(v["time_s"], 1.5);
        assert_eq!(v["f_mm"]["z"], serde_json::Value::Null); // NaN: no JSON number
        assert_eq!(v["e_n"]["y"].as_f64(), Some(r.e_n[1])); // exact bits
        assert_eq!(v["velocity_word"][3].as_u64(), Some(u64::from(u32::MAX)));
        assert_eq!(v["run_seq"].as_u64(), Some(u64::MAX));
        assert_eq!(v["variant"], 1);
        assert_eq!(v["contact_normal_n"], 2.0);
        // the NaN itself is in the bytes (protobuf double keeps every bit pattern)
        let k = fields.iter().position(|f| f.name == "f_mm").unwrap() as u8 + 1;
        // f_mm = (0, 0, NaN): the vector holds its z component only (key 3, wire type 1)
        let at = buf
            .windows(3)
            .position(|w| w == [(k << 3) | 2, 9, (3 << 3) | 1])
            .unwrap();
        let z = f64::from_le_bytes(buf[at + 3..at + 11].try_into().unwrap());
        assert!(z.is_nan());
        assert_eq!(mode_name(Mode::Fault.code()), "Fault");
        assert_eq!(mode_name(Mode::External.code()), "External");
        assert_eq!(mode_name(99), "unknown");
    }
}
