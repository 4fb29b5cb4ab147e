//! The indexed path of the reader. A recording that was closed properly ends with a summary
//! section: channels and schemas, statistics (per-channel counts, time span), and the
//! indexes of its chunks (each with its byte range and log-time range), metadata and
//! attachments. Read through the `mcap` crate's sans-io [`SummaryReader`] and
//! [`IndexedReader`], it gives a recording's header without reading its data, and the
//! messages of a time window and a set of topics by reading only the chunks that overlap
//! the window.
//!
//! Invariants: nothing here trusts a length from the file beyond
//! [`RECORD_LENGTH_LIMIT`](super::message::RECORD_LENGTH_LIMIT) or the file's size; a summary
//! that cannot be read, or that points outside the file, is refused (the caller falls back
//! to the linear scan, which also reads damaged files); an error met while streaming the
//! data through the index is kept and reported (never a silent early end).

use super::message::{ChannelInfo, Msg, RECORD_LENGTH_LIMIT};
use mcap::records::Record;
use mcap::sans_io::indexed_reader::{IndexedReadEvent, IndexedReader, IndexedReaderOptions};
use mcap::sans_io::summary_reader::{SummaryReadEvent, SummaryReader, SummaryReaderOptions};
use std::collections::BTreeMap;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;
use std::sync::Arc;

/// The summary section of a file, if it has a usable one: every summary record's fields
/// inside the record ([`summary_fits`](super::fields::summary_fits), checked before the crate
/// parses them), statistics present, and every chunk, metadata and attachment index inside
/// the file and within the record limit.
pub fn read_summary(path: &Path) -> Option<mcap::Summary> {
    let mut f = std::fs::File::open(path).ok()?;
    let size = f.metadata().ok()?.len();
    // the crate's summary reader reserves what a string in a summary record claims
    if !super::fields::summary_fits(&mut f, RECORD_LENGTH_LIMIT as u64) {
        return None;
    }
    f.seek(SeekFrom::Start(0)).ok()?;
    let mut reader = SummaryReader::new_with_options(
        SummaryReaderOptions::default()
            .with_file_size(size)
            .with_record_length_limit(RECORD_LENGTH_LIMIT),
    );
    while let Some(event) = reader.next_event() {
        match event.ok()? {
            SummaryReadEvent::ReadRequest(need) => {
                let buf = reader.insert(need);
                let mut got = 0;
                while got < buf.len() {
                    match f.read(&mut buf[got..]) {
                        Ok(0) => break,
                        Ok(n) => got += n,
                        Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                        Err(_) => return None,
                    }
                }
                reader.notify_read(got);
            }
            SummaryReadEvent::SeekRequest(to) => {
                let at = f.seek(to).ok()?;
                reader.notify_seeked(at);
            }
        }
    }
    let summary = reader.finish()?;
    let stats = summary.stats.as_ref()?;
    let limit = RECORD_LENGTH_LIMIT as u64;
    let inside = |offset: u64, length: u64| {
        length <= limit && offset.checked_add(length).is_some_and(|end| end <= size)
    };
    let chunks_ok = summary.chunk_indexes.iter().all(|c| {
        inside(c.chunk_start_offset, c.chunk_length)
            && c.compressed_size <= limit
            && c.uncompressed_size <= limit
            && c.compressed_data_offset().is_ok()
            && c.message_start_time <= c.message_end_time
    });
    let records_ok = summary
        .metadata_indexes
        .iter()
        .map(|m| (m.offset, m.length))
        .chain(
            summary
                .attachment_indexes
                .iter()
                .map(|a| (a.offset, a.length)),
        )
        .all(|(o, l)| l >= 9 && inside(o, l));
    let messages_indexed = stats.message_count == 0 || !summary.chunk_indexes.is_empty();
    if !(chunks_ok && records_ok && messages_indexed) {
        return None;
    }
    // the data must agree with its index: a chunk whose own header says otherwise is damage
    // the linear scan reports (one small read per chunk)
    let mut f = std::io::BufReader::with_capacity(256, f);
    summary
        .chunk_indexes
        .iter()
        .all(|c| chunk_header_matches(&mut f, c))
        .then_some(summary)
}

/// Whether every record inside each uncompressed chunk fits in it (mcap 0.26's linear reader
/// overflows on one that does not: [`first_inconsistent_chunk`](super::fields::first_inconsistent_chunk)
/// is the linear path's check). Compressed chunks are checked by the reader itself.
pub fn uncompressed_chunks_fit(path: &Path, summary: &mcap::Summary) -> bool {
    let plain: Vec<_> = summary
        .chunk_indexes
        .iter()
        .filter(|c| c.compression.is_empty())
        .collect();
    if plain.is_empty() {
        return true;
    }
    let Ok(mut f) = std::fs::File::open(path) else {
        return false;
    };
    let mut buf = Vec::new();
    plain.into_iter().all(|c| {
        let Ok(at) = c.compressed_data_offset() else {
            return false;
        };
        // sizes were bounded by read_summary (≤ the record limit, inside the file)
        buf.resize(c.compressed_size as usize, 0);
        if f.seek(SeekFrom::Start(at)).is_err() || f.read_exact(&mut buf).is_err() {
            return false;
        }
        let mut pos = 0usize;
        while pos < buf.len() {
            let Some(head) = buf.get(pos..pos + 9) else {
                return false;
            };
            let mut l = [0u8; 8];
            l.copy_from_slice(&head[1..9]);
            match usize::try_from(u64::from_le_bytes(l))
                .ok()
                .and_then(|n| (pos + 9).checked_add(n))
            {
                Some(next) if next <= buf.len() => pos = next,
                _ => return false,
            }
        }
        true
    })
}

/// Whether the chunk record at `c.chunk_start_offset` has the header its index describes
/// (opcode, record length, time range, sizes, compression).
fn chunk_header_matches<R: Read + Seek>(f: &mut R, c: &mcap::records::ChunkIndex) -> bool {
    let mut head = [0u8; 9 + 8 * 3 + 4 + 4];
    if f.seek(SeekFrom::Start(c.chunk_start_offset)).is_err() || f.read_exact(&mut head).is_err() {
        return false;
    }
    let u64_at = |i: usize| {
        let mut b = [0u8; 8];
        b.copy_from_slice(&head[i..i + 8]);
        u64::from_le_bytes(b)
    };
    let mut n = [0u8; 4];
    n.copy_from_slice(&head[37..41]);
    let name_len = u32::from_le_bytes(n) as usize;
    if head[0] != mcap::records::op::CHUNK
        || Some(u64_at(1)) != c.chunk_length.checked_sub(9)
        || u64_at(9) != c.message_start_time
        || u64_at(17) != c.message_end_time
        || u64_at(25) != c.uncompressed_size
        || name_len != c.compression.len()
    {
        return false;
    }
    let mut rest = vec![0u8; name_len + 8];
    if f.read_exact(&mut rest).is_err() {
        return false;
    }
    let mut size = [0u8; 8];
    size.copy_from_slice(&rest[name_len..]);
    rest[..name_len] == *c.compression.as_bytes() && u64::from_le_bytes(size) == c.compressed_size
}

/// The channels of a summary, by id.
pub fn channels(summary: &mcap::Summary) -> BTreeMap<u16, ChannelInfo> {
    summary
        .channels
        .iter()
        .map(|(id, c)| {
            let (schema_name, schema_encoding, schema) = match &c.schema {
                Some(s) => (s.name.clone(), s.encoding.clone(), s.data.to_vec()),
                None => Default::default(),
            };
            (
                *id,
                ChannelInfo {
                    topic: c.topic.clone(),
                    message_encoding: c.message_encoding.clone(),
                    schema_name,
                    schema_encoding,
                    schema,
                },
            )
        })
        .collect()
}

/// Metadata records (in file order) and attachments (name, media type, bytes) that the
/// summary indexes, read from their offsets.
#[allow(clippy::type_complexity)]
pub fn records(
    path: &Path,
    summary: &mcap::Summary,
) -> Result<
    (
        Vec<(String, BTreeMap<String, String>)>,
        Vec<(String, String, Vec<u8>)>,
    ),
    String,
> {
    let mut f = std::io::BufReader::new(std::fs::File::open(path).map_err(|e| e.to_string())?);
    let mut read_at = |offset: u64, length: u64| -> Result<Record<'static>, String> {
        // length includes the opcode and the length prefix; both checked by read_summary
        let mut buf = vec![0u8; usize::try_from(length).map_err(|e| e.to_string())?];
        f.seek(SeekFrom::Start(offset)).map_err(|e| e.to_string())?;
        f.read_exact(&mut buf).map_err(|e| e.to_string())?;
        let (op, body) = (buf[0], &buf[9..]);
        if !super::fields::prefixes_fit(op, body) {
            return Err(format!(
                "the record at byte {offset} has a field longer than the record"
            ));
        }
        mcap::parse_record(op, body)
            .map(|r| r.into_owned())
            .map_err(|e| format!("the record at byte {offset}: {e}"))
    };
    let mut metadata_at: Vec<(u64, u64)> = summary
        .metadata_indexes
        .iter()
        .map(|m| (m.offset, m.length))
        .collect();
    metadata_at.sort_unstable();
    let mut metadata = Vec::new();
    for (o, l) in metadata_at {
        match read_at(o, l)? {
            Record::Metadata(m) => metadata.push((m.name, m.metadata)),
            _ => {
                return Err(format!(
                    "the metadata index points at byte {o}, not at metadata"
                ))
            }
        }
    }
    let mut attachments = Vec::new();
    for a in &summary.attachment_indexes {
        match read_at(a.offset, a.length)? {
            Record::Attachment { header, data, .. } => {
                attachments.push((header.name, header.media_type, data.into_owned()))
            }
            _ => {
                return Err(format!(
                    "the attachment index points at byte {}, not at an attachment",
                    a.offset
                ))
            }
        }
    }
    Ok((metadata, attachments))
}

/// The messages of a window (inclusive log-time bounds, ns) and optionally only some
/// topics, in file order, read chunk by chunk through the summary's chunk indexes.
pub struct IndexedMessages {
    reader: IndexedReader,
    file: std::fs::File,
    buf: Vec<u8>,
    error: Option<String>,
}

impl IndexedMessages {
    /// A reader over `path`, whose usable summary is `summary`.
    pub fn new(
        path: &Path,
        summary: &Arc<mcap::Summary>,
        window_ns: Option<(u64, u64)>,
        topics: Option<&[String]>,
    ) -> Result<IndexedMessages, String> {
        let mut options = IndexedReaderOptions::new()
            .with_order(mcap::sans_io::indexed_reader::ReadOrder::File)
            .with_record_length_limit(RECORD_LENGTH_LIMIT);
        if let Some((from, to)) = window_ns {
            options = options.starting_at(from).ending_at(to);
        }
        if let Some(t) = topics {
            options = options.include_topics(t.iter().cloned());
        }
        let reader =
            IndexedReader::new_with_options(summary, options).map_err(|e| e.to_string())?;
        Ok(IndexedMessages {
            reader,
            file: std::fs::File::open(path).map_err(|e| e.to_string())?,
            buf: Vec::new(),
            error: None,
        })
    }

    /// The error that ended the stream early, if one did.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    fn load(&mut self, offset: u64, length: usize) -> Result<(), String> {
        self.buf.resize(length, 0);
        self.file
            .seek(SeekFrom::Start(offset))
            .and_then(|_| self.file.read_exact(&mut self.buf))
            .map_err(|e| format!("the chunk at byte {offset}: {e}"))?;
        self.reader
            .insert_chunk_record_data(offset, &self.buf)
            .map_err(|e| format!("the chunk at byte {offset}: {e}"))
    }
}

impl Iterator for IndexedMessages {
    type Item = Msg;

    fn next(&mut self) -> Option<Msg> {
        if self.error.is_some() {
            return None;
        }
        loop {
            let request = match self.reader.next_event()? {
                Ok(IndexedReadEvent::Message { header, data }) => {
                    return Some(Msg {
                        channel: header.channel_id,
                        sequence: header.sequence,
                        log_time_ns: header.log_time,
                        publish_time_ns: header.publish_time,
                        data: data.to_vec(),
                    })
                }
                Ok(IndexedReadEvent::ReadChunkRequest { offset, length }) => (offset, length),
                Err(e) => {
                    self.error = Some(e.to_string());
                    return None;
                }
            };
            if let Err(e) = self.load(request.0, request.1) {
                self.error = Some(e);
                return None;
            }
        }
    }
}
