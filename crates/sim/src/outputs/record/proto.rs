//! Protobuf encoding of the project's own channels (`irb6.State`, `irb6.Command`,
//! `irb6.Wrench`): a message is a list of [`ProtoField`]s, its schema is the
//! `FileDescriptorSet` built from that list ([`descriptor_set`], MCAP schema encoding
//! `protobuf`), and its bytes are written field by field with the wire helpers here. The state
//! message's field list is [`firmware::StateRecord::FIELDS`] (one source) plus the recorder's
//! fields, so field `k + 1` is the record's `k`-th field.
//!
//! Protobuf `double` carries every `f64` bit pattern: a non-finite value (a failed sensor read,
//! a rejected NaN command) is recorded as it is, and Foxglove, Lichtblick and
//! `mcap-protobuf-support` decode it (JSON could not: it has no NaN).
//!
//! The bytes are proto3's canonical encoding, as `prost` and every protobuf library write it:
//! fields in field-number order; a single value equal to its default (`0`, `+0.0` by its bits,
//! `false`, the empty string) is left out, and every reader (Foxglove, Lichtblick,
//! `mcap-protobuf-support`, [`super::decode`]) gives that default back, so leaving it out loses
//! nothing (`-0.0` and every NaN are written). Repeated fields are always written whole, zeros
//! included: their length is part of the value. A vector of named components ([`Composite`]:
//! `x_mm.z`, `force_n.mz`) is a nested message that is always written, its components at
//! `+0.0` left out: a 1-DOF axis vector `(0, 0, z)` costs 11 bytes instead of a packed array's
//! 26. The bytes depend only on the values (the file stays byte-identical for the same run).

use prost::Message as _;
use prost_types::field_descriptor_proto::{Label, Type};
use prost_types::{DescriptorProto, FieldDescriptorProto, FileDescriptorProto, FileDescriptorSet};

/// Element type of a field of the project's messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProtoType {
    /// `double` (f64, any bit pattern).
    Double,
    /// `uint64` (varint).
    Uint64,
    /// `uint32` (varint).
    Uint32,
    /// `bool`.
    Bool,
    /// `string` (UTF-8).
    String,
}

/// A small vector of `double`s written as a nested message with one named field per
/// component (`irb6.Vec3 { x, y, z }`): a plot path names the component (`.f_mm.z`), and a
/// component at `+0.0` costs nothing (proto3's canonical form).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Composite {
    /// Message name in the schema's package (`Vec3`).
    pub name: &'static str,
    /// Component names, in field-number order (field `k + 1` = component `k`).
    pub components: &'static [&'static str],
}

/// One field of a project message: its number is its position in the list + 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ProtoField {
    /// Field name (units in the name: `_s`, `_mm`, `_n`, …).
    pub name: &'static str,
    /// Element type (of the components, for a [`Composite`]).
    pub ty: ProtoType,
    /// `repeated` (packed for numbers) with this many elements, or 0 for a single value; for a
    /// [`Composite`], its number of components.
    pub len: usize,
    /// `Some`: the `len` doubles are the components of this nested message, not an array.
    pub composite: Option<&'static Composite>,
    /// What it is, with its unit.
    pub description: &'static str,
}

impl ProtoField {
    /// A single value.
    #[must_use]
    pub const fn one(name: &'static str, ty: ProtoType, description: &'static str) -> Self {
        Self {
            name,
            ty,
            len: 0,
            composite: None,
            description,
        }
    }
}

/// The descriptor of field `number` of message `package.…`: `f` (a [`Composite`] is a field
/// of message type `.package.Name`).
fn field_descriptor(package: &str, number: usize, f: &ProtoField) -> FieldDescriptorProto {
    let (label, ty, type_name) = match f.composite {
        Some(c) => (
            Label::Optional,
            Type::Message,
            Some(format!(".{package}.{}", c.name)),
        ),
        None => (
            if f.len > 0 {
                Label::Repeated
            } else {
                Label::Optional
            },
            match f.ty {
                ProtoType::Double => Type::Double,
                ProtoType::Uint64 => Type::Uint64,
                ProtoType::Uint32 => Type::Uint32,
                ProtoType::Bool => Type::Bool,
                ProtoType::String => Type::String,
            },
            None,
        ),
    };
    FieldDescriptorProto {
        name: Some(f.name.to_owned()),
        number: Some(number as i32),
        label: Some(label as i32),
        r#type: Some(ty as i32),
        type_name,
        json_name: Some(f.name.to_owned()),
        ..Default::default()
    }
}

/// The message of a [`Composite`]: one `double` per component.
fn composite_descriptor(c: &Composite) -> DescriptorProto {
    let field = c.components.iter().enumerate().map(|(k, name)| {
        let one = ProtoField::one(name, ProtoType::Double, "");
        field_descriptor("", k + 1, &one)
    });
    DescriptorProto {
        name: Some(c.name.to_owned()),
        field: field.collect(),
        ..Default::default()
    }
}

/// The `FileDescriptorSet` (protobuf-encoded) of message `package.message` with `fields`, in
/// file `package/message.proto` (proto3, no imports; the [`Composite`]s its fields use are
/// messages of the same file): the MCAP schema data of a `protobuf` channel whose schema name
/// is `package.message`.
#[must_use]
pub fn descriptor_set(package: &str, message: &str, fields: &[ProtoField]) -> Vec<u8> {
    let field = fields.iter().enumerate();
    let mut message_type = vec![DescriptorProto {
        name: Some(message.to_owned()),
        field: field
            .map(|(k, f)| field_descriptor(package, k + 1, f))
            .collect(),
        ..Default::default()
    }];
    let mut used: Vec<&Composite> = Vec::new();
    for c in fields.iter().filter_map(|f| f.composite) {
        if !used.contains(&c) {
            used.push(c);
            message_type.push(composite_descriptor(c));
        }
    }
    let file = FileDescriptorProto {
        name: Some(format!("{package}/{message}.proto")),
        package: Some(package.to_owned()),
        message_type,
        syntax: Some("proto3".to_owned()),
        ..Default::default()
    };
    FileDescriptorSet { file: vec![file] }.encode_to_vec()
}

/// Appends a base-128 varint.
#[inline]
pub fn put_varint(buf: &mut Vec<u8>, mut x: u64) {
    if x < 0x80 {
        // field keys, flags, small counts: one byte (the common case)
        buf.push(x as u8);
        return;
    }
    while x >= 0x80 {
        buf.push((x as u8) | 0x80);
        x >>= 7;
    }
    buf.push(x as u8);
}

#[inline]
fn key(buf: &mut Vec<u8>, number: u32, wire: u8) {
    put_varint(buf, (u64::from(number) << 3) | u64::from(wire));
}

/// Field `number`: one `double` (wire type 1, 8 bytes little-endian); nothing for `+0.0`, its
/// default.
#[inline]
pub fn put_double(buf: &mut Vec<u8>, number: u32, x: f64) {
    if x.to_bits() == 0 {
        return;
    }
    key(buf, number, 1);
    buf.extend_from_slice(&x.to_le_bytes());
}

/// Field `number`: one varint (`uint64`, `uint32`, `bool`); nothing for 0, its default.
#[inline]
pub fn put_uint(buf: &mut Vec<u8>, number: u32, x: u64) {
    if x == 0 {
        return;
    }
    key(buf, number, 0);
    put_varint(buf, x);
}

/// Field `number`: packed repeated `double`.
pub fn put_doubles(buf: &mut Vec<u8>, number: u32, xs: &[f64]) {
    key(buf, number, 2);
    put_varint(buf, 8 * xs.len() as u64);
    for x in xs {
        buf.extend_from_slice(&x.to_le_bytes());
    }
}

/// Field `number`: packed repeated varints.
pub fn put_uints(buf: &mut Vec<u8>, number: u32, xs: impl Iterator<Item = u64> + Clone) {
    let mut len = 0u64;
    for x in xs.clone() {
        len += varint_len(x);
    }
    key(buf, number, 2);
    put_varint(buf, len);
    for x in xs {
        put_varint(buf, x);
    }
}

/// Field `number`: a string (length-delimited); nothing for the empty string, its default.
pub fn put_string(buf: &mut Vec<u8>, number: u32, s: &str) {
    if s.is_empty() {
        return;
    }
    key(buf, number, 2);
    put_varint(buf, s.len() as u64);
    buf.extend_from_slice(s.as_bytes());
}

/// Largest encoding of a field of `elems` numbers (a single value: 1): key (≤ 2 bytes for
/// field numbers < 2048), packed length (≤ 2 bytes), ≤ 10 bytes per element.
#[must_use]
pub const fn max_field_bytes(elems: usize) -> usize {
    4 + 10 * elems
}

/// The constant bytes that open a field's encoding: its key, and for packed `double`s also
/// their byte length. A message written every cycle copies them from a table built at compile
/// time ([`FieldHead::new`]) instead of encoding them again.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FieldHead {
    bytes: [u8; 4],
    len: u8,
}

impl FieldHead {
    /// The head of field `number` of type `ty` with `elems` elements (0: a single value):
    /// the key, plus the length of packed doubles (packed varints get their length when
    /// written). Fails to compile in a `const` if the head needs more than 4 bytes (field
    /// numbers ≥ 2048, or more than 2047 packed doubles).
    #[must_use]
    pub const fn new(number: u32, ty: ProtoType, elems: usize) -> Self {
        let wire = match (ty, elems) {
            (ProtoType::Double, 0) => 1,
            (_, 0) => 0,
            _ => 2,
        };
        let mut h = Self {
            bytes: [0; 4],
            len: 0,
        };
        h = h.push_varint(((number as u64) << 3) | wire);
        if elems > 0 && matches!(ty, ProtoType::Double) {
            h = h.push_varint(8 * elems as u64);
        }
        h
    }

    /// The head of field `number` holding a nested message (a [`Composite`]): its key only (the
    /// length follows the components, [`Packed::components`]).
    #[must_use]
    pub const fn message(number: u32) -> Self {
        let h = Self {
            bytes: [0; 4],
            len: 0,
        };
        h.push_varint(((number as u64) << 3) | 2)
    }

    const fn push_varint(mut self, mut x: u64) -> Self {
        loop {
            assert!(self.len < 4, "a field head longer than 4 bytes");
            let more = x >= 0x80;
            self.bytes[self.len as usize] = if more { (x as u8) | 0x80 } else { x as u8 };
            self.len += 1;
            x >>= 7;
            if !more {
                return self;
            }
        }
    }
}

/// A protobuf message written into a buffer already sized for its largest encoding
/// ([`max_field_bytes`]): each field is a few stores, with no capacity check per byte (the
/// state message of every cycle). The bytes are those of [`put_double`], [`put_uint`],
/// [`put_doubles`] and [`put_uints`].
pub struct Packed<'a> {
    out: &'a mut [u8],
    pos: usize,
}

impl<'a> Packed<'a> {
    /// Writes from the start of `out`.
    pub const fn new(out: &'a mut [u8]) -> Self {
        Self { out, pos: 0 }
    }

    /// Bytes written.
    #[must_use]
    pub const fn len(&self) -> usize {
        self.pos
    }

    /// Whether nothing was written yet.
    #[must_use]
    pub const fn is_empty(&self) -> bool {
        self.pos == 0
    }

    #[inline(always)]
    fn varint(&mut self, mut x: u64) {
        while x >= 0x80 {
            self.out[self.pos] = (x as u8) | 0x80;
            self.pos += 1;
            x >>= 7;
        }
        self.out[self.pos] = x as u8;
        self.pos += 1;
    }

    /// Writes a field head ([`FieldHead`]; it may store 4 bytes, within the field's
    /// [`max_field_bytes`]).
    #[inline(always)]
    pub fn head(&mut self, h: FieldHead) {
        self.out[self.pos..self.pos + 4].copy_from_slice(&h.bytes);
        self.pos += h.len as usize;
    }

    /// After a head: the value of a varint field.
    #[inline(always)]
    pub fn varint_value(&mut self, x: u64) {
        self.varint(x);
    }

    /// A single varint field by its head ([`FieldHead`]): head and value, or nothing for 0
    /// (its default).
    #[inline(always)]
    pub fn varint_field(&mut self, h: FieldHead, x: u64) {
        if x != 0 {
            self.head(h);
            self.varint(x);
        }
    }

    /// A single `double` field by its head: head and value, or nothing for `+0.0` (its
    /// default; `-0.0` is written).
    #[inline(always)]
    pub fn f64_field(&mut self, h: FieldHead, x: f64) {
        if x.to_bits() != 0 {
            self.head(h);
            self.f64s(&[x]);
        }
    }

    /// After a head: the value(s) of a `double` field (packed: the head holds the length).
    #[inline(always)]
    pub fn f64_values(&mut self, xs: &[f64]) {
        self.f64s(xs);
    }

    /// After a [`FieldHead::message`] head: the length and the components of a [`Composite`]
    /// (component `k` is field `k + 1`, a `double`; one at `+0.0` is left out). At most 14
    /// components, so the length is one byte.
    #[inline(always)]
    pub fn components(&mut self, xs: &[f64]) {
        debug_assert!(xs.len() <= 14, "a composite of {} components", xs.len());
        let at = self.pos;
        self.pos += 1;
        for (k, x) in xs.iter().enumerate() {
            if x.to_bits() != 0 {
                self.out[self.pos] = ((k as u8 + 1) << 3) | 1;
                self.pos += 1;
                self.f64s(core::slice::from_ref(x));
            }
        }
        self.out[at] = (self.pos - at - 1) as u8;
    }

    /// After a head: the length and values of a packed varint field.
    #[inline]
    pub fn packed_varint_values(&mut self, xs: impl ExactSizeIterator<Item = u64> + Clone) {
        if xs.len() <= 12 {
            // ≤ 120 bytes: the length is one byte, filled in after the values (one pass)
            let at = self.pos;
            self.pos += 1;
            for x in xs {
                self.varint(x);
            }
            self.out[at] = (self.pos - at - 1) as u8;
            return;
        }
        self.varint(xs.clone().map(varint_len).sum());
        for x in xs {
            self.varint(x);
        }
    }

    #[inline(always)]
    fn f64s(&mut self, xs: &[f64]) {
        let end = self.pos + 8 * xs.len();
        for (b, x) in self.out[self.pos..end].chunks_exact_mut(8).zip(xs) {
            b.copy_from_slice(&x.to_le_bytes());
        }
        self.pos = end;
    }

    /// Field `number`: one `double`; nothing for `+0.0`.
    #[inline]
    pub fn double(&mut self, number: u32, x: f64) {
        if x.to_bits() == 0 {
            return;
        }
        self.varint((u64::from(number) << 3) | 1);
        self.f64s(&[x]);
    }

    /// Field `number`: one varint; nothing for 0.
    #[inline]
    pub fn uint(&mut self, number: u32, x: u64) {
        if x == 0 {
            return;
        }
        self.varint(u64::from(number) << 3);
        self.varint(x);
    }

    /// Field `number`: packed repeated `double`.
    #[inline]
    pub fn doubles(&mut self, number: u32, xs: &[f64]) {
        self.varint((u64::from(number) << 3) | 2);
        self.varint(8 * xs.len() as u64);
        self.f64s(xs);
    }

    /// Field `number`: packed repeated varints.
    #[inline]
    pub fn uints(&mut self, number: u32, xs: impl ExactSizeIterator<Item = u64> + Clone) {
        self.varint((u64::from(number) << 3) | 2);
        self.packed_varint_values(xs);
    }
}

const fn varint_len(mut x: u64) -> u64 {
    let mut n = 1;
    while x >= 0x80 {
        x >>= 7;
        n += 1;
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A message of every wire form the helpers write, encoded by `prost` for comparison.
    #[derive(Clone, PartialEq, prost::Message)]
    struct M {
        #[prost(double, tag = "1")]
        a: f64,
        #[prost(uint64, tag = "2")]
        b: u64,
        #[prost(double, repeated, tag = "3")]
        c: Vec<f64>,
        #[prost(uint32, repeated, tag = "4")]
        d: Vec<u32>,
        #[prost(string, tag = "5")]
        e: String,
        #[prost(bool, tag = "6")]
        f: bool,
        #[prost(double, tag = "7")]
        g: f64,
    }

    /// The helpers write what `prost` writes, byte for byte: defaults left out (also in the
    /// `Packed` writer and by field heads), `-0.0` and NaN kept, repeated zeros kept.
    #[test]
    fn the_helpers_write_prosts_canonical_bytes() {
        let cases = [
            (0.0, 0, vec![0.0, 0.0], "", false, 0.0),
            (f64::NAN, 1, vec![], "x", true, 2.5),
            (-1.25, u64::MAX, vec![1.0, -0.0], "", false, 0.0),
        ];
        for (a, b, c, e, f, g) in cases {
            let m = M {
                a,
                b,
                c: c.clone(),
                d: Vec::new(),
                e: e.to_owned(),
                f,
                g,
            };
            let want = m.encode_to_vec();
            let mut buf = Vec::new();
            put_double(&mut buf, 1, a);
            put_uint(&mut buf, 2, b);
            if !c.is_empty() {
                put_doubles(&mut buf, 3, &c);
            }
            put_string(&mut buf, 5, e);
            put_uint(&mut buf, 6, u64::from(f));
            put_double(&mut buf, 7, g);
            assert_eq!(buf, want, "put_*: {m:?}");
            let mut out = vec![0u8; 64];
            let mut p = Packed::new(&mut out);
            p.f64_field(FieldHead::new(1, ProtoType::Double, 0), a);
            p.varint_field(FieldHead::new(2, ProtoType::Uint64, 0), b);
            if !c.is_empty() {
                p.doubles(3, &c);
            }
            let n = p.len();
            assert_eq!(out[..n], want[..n], "heads: {m:?}");
            let mut p = Packed::new(&mut out);
            p.double(1, a);
            p.uint(2, b);
            assert_eq!(p.is_empty(), a.to_bits() == 0 && b == 0, "{m:?}");
        }
        // -0.0 is not the default by its bits: written, as the C++ and Java libraries do
        // (`prost` compares with `== 0.0` and drops its sign; the recording is bit-exact)
        let mut neg = Vec::new();
        put_double(&mut neg, 6, -0.0);
        assert_eq!(neg, [49, 0, 0, 0, 0, 0, 0, 0, 128]);
        let mut out = [0u8; 16];
        let mut p = Packed::new(&mut out);
        p.f64_field(FieldHead::new(6, ProtoType::Double, 0), -0.0);
        let n = p.len();
        assert_eq!(out[..n], neg[..]);
    }

    #[test]
    fn wire_helpers_match_prost() {
        let m = M {
            a: -1.25,
            b: 300,
            c: vec![1.0, f64::NAN, -0.0],
            d: vec![0, 127, 128, u32::MAX],
            e: "set-force".to_owned(),
            f: true,
            g: 0.0,
        };
        let mut buf = Vec::new();
        put_double(&mut buf, 1, m.a);
        put_uint(&mut buf, 2, m.b);
        put_doubles(&mut buf, 3, &m.c);
        put_uints(&mut buf, 4, m.d.iter().map(|&x| u64::from(x)));
        put_string(&mut buf, 5, &m.e);
        put_uint(&mut buf, 6, 1);
        let mut packed = vec![0u8; 6 * max_field_bytes(4) + 16];
        let mut p = Packed::new(&mut packed);
        p.double(1, m.a);
        p.uint(2, m.b);
        p.doubles(3, &m.c);
        p.uints(4, m.d.iter().map(|&x| u64::from(x)));
        let n = p.len();
        assert_eq!(packed[..n], buf[..n]);
        assert_eq!(buf[n], (5 << 3) | 2); // the string follows
        let mut big = vec![0u8; 64];
        let mut p = Packed::new(&mut big);
        p.double(2047, -0.0);
        p.uint(300, u64::MAX);
        let (mut a, n) = (Vec::new(), p.len());
        put_double(&mut a, 2047, -0.0);
        put_uint(&mut a, 300, u64::MAX);
        assert_eq!(big[..n], a[..]);
        // packed varints past the one-pass limit (two-byte length) and at it (one byte)
        for count in [12usize, 13, 40] {
            let xs: Vec<u64> = (0..count as u64).map(|i| u64::MAX >> i).collect();
            let (mut a, mut big) = (Vec::new(), vec![0u8; max_field_bytes(count)]);
            put_uints(&mut a, 9, xs.iter().copied());
            let mut p = Packed::new(&mut big);
            p.uints(9, xs.iter().copied());
            let n = p.len();
            assert_eq!(big[..n], a[..], "{count} elements");
        }
        // a field head + values gives the helpers' bytes (scalars, packed, 1- and 2-byte keys)
        let mut by_heads = vec![0u8; 8 * max_field_bytes(5)];
        let mut p = Packed::new(&mut by_heads);
        p.head(FieldHead::new(1, ProtoType::Double, 0));
        p.f64_values(&[m.a]);
        p.head(FieldHead::new(2, ProtoType::Uint64, 0));
        p.varint_value(m.b);
        p.head(FieldHead::new(3, ProtoType::Double, 3));
        p.f64_values(&m.c);
        p.head(FieldHead::new(4, ProtoType::Uint32, 4));
        p.packed_varint_values(m.d.iter().map(|&x| u64::from(x)));
        let ad = p.len();
        p.head(FieldHead::new(300, ProtoType::Double, 5));
        p.f64_values(&[1.0, 2.0, 3.0, 4.0, 5.0]);
        let n = p.len();
        let mut want = buf[..ad].to_vec();
        put_doubles(&mut want, 300, &[1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(by_heads[..n], want[..]);
        let back = M::decode(buf.as_slice()).unwrap();
        assert_eq!(back.a, m.a);
        assert_eq!(back.b, 300);
        assert!(back.c[1].is_nan() && back.c[2].to_bits() == (-0.0f64).to_bits());
        assert_eq!(back.d, m.d);
        assert_eq!(back.e, m.e);
        assert!(back.f);
        // the descriptor names the message and numbers fields from 1
        let fields = [
            ProtoField::one("time_s", ProtoType::Double, "s"),
            ProtoField {
                name: "q_rad",
                ty: ProtoType::Double,
                len: 5,
                composite: None,
                description: "rad",
            },
        ];
        let set =
            FileDescriptorSet::decode(descriptor_set("irb6", "T", &fields).as_slice()).unwrap();
        let msg = &set.file[0].message_type[0];
        assert_eq!(set.file[0].package.as_deref(), Some("irb6"));
        assert_eq!(msg.field[1].name.as_deref(), Some("q_rad"));
        assert_eq!(msg.field[1].number, Some(2));
        assert_eq!(msg.field[1].label, Some(Label::Repeated as i32));
    }

    /// A nested message of two doubles, as `prost` writes it when set.
    #[derive(Clone, PartialEq, prost::Message)]
    struct V2 {
        #[prost(double, tag = "1")]
        x: f64,
        #[prost(double, tag = "2")]
        y: f64,
    }

    #[derive(Clone, PartialEq, prost::Message)]
    struct WithV2 {
        #[prost(message, optional, tag = "3")]
        v: Option<V2>,
        #[prost(message, optional, tag = "300")]
        w: Option<V2>,
    }

    const XY: Composite = Composite {
        name: "Xy",
        components: &["x", "y"],
    };

    /// A composite is `prost`'s set nested message, byte for byte: always written, components
    /// at `+0.0` left out, NaN and `-0.0` kept; its descriptor is a message field of the
    /// package's own type, declared once in the same file.
    #[test]
    fn a_composite_is_a_nested_message_with_its_zero_components_left_out() {
        for (x, y) in [(0.0, 0.0), (0.0, -3.5), (1.25, 0.0), (f64::NAN, 2.0)] {
            let want = WithV2 {
                v: Some(V2 { x, y }),
                w: Some(V2 { x: y, y: x }),
            }
            .encode_to_vec();
            let mut out = [0u8; 64];
            let mut p = Packed::new(&mut out);
            p.head(FieldHead::message(3));
            p.components(&[x, y]);
            p.head(FieldHead::message(300));
            p.components(&[y, x]);
            let n = p.len();
            assert_eq!(out[..n], want[..], "({x}, {y})");
        }
        let mut out = [0u8; 16];
        let mut p = Packed::new(&mut out);
        p.head(FieldHead::message(1));
        p.components(&[-0.0, 0.0]);
        let n = p.len();
        assert_eq!(out[..n], [10, 9, 9, 0, 0, 0, 0, 0, 0, 0, 128]);
        let f = |name| ProtoField {
            name,
            ty: ProtoType::Double,
            len: 2,
            composite: Some(&XY),
            description: "",
        };
        let set = descriptor_set("irb6", "T", &[f("a_mm"), f("b_mm")]);
        let set = FileDescriptorSet::decode(set.as_slice()).unwrap();
        let types = &set.file[0].message_type;
        assert_eq!(types.len(), 2, "the composite is declared once");
        assert_eq!(types[0].field[1].r#type, Some(Type::Message as i32));
        assert_eq!(types[0].field[1].label, Some(Label::Optional as i32));
        assert_eq!(types[0].field[1].type_name.as_deref(), Some(".irb6.Xy"));
        assert_eq!(types[1].name.as_deref(), Some("Xy"));
        let names: Vec<_> = types[1].field.iter().map(|f| f.name.clone()).collect();
        assert_eq!(names, [Some("x".to_owned()), Some("y".to_owned())]);
        assert_eq!(types[1].field[1].number, Some(2));
    }
}
