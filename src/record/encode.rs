//! The recording's message encoding, chosen per recording (`--record-encoding`): JSON
//! (the default: readable by eye, by `jq`, by Foxglove and the Python `mcap` package
//! without any schema support) or protobuf (smaller and cheaper to write; Foxglove and
//! `mcap-protobuf-support` read it from the schemas the file carries). [`Message`] builds
//! one message in either encoding with the same calls, so the writer has one code path;
//! [`decode`] turns either back into the JSON value the readers consume.

use super::json::Obj;
use super::proto::{self, Encoder, MsgDef};

/// A recording's message encoding.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Encoding {
    /// JSON messages with JSON Schemas (MCAP `json` / `jsonschema`).
    #[default]
    Json,
    /// Protobuf messages with `FileDescriptorSet` schemas (MCAP `protobuf` / `protobuf`).
    Protobuf,
}

impl Encoding {
    /// MCAP message encoding.
    pub fn message_encoding(self) -> &'static str {
        match self {
            Encoding::Json => "json",
            Encoding::Protobuf => "protobuf",
        }
    }

    /// MCAP schema encoding.
    pub fn schema_encoding(self) -> &'static str {
        match self {
            Encoding::Json => "jsonschema",
            Encoding::Protobuf => "protobuf",
        }
    }

    /// The flag value (`json`, `protobuf`).
    pub fn name(self) -> &'static str {
        self.message_encoding()
    }
}

/// Reused buffers of the writer: one message at a time.
pub struct Buffers {
    encoding: Encoding,
    json: String,
    proto: Vec<u8>,
}

impl Buffers {
    /// Buffers for `encoding`.
    pub fn new(encoding: Encoding) -> Buffers {
        Buffers {
            encoding,
            json: String::with_capacity(4096),
            proto: Vec::with_capacity(1024),
        }
    }

    /// Start a message of `def` (clears the buffer).
    pub fn message(&mut self, def: &'static MsgDef) -> Message<'_> {
        match self.encoding {
            Encoding::Json => Message::Json(Obj::new(&mut self.json)),
            Encoding::Protobuf => Message::Proto(Encoder::new(&mut self.proto, def)),
        }
    }

    /// The last message's bytes.
    pub fn bytes(&self) -> &[u8] {
        match self.encoding {
            Encoding::Json => self.json.as_bytes(),
            Encoding::Protobuf => &self.proto,
        }
    }
}

/// One message being built, in the recording's encoding.
pub enum Message<'a> {
    /// JSON object.
    Json(Obj<'a>),
    /// Protobuf message.
    Proto(Encoder<'a>),
}

macro_rules! forward {
    ($($(#[$doc:meta])* fn $name:ident($($arg:ident: $ty:ty),*);)*) => {
        impl Message<'_> {
            $(
                $(#[$doc])*
                pub fn $name(&mut self, k: &str, $($arg: $ty),*) -> &mut Self {
                    match self {
                        Message::Json(o) => {
                            o.$name(k, $($arg),*);
                        }
                        Message::Proto(p) => {
                            p.$name(k, $($arg),*);
                        }
                    }
                    self
                }
            )*
        }
    };
}

forward! {
    /// `{sec, nsec}` timestamp from seconds.
    fn time(t_s: f64);
    /// A number.
    fn num(v: f64);
    /// An integer.
    fn int(v: u64);
    /// A boolean.
    fn bool(v: bool);
    /// A string.
    fn str(v: &str);
    /// Numbers.
    fn nums(v: &[f64]);
    /// Booleans.
    fn bools(v: &[bool]);
    /// Rows of 3-vectors.
    fn rows3(v: &[[f64; 3]]);
    /// A nested object of named numbers.
    fn named(names: &[&str], v: &[f64]);
}

impl Message<'_> {
    /// Close the message.
    pub fn end(&mut self) {
        match self {
            Message::Json(o) => o.end(),
            Message::Proto(p) => p.end(),
        }
    }
}

/// Decode one message of a channel recorded with `message_encoding` and schema
/// `schema_name` into the JSON value the JSON encoding gives.
pub fn decode(
    message_encoding: &str,
    schema_name: &str,
    data: &[u8],
) -> Result<serde_json::Value, String> {
    match message_encoding {
        "json" => serde_json::from_slice(data).map_err(|e| format!("not JSON: {e}")),
        "protobuf" => match proto::by_schema_name(schema_name) {
            Some(def) => proto::decode(def, data).map_err(|e| format!("bad protobuf: {e}")),
            None => Err(format!(
                "protobuf schema `{schema_name}` is not one of emns's"
            )),
        },
        other => Err(format!(
            "message encoding `{other}` (emns reads json and protobuf)"
        )),
    }
}
