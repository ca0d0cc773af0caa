//! A reader's view of `run.mcap`: any protobuf message of the file decoded with the
//! `FileDescriptorSet` of its channel's schema into a [`serde_json::Value`] (field names as in
//! the schema; fields the encoder left out get their proto3 default, so every declared field
//! is present; a non-finite `double` becomes `null`, as `serde_json` has no NaN). JSON
//! messages are parsed as they are. For tests and tools; the recorder never reads back.

use std::collections::HashMap;

use prost::Message as _;
use prost_types::field_descriptor_proto::{Label, Type};
use prost_types::{DescriptorProto, FieldDescriptorProto, FileDescriptorSet};
use serde_json::{Map, Value};

/// Why a message could not be decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("cannot decode {message}: {reason}")]
pub struct DecodeError {
    /// The message (type) name.
    pub message: String,
    /// What was wrong.
    pub reason: String,
}

/// The message types of one schema's `FileDescriptorSet`, by full name (`foxglove.Pose`).
#[derive(Debug, Clone)]
pub struct Descriptors {
    types: HashMap<String, DescriptorProto>,
}

fn derr(message: &str, reason: impl Into<String>) -> DecodeError {
    DecodeError {
        message: message.to_owned(),
        reason: reason.into(),
    }
}

impl Descriptors {
    /// Reads a protobuf-encoded `FileDescriptorSet` (an MCAP `protobuf` schema's data).
    ///
    /// # Errors
    /// [`DecodeError`] if the bytes are not a descriptor set.
    pub fn new(set: &[u8]) -> Result<Self, DecodeError> {
        let set =
            FileDescriptorSet::decode(set).map_err(|e| derr("FileDescriptorSet", e.to_string()))?;
        let mut types = HashMap::new();
        for f in &set.file {
            let pkg = f.package.clone().unwrap_or_default();
            for m in &f.message_type {
                add(&mut types, &pkg, m);
            }
        }
        Ok(Self { types })
    }

    /// Decodes `data` as the message `name` (full name, no leading dot).
    ///
    /// # Errors
    /// [`DecodeError`] for an unknown type, a truncated or malformed message.
    pub fn decode(&self, name: &str, data: &[u8]) -> Result<Value, DecodeError> {
        let d = self
            .types
            .get(name)
            .ok_or_else(|| derr(name, "type not in the schema"))?;
        let mut out = Map::new();
        let mut r = Reader { b: data, name };
        while !r.b.is_empty() {
            let k = r.varint()?;
            let (num, wire) = ((k >> 3) as i32, (k & 7) as u8);
            let Some(f) = d.field.iter().find(|f| f.number == Some(num)) else {
                r.skip(wire)?;
                continue;
            };
            self.field(f, wire, &mut r, &mut out)?;
        }
        for f in &d.field {
            let n = f.name.clone().unwrap_or_default();
            if !out.contains_key(&n) {
                let v = if f.label == Some(Label::Repeated as i32) {
                    Value::Array(Vec::new())
                } else {
                    default_of(f)
                };
                out.insert(n, v);
            }
        }
        Ok(Value::Object(out))
    }

    fn field(
        &self,
        f: &FieldDescriptorProto,
        wire: u8,
        r: &mut Reader<'_>,
        out: &mut Map<String, Value>,
    ) -> Result<(), DecodeError> {
        let name = f.name.clone().unwrap_or_default();
        let repeated = f.label == Some(Label::Repeated as i32);
        let ty = f.r#type.and_then(|t| Type::try_from(t).ok());
        let scalar_numeric = !matches!(ty, Some(Type::Message | Type::String | Type::Bytes));
        let mut vals = Vec::new();
        if wire == 2 && scalar_numeric {
            // packed
            let bytes = r.bytes()?;
            let mut p = Reader {
                b: bytes,
                name: r.name,
            };
            while !p.b.is_empty() {
                vals.push(self.value(f, ty, wire_of(ty), &mut p)?);
            }
        } else {
            vals.push(self.value(f, ty, wire, r)?);
        }
        if repeated {
            let e = out.entry(name).or_insert_with(|| Value::Array(Vec::new()));
            if let Value::Array(a) = e {
                a.extend(vals);
            }
        } else if let Some(v) = vals.pop() {
            out.insert(name, v);
        }
        Ok(())
    }

    fn value(
        &self,
        f: &FieldDescriptorProto,
        ty: Option<Type>,
        wire: u8,
        r: &mut Reader<'_>,
    ) -> Result<Value, DecodeError> {
        Ok(match (ty, wire) {
            (Some(Type::Double), 1) => num(f64::from_le_bytes(r.fixed::<8>()?)),
            (Some(Type::Float), 5) => num(f64::from(f32::from_le_bytes(r.fixed::<4>()?))),
            (Some(Type::Fixed64), 1) => Value::from(u64::from_le_bytes(r.fixed::<8>()?)),
            (Some(Type::Sfixed64), 1) => Value::from(i64::from_le_bytes(r.fixed::<8>()?)),
            (Some(Type::Fixed32), 5) => Value::from(u32::from_le_bytes(r.fixed::<4>()?)),
            (Some(Type::Sfixed32), 5) => Value::from(i32::from_le_bytes(r.fixed::<4>()?)),
            (Some(Type::Bool), 0) => Value::from(r.varint()? != 0),
            (Some(Type::Uint64 | Type::Uint32), 0) => Value::from(r.varint()?),
            (Some(Type::Int64 | Type::Int32 | Type::Enum), 0) => Value::from(r.varint()? as i64),
            (Some(Type::Sint64 | Type::Sint32), 0) => {
                let x = r.varint()?;
                Value::from(((x >> 1) as i64) ^ -((x & 1) as i64))
            }
            (Some(Type::String), 2) => Value::from(
                std::str::from_utf8(r.bytes()?)
                    .map_err(|e| derr(r.name, format!("field {:?}: {e}", f.name)))?,
            ),
            (Some(Type::Bytes), 2) => Value::from(r.bytes()?.to_vec()),
            (Some(Type::Message), 2) => {
                let t = f.type_name.as_deref().unwrap_or("");
                self.decode(t.trim_start_matches('.'), r.bytes()?)?
            }
            _ => {
                return Err(derr(
                    r.name,
                    format!("field {:?}: wire type {wire} for {ty:?}", f.name),
                ));
            }
        })
    }
}

fn add(types: &mut HashMap<String, DescriptorProto>, scope: &str, m: &DescriptorProto) {
    let n = m.name.clone().unwrap_or_default();
    let full = if scope.is_empty() {
        n
    } else {
        format!("{scope}.{n}")
    };
    for nested in &m.nested_type {
        add(types, &full, nested);
    }
    types.insert(full, m.clone());
}

const fn wire_of(ty: Option<Type>) -> u8 {
    match ty {
        Some(Type::Double | Type::Fixed64 | Type::Sfixed64) => 1,
        Some(Type::Float | Type::Fixed32 | Type::Sfixed32) => 5,
        _ => 0,
    }
}

fn num(x: f64) -> Value {
    serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
}

fn default_of(f: &FieldDescriptorProto) -> Value {
    match f.r#type.and_then(|t| Type::try_from(t).ok()) {
        Some(Type::Double | Type::Float) => num(0.0),
        Some(Type::Bool) => Value::Bool(false),
        Some(Type::String) => Value::from(""),
        Some(Type::Bytes) => Value::Array(Vec::new()),
        Some(Type::Message) | None => Value::Null,
        Some(_) => Value::from(0),
    }
}

struct Reader<'a> {
    b: &'a [u8],
    name: &'a str,
}

impl<'a> Reader<'a> {
    fn varint(&mut self) -> Result<u64, DecodeError> {
        let mut x = 0u64;
        for k in 0..10 {
            let Some((&c, rest)) = self.b.split_first() else {
                return Err(derr(self.name, "truncated varint"));
            };
            self.b = rest;
            x |= u64::from(c & 0x7f) << (7 * k);
            if c < 0x80 {
                return Ok(x);
            }
        }
        Err(derr(self.name, "varint longer than 10 bytes"))
    }

    fn fixed<const N: usize>(&mut self) -> Result<[u8; N], DecodeError> {
        if self.b.len() < N {
            return Err(derr(self.name, "truncated fixed-size value"));
        }
        let (a, rest) = self.b.split_at(N);
        self.b = rest;
        let mut out = [0; N];
        out.copy_from_slice(a);
        Ok(out)
    }

    fn bytes(&mut self) -> Result<&'a [u8], DecodeError> {
        let n = usize::try_from(self.varint()?).unwrap_or(usize::MAX);
        if self.b.len() < n {
            return Err(derr(self.name, "truncated length-delimited field"));
        }
        let (a, rest) = self.b.split_at(n);
        self.b = rest;
        Ok(a)
    }

    fn skip(&mut self, wire: u8) -> Result<(), DecodeError> {
        match wire {
            0 => self.varint().map(drop),
            1 => self.fixed::<8>().map(drop),
            2 => self.bytes().map(drop),
            5 => self.fixed::<4>().map(drop),
            w => Err(derr(self.name, format!("unsupported wire type {w}"))),
        }
    }
}

/// Decodes one MCAP message by its channel's schema: `protobuf` with the schema's descriptor
/// set, `json` by parsing. `cache` keeps the parsed descriptor sets by schema id.
///
/// # Errors
/// [`DecodeError`] for an unknown encoding or a message that does not decode.
pub fn decode_message(
    cache: &mut HashMap<u16, Descriptors>,
    m: &mcap::Message<'_>,
) -> Result<Value, DecodeError> {
    let schema = m
        .channel
        .schema
        .as_ref()
        .ok_or_else(|| derr(&m.channel.topic, "channel without a schema"))?;
    match m.channel.message_encoding.as_str() {
        "json" => serde_json::from_slice(&m.data).map_err(|e| derr(&schema.name, e.to_string())),
        "protobuf" => {
            let d = match cache.entry(schema.id) {
                std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
                std::collections::hash_map::Entry::Vacant(e) => {
                    e.insert(Descriptors::new(&schema.data)?)
                }
            };
            d.decode(&schema.name, &m.data)
        }
        other => Err(derr(&schema.name, format!("message encoding {other:?}"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use foxglove::Encode as _;

    #[test]
    fn an_sdk_message_decodes_with_its_own_schema() {
        use foxglove::schemas::{FrameTransform, FrameTransforms, Quaternion, Timestamp, Vector3};
        let m = FrameTransforms {
            transforms: vec![FrameTransform {
                timestamp: Some(Timestamp::new(3, 5)),
                parent_frame_id: "world".to_owned(),
                child_frame_id: "v0/base_link".to_owned(),
                translation: Some(Vector3 {
                    x: 0.5,
                    y: 0.0,
                    z: -1.0,
                }),
                rotation: Some(Quaternion {
                    x: 0.0,
                    y: 0.0,
                    z: 0.0,
                    w: 1.0,
                }),
            }],
        };
        let schema = FrameTransforms::get_schema().unwrap();
        let mut buf = Vec::new();
        foxglove::Encode::encode(&m, &mut buf).unwrap();
        let d = Descriptors::new(&schema.data).unwrap();
        let v = d.decode(&schema.name, &buf).unwrap();
        let t = &v["transforms"][0];
        assert_eq!(t["child_frame_id"], "v0/base_link");
        assert_eq!(t["translation"]["x"], 0.5);
        assert_eq!(t["translation"]["y"], 0.0); // left out by prost: the default
        assert_eq!(t["rotation"]["w"], 1.0);
        assert!(t["timestamp"].is_object());
        assert!(d.decode(&schema.name, &buf[..buf.len() - 1]).is_err());
        assert!(d.decode("foxglove.Nope", &buf).is_err());
    }
}
