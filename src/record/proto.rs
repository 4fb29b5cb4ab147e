//! The protobuf encoding of an emns recording (`--record-encoding protobuf`): the same
//! channels, fields and units as the JSON encoding ([`super::schema`]), as protobuf
//! messages that Foxglove and the Python `mcap-protobuf-support` decoder read from the
//! schema each channel carries (a `FileDescriptorSet`, MCAP's `protobuf` schema encoding).
//! The timestamp is `google.protobuf.Timestamp` and the script log is Foxglove's own
//! `foxglove.Log`, as Foxglove's panels expect.
//!
//! The channel table ([`super::channels`]) is the single source of truth: it generates the
//! descriptors, drives the encoder and drives the decoder, which turns a message back into
//! the JSON value the readers consume (field names, nesting, `null` for a non-finite number,
//! `{sec, nsec}` for the timestamp) — so every log command reads either encoding with the
//! same code and the same results.
//!
//! Invariants: the encoder writes every field the writer passes, in table order, and never
//! omits a default (the decoded object has exactly the JSON encoding's keys); the decoder
//! accepts any valid encoding of the table's messages (fields in any order, packed or not,
//! unknown fields skipped), is bounded by the input's length and never panics.

use prost::bytes::{Buf, BufMut};
use prost::encoding::{decode_key, decode_varint, encode_key, encode_varint, WireType};
use prost_types::field_descriptor_proto::{Label, Type};
use serde_json::{Map, Value};

pub use super::channels::{by_schema_name, EnumDef, FieldDef, Kind, MsgDef};
use super::channels::{ANGLES, CHANNEL_MESSAGES, LOG, LOG_LEVEL, TIMESTAMP, VECTOR3};

// ---------------------------------------------------------------------------------------
// descriptors

fn descriptor(def: &MsgDef, enums: &[&EnumDef]) -> prost_types::DescriptorProto {
    let fields = def
        .fields
        .iter()
        .map(|fd| {
            let (ty, label, type_name) = match fd.kind {
                Kind::Double => (Type::Double, Label::Optional, None),
                Kind::Uint64 => (Type::Uint64, Label::Optional, None),
                Kind::Int64 => (Type::Int64, Label::Optional, None),
                Kind::Int32 => (Type::Int32, Label::Optional, None),
                Kind::Fixed32 => (Type::Fixed32, Label::Optional, None),
                Kind::Bool => (Type::Bool, Label::Optional, None),
                Kind::Str => (Type::String, Label::Optional, None),
                Kind::Doubles => (Type::Double, Label::Repeated, None),
                Kind::Bools => (Type::Bool, Label::Repeated, None),
                Kind::Msg(m) => (
                    Type::Message,
                    Label::Optional,
                    Some(format!(".{}", m.full_name)),
                ),
                Kind::Rows3 => (
                    Type::Message,
                    Label::Repeated,
                    Some(format!(".{}", VECTOR3.full_name)),
                ),
                Kind::Enum(e) => (
                    Type::Enum,
                    Label::Optional,
                    Some(format!(".{}.{}", e.parent, e.name)),
                ),
            };
            prost_types::FieldDescriptorProto {
                name: Some(fd.name.into()),
                number: Some(fd.number as i32),
                label: Some(label as i32),
                r#type: Some(ty as i32),
                type_name,
                json_name: Some(fd.json.into()),
                ..Default::default()
            }
        })
        .collect();
    let short = def.full_name.rsplit('.').next().unwrap_or(def.full_name);
    prost_types::DescriptorProto {
        name: Some(short.into()),
        field: fields,
        enum_type: enums
            .iter()
            .map(|e| prost_types::EnumDescriptorProto {
                name: Some(e.name.into()),
                value: e
                    .values
                    .iter()
                    .map(|(n, v)| prost_types::EnumValueDescriptorProto {
                        name: Some((*n).into()),
                        number: Some(*v),
                        ..Default::default()
                    })
                    .collect(),
                ..Default::default()
            })
            .collect(),
        ..Default::default()
    }
}

fn file(
    name: &str,
    package: &str,
    deps: &[&str],
    messages: Vec<prost_types::DescriptorProto>,
) -> prost_types::FileDescriptorProto {
    prost_types::FileDescriptorProto {
        name: Some(name.into()),
        package: Some(package.into()),
        dependency: deps.iter().map(|d| (*d).to_string()).collect(),
        message_type: messages,
        syntax: Some("proto3".into()),
        ..Default::default()
    }
}

/// The `FileDescriptorSet` every channel's schema carries (encoded): `emns.proto`,
/// `foxglove/Log.proto` and the `google/protobuf/timestamp.proto` they import.
pub fn descriptor_set() -> Vec<u8> {
    let timestamp = file(
        "google/protobuf/timestamp.proto",
        "google.protobuf",
        &[],
        vec![descriptor(&TIMESTAMP, &[])],
    );
    let emns_messages = [&ANGLES, &VECTOR3]
        .into_iter()
        .chain(
            CHANNEL_MESSAGES
                .iter()
                .copied()
                .filter(|d| d.full_name != LOG.full_name),
        )
        .map(|d| descriptor(d, &[]))
        .collect();
    let emns = file(
        "emns.proto",
        "emns",
        &["google/protobuf/timestamp.proto"],
        emns_messages,
    );
    let log = file(
        "foxglove/Log.proto",
        "foxglove",
        &["google/protobuf/timestamp.proto"],
        vec![descriptor(&LOG, &[&LOG_LEVEL])],
    );
    prost::Message::encode_to_vec(&prost_types::FileDescriptorSet {
        file: vec![timestamp, emns, log],
    })
}

// ---------------------------------------------------------------------------------------
// encoding

/// Builds one message of a [`MsgDef`] into a reused buffer. Fields are named as in the
/// JSON encoding; a name the table does not have is a programming error (debug builds
/// assert, release builds skip the field).
pub struct Encoder<'a> {
    buf: &'a mut Vec<u8>,
    def: &'static MsgDef,
    cursor: usize,
}

fn nested_len(def: &MsgDef) -> usize {
    // nested messages of doubles only: a one-byte key and eight bytes per field
    def.fields.len() * 9
}

fn put_doubles_msg(buf: &mut Vec<u8>, number: u32, def: &MsgDef, v: &[f64]) {
    encode_key(number, WireType::LengthDelimited, buf);
    encode_varint(nested_len(def) as u64, buf);
    for (fd, x) in def.fields.iter().zip(v) {
        encode_key(fd.number, WireType::SixtyFourBit, buf);
        buf.put_f64_le(*x);
    }
}

impl<'a> Encoder<'a> {
    /// Start a message (clears the buffer).
    pub fn new(buf: &'a mut Vec<u8>, def: &'static MsgDef) -> Encoder<'a> {
        buf.clear();
        Encoder {
            buf,
            def,
            cursor: 0,
        }
    }

    fn field(&mut self, json: &str) -> Option<&'static FieldDef> {
        let fields = self.def.fields;
        let k = if fields.get(self.cursor).is_some_and(|fd| fd.json == json) {
            Some(self.cursor)
        } else {
            fields.iter().position(|fd| fd.json == json)
        };
        debug_assert!(k.is_some(), "{}: no field `{json}`", self.def.full_name);
        let k = k?;
        self.cursor = k + 1;
        Some(&fields[k])
    }

    /// `{sec, nsec}` timestamp from seconds (as the JSON encoding rounds it).
    pub fn time(&mut self, k: &str, t_s: f64) -> &mut Self {
        if let Some(fd) = self.field(k) {
            let ns = (t_s.max(0.0) * 1e9).round() as u64;
            let (sec, nsec) = (ns / 1_000_000_000, ns % 1_000_000_000);
            let len = prost::encoding::encoded_len_varint(sec)
                + prost::encoding::encoded_len_varint(nsec)
                + 2;
            encode_key(fd.number, WireType::LengthDelimited, self.buf);
            encode_varint(len as u64, self.buf);
            encode_key(1, WireType::Varint, self.buf);
            encode_varint(sec, self.buf);
            encode_key(2, WireType::Varint, self.buf);
            encode_varint(nsec, self.buf);
        }
        self
    }

    /// A number.
    pub fn num(&mut self, k: &str, v: f64) -> &mut Self {
        if let Some(fd) = self.field(k) {
            encode_key(fd.number, WireType::SixtyFourBit, self.buf);
            self.buf.put_f64_le(v);
        }
        self
    }

    /// An integer (uint64, an enum, or fixed32 by the table).
    pub fn int(&mut self, k: &str, v: u64) -> &mut Self {
        if let Some(fd) = self.field(k) {
            if matches!(fd.kind, Kind::Fixed32) {
                encode_key(fd.number, WireType::ThirtyTwoBit, self.buf);
                self.buf.put_u32_le(v.min(u64::from(u32::MAX)) as u32);
            } else {
                encode_key(fd.number, WireType::Varint, self.buf);
                encode_varint(v, self.buf);
            }
        }
        self
    }

    /// A boolean.
    pub fn bool(&mut self, k: &str, v: bool) -> &mut Self {
        if let Some(fd) = self.field(k) {
            encode_key(fd.number, WireType::Varint, self.buf);
            encode_varint(u64::from(v), self.buf);
        }
        self
    }

    /// A string.
    pub fn str(&mut self, k: &str, v: &str) -> &mut Self {
        if let Some(fd) = self.field(k) {
            encode_key(fd.number, WireType::LengthDelimited, self.buf);
            encode_varint(v.len() as u64, self.buf);
            self.buf.put_slice(v.as_bytes());
        }
        self
    }

    /// Packed numbers.
    pub fn nums(&mut self, k: &str, v: &[f64]) -> &mut Self {
        if let Some(fd) = self.field(k) {
            encode_key(fd.number, WireType::LengthDelimited, self.buf);
            encode_varint(8 * v.len() as u64, self.buf);
            for x in v {
                self.buf.put_f64_le(*x);
            }
        }
        self
    }

    /// Packed booleans.
    pub fn bools(&mut self, k: &str, v: &[bool]) -> &mut Self {
        if let Some(fd) = self.field(k) {
            encode_key(fd.number, WireType::LengthDelimited, self.buf);
            encode_varint(v.len() as u64, self.buf);
            for x in v {
                self.buf.put_u8(u8::from(*x));
            }
        }
        self
    }

    /// Rows of 3-vectors (`repeated emns.Vector3`).
    pub fn rows3(&mut self, k: &str, v: &[[f64; 3]]) -> &mut Self {
        if let Some(fd) = self.field(k) {
            for r in v {
                put_doubles_msg(self.buf, fd.number, &VECTOR3, r);
            }
        }
        self
    }

    /// A nested message of named numbers (its table gives the names' order).
    pub fn named(&mut self, k: &str, _names: &[&str], v: &[f64]) -> &mut Self {
        if let Some(fd) = self.field(k) {
            if let Kind::Msg(def) = fd.kind {
                put_doubles_msg(self.buf, fd.number, def, v);
            }
        }
        self
    }

    /// Finish the message (nothing to close in protobuf; for symmetry with JSON).
    pub fn end(&mut self) {}
}

// ---------------------------------------------------------------------------------------
// decoding

/// The value the JSON encoding gives for `x`: the writer prints Rust's shortest form, which
/// has no fraction or exponent for an integral value, so `serde_json` reads that back as an
/// integer (`16`, `-3`; `-0` as `serde_json` reads it) and anything else as a float;
/// non-finite numbers are `null`.
fn json_number(x: f64) -> Value {
    const TWO_63: f64 = 9_223_372_036_854_775_808.0;
    if x.is_finite() && x.fract() == 0.0 {
        if x == 0.0 && x.is_sign_negative() {
            return NEG_ZERO.with(|v| v.clone());
        }
        if (0.0..2.0 * TWO_63).contains(&x) {
            return Value::from(x as u64);
        }
        if (-TWO_63..0.0).contains(&x) {
            return Value::from(x as i64);
        }
    }
    serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
}

thread_local! {
    /// How `serde_json` reads the JSON writer's `-0`.
    static NEG_ZERO: Value = serde_json::from_str("-0").unwrap_or(Value::from(0));
}

fn take<'b>(buf: &mut &'b [u8], n: u64, what: &str) -> Result<&'b [u8], String> {
    let n = usize::try_from(n).map_err(|_| format!("{what}: length {n} too large"))?;
    if n > buf.len() {
        return Err(format!(
            "{what}: length {n} runs past the message ({} bytes left)",
            buf.len()
        ));
    }
    let (head, rest) = buf.split_at(n);
    *buf = rest;
    Ok(head)
}

fn skip(buf: &mut &[u8], wire: WireType, number: u32) -> Result<(), String> {
    let what = format!("unknown field {number}");
    match wire {
        WireType::Varint => decode_varint(buf).map(|_| ()).map_err(|e| e.to_string()),
        WireType::SixtyFourBit => take(buf, 8, &what).map(|_| ()),
        WireType::ThirtyTwoBit => take(buf, 4, &what).map(|_| ()),
        WireType::LengthDelimited => {
            let n = decode_varint(buf).map_err(|e| e.to_string())?;
            take(buf, n, &what).map(|_| ())
        }
        WireType::StartGroup | WireType::EndGroup => {
            Err(format!("field {number}: groups are not used by emns"))
        }
    }
}

fn wire_error(fd: &FieldDef, wire: WireType) -> String {
    format!("field `{}`: wire type {wire:?} does not fit", fd.name)
}

fn f64_of(buf: &mut &[u8], what: &str) -> Result<f64, String> {
    let b = take(buf, 8, what)?;
    let mut a = [0u8; 8];
    a.copy_from_slice(b);
    Ok(f64::from_le_bytes(a))
}

/// Decode one message of `def` into the JSON value the JSON encoding would have given.
pub fn decode(def: &MsgDef, mut buf: &[u8]) -> Result<Value, String> {
    let mut out = Map::new();
    while buf.has_remaining() {
        let (number, wire) = decode_key(&mut buf).map_err(|e| e.to_string())?;
        let Some(fd) = def.fields.iter().find(|fd| fd.number == number) else {
            skip(&mut buf, wire, number)?;
            continue;
        };
        let what = fd.name;
        match (fd.kind, wire) {
            (Kind::Double, WireType::SixtyFourBit) => {
                out.insert(fd.json.into(), json_number(f64_of(&mut buf, what)?));
            }
            (Kind::Uint64 | Kind::Enum(_), WireType::Varint) => {
                let v = decode_varint(&mut buf).map_err(|e| e.to_string())?;
                out.insert(fd.json.into(), Value::from(v));
            }
            (Kind::Int64, WireType::Varint) => {
                let v = decode_varint(&mut buf).map_err(|e| e.to_string())? as i64;
                out.insert(fd.json.into(), Value::from(v));
            }
            (Kind::Int32, WireType::Varint) => {
                let v = decode_varint(&mut buf).map_err(|e| e.to_string())? as i32;
                out.insert(fd.json.into(), Value::from(v));
            }
            (Kind::Fixed32, WireType::ThirtyTwoBit) => {
                let b = take(&mut buf, 4, what)?;
                let v = u32::from_le_bytes([b[0], b[1], b[2], b[3]]);
                out.insert(fd.json.into(), Value::from(v));
            }
            (Kind::Bool, WireType::Varint) => {
                let v = decode_varint(&mut buf).map_err(|e| e.to_string())?;
                out.insert(fd.json.into(), Value::Bool(v != 0));
            }
            (Kind::Str, WireType::LengthDelimited) => {
                let n = decode_varint(&mut buf).map_err(|e| e.to_string())?;
                let b = take(&mut buf, n, what)?;
                let s = std::str::from_utf8(b)
                    .map_err(|e| format!("field `{what}`: not UTF-8: {e}"))?;
                out.insert(fd.json.into(), Value::String(s.into()));
            }
            (Kind::Doubles, WireType::LengthDelimited) => {
                let n = decode_varint(&mut buf).map_err(|e| e.to_string())?;
                let mut b = take(&mut buf, n, what)?;
                if b.len() % 8 != 0 {
                    return Err(format!(
                        "field `{what}`: {} bytes is not whole doubles",
                        b.len()
                    ));
                }
                let arr = array(&mut out, fd.json, what)?;
                while !b.is_empty() {
                    arr.push(json_number(f64_of(&mut b, what)?));
                }
            }
            (Kind::Doubles, WireType::SixtyFourBit) => {
                let x = f64_of(&mut buf, what)?;
                array(&mut out, fd.json, what)?.push(json_number(x));
            }
            (Kind::Bools, WireType::LengthDelimited) => {
                let n = decode_varint(&mut buf).map_err(|e| e.to_string())?;
                let mut b = take(&mut buf, n, what)?;
                let arr = array(&mut out, fd.json, what)?;
                while !b.is_empty() {
                    let v = decode_varint(&mut b).map_err(|e| e.to_string())?;
                    arr.push(Value::Bool(v != 0));
                }
            }
            (Kind::Bools, WireType::Varint) => {
                let v = decode_varint(&mut buf).map_err(|e| e.to_string())?;
                array(&mut out, fd.json, what)?.push(Value::Bool(v != 0));
            }
            (Kind::Msg(inner), WireType::LengthDelimited) => {
                let n = decode_varint(&mut buf).map_err(|e| e.to_string())?;
                let b = take(&mut buf, n, what)?;
                let v = decode(inner, b).map_err(|e| format!("{what}.{e}"))?;
                out.insert(fd.json.into(), v);
            }
            (Kind::Rows3, WireType::LengthDelimited) => {
                let n = decode_varint(&mut buf).map_err(|e| e.to_string())?;
                let b = take(&mut buf, n, what)?;
                let v = decode(&VECTOR3, b).map_err(|e| format!("{what}.{e}"))?;
                let row: Vec<Value> = ["x", "y", "z"]
                    .iter()
                    .map(|c| v.get(*c).cloned().unwrap_or(Value::from(0.0)))
                    .collect();
                array(&mut out, fd.json, what)?.push(Value::Array(row));
            }
            (_, wire) => return Err(wire_error(fd, wire)),
        }
    }
    Ok(Value::Object(out))
}

fn array<'m>(
    out: &'m mut Map<String, Value>,
    key: &str,
    what: &str,
) -> Result<&'m mut Vec<Value>, String> {
    match out
        .entry(key.to_string())
        .or_insert_with(|| Value::Array(Vec::new()))
    {
        Value::Array(a) => Ok(a),
        _ => Err(format!("field `{what}`: repeated and single at once")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::channels::{AGENT_STATE, ALLOCATION};

    /// Equal as the readers see them: numbers by value (JSON writes 0.0 as `0`).
    pub fn same(a: &Value, b: &Value) -> bool {
        match (a, b) {
            (Value::Number(x), Value::Number(y)) => x.as_f64() == y.as_f64(),
            (Value::Array(x), Value::Array(y)) => {
                x.len() == y.len() && x.iter().zip(y).all(|(p, q)| same(p, q))
            }
            (Value::Object(x), Value::Object(y)) => {
                x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| same(v, w)))
            }
            _ => a == b,
        }
    }

    #[test]
    fn a_message_reads_back_as_its_json_encoding() {
        let mut b = Vec::new();
        let mut j = String::new();
        let names = ["alpha", "beta", "phi", "theta"];
        let ang = [0.1, -1.0 / 3.0, f64::NAN, 1e-300];
        Encoder::new(&mut b, &AGENT_STATE)
            .time("timestamp", 12.005)
            .num("t_s", 12.005)
            .named("true_rad", &names, &ang)
            .named("measured_rad", &names, &ang)
            .named("rate_rad_s", &names, &ang)
            .named("magnet_m", &["x", "y", "z"], &[0.0, 1.5, -2.0])
            .bool("released", true)
            .bool("active", false)
            .end();
        super::super::json::Obj::new(&mut j)
            .time("timestamp", 12.005)
            .num("t_s", 12.005)
            .named("true_rad", &names, &ang)
            .named("measured_rad", &names, &ang)
            .named("rate_rad_s", &names, &ang)
            .named("magnet_m", &["x", "y", "z"], &[0.0, 1.5, -2.0])
            .bool("released", true)
            .bool("active", false)
            .end();
        let from_json: Value = serde_json::from_str(&j).expect("json");
        let from_proto = decode(&AGENT_STATE, &b).expect("decodes");
        assert!(same(&from_proto, &from_json), "{from_proto}\n{from_json}");
        assert!(b.len() * 2 < j.len(), "{} vs {} bytes", b.len(), j.len());
    }

    #[test]
    fn numbers_read_back_as_the_json_writer_s_text_parses() {
        for x in [
            0.0,
            -0.0,
            16.0,
            -16.0,
            0.1,
            1e-300,
            1e20,
            -1e20,
            9007199254740993.0,
            1.5e300,
            f64::NAN,
            f64::INFINITY,
        ] {
            let mut b = String::new();
            super::super::json::Obj::new(&mut b).num("x", x).end();
            let from_json: Value = serde_json::from_str(&b).expect("json");
            assert_eq!(json_number(x), from_json["x"], "{x}: {b}");
        }
    }

    #[test]
    fn the_descriptor_set_names_every_channel_message() {
        let set: prost_types::FileDescriptorSet =
            prost::Message::decode(descriptor_set().as_slice()).expect("decodes");
        let mut names = Vec::new();
        for file in &set.file {
            for m in &file.message_type {
                names.push(format!("{}.{}", file.package(), m.name()));
            }
        }
        for d in CHANNEL_MESSAGES {
            assert!(names.contains(&d.full_name.to_string()), "{}", d.full_name);
        }
    }

    #[test]
    fn truncated_or_garbled_messages_are_errors_not_panics() {
        let mut b = Vec::new();
        Encoder::new(&mut b, &ALLOCATION)
            .time("timestamp", 1.0)
            .str("strategy", "one_step")
            .nums("currents_a", &[1.0, 2.0, 3.0])
            .rows3("field_t", &[[1.0, 2.0, 3.0]])
            .end();
        for cut in 0..b.len() {
            let _ = decode(&ALLOCATION, &b[..cut]);
        }
        assert!(decode(&ALLOCATION, &b).is_ok());
        assert!(decode(&ALLOCATION, &[0x0a, 0xff, 0xff, 0xff, 0xff, 0x0f]).is_err());
    }
}
