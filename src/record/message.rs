//! What a recording holds, as the readers pass it around: a channel's declaration and one
//! raw message, and the largest record a reader trusts. Shared by the streaming reader
//! ([`super::reader`]) and the summary-indexed one ([`super::index`]), which both fill them.

/// A channel of the recording.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelInfo {
    /// Topic.
    pub topic: String,
    /// Message encoding (`json` or `protobuf`).
    pub message_encoding: String,
    /// Schema name (title).
    pub schema_name: String,
    /// Schema encoding (`jsonschema` or `protobuf`).
    pub schema_encoding: String,
    /// Schema bytes.
    pub schema: Vec<u8>,
}

/// One message.
#[derive(Clone, Debug, PartialEq)]
pub struct Msg {
    /// Channel id.
    pub channel: u16,
    /// Sequence number.
    pub sequence: u32,
    /// Log time (ns).
    pub log_time_ns: u64,
    /// Publish time (ns).
    pub publish_time_ns: u64,
    /// Payload.
    pub data: Vec<u8>,
}

/// The largest record (and decompressed chunk) a reader accepts: a damaged header's length
/// is not trusted beyond it. emns's own chunks are about one second of data (< 1 MB for
/// every shipped setup); attachments are calibration files.
pub const RECORD_LENGTH_LIMIT: usize = 64 << 20;
