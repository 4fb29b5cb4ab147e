//! Reading recordings back (inspect, plot, export, replay, recover) in bounded memory. A
//! first pass over the file ([`Log::read_any`]) keeps what is small — channels, metadata,
//! attachments, per-channel counts and the time span — and never the messages; the commands
//! then stream the messages they need ([`Log::messages`], [`Log::scan`], [`Log::aligned`]),
//! chunk by chunk, straight from the file. A file cut short (a crash) yields everything
//! before the damage, and every pass stops at the same place. Errors name the file and what
//! to do: not an MCAP file, an MCAP without emns channels, a channel that is not in the
//! recording (with the ones that are).
//!
//! A file closed properly is read through its summary section ([`super::index`]): the header
//! comes from the summary without a pass over the data, and a time window
//! ([`Log::read_window`]) reads only the chunks whose time range overlaps it. A file without
//! a usable summary (cut short, damaged) is scanned linearly, with the window applied
//! message by message.

pub use super::message::{ChannelInfo, Msg, RECORD_LENGTH_LIMIT};
use mcap::records::Record;
use std::collections::{BTreeMap, VecDeque};
use std::io::Read;
use std::path::{Path, PathBuf};

/// Errors reading a recording.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file cannot be read.
    #[error("{path}: cannot read: {msg}")]
    Io { path: PathBuf, msg: String },
    /// Not an MCAP file.
    #[error("{path}: not an MCAP file (it does not start with the MCAP magic bytes) — pass a recording written by `emns script --record` or `emns simulate --record`")]
    NotMcap { path: PathBuf },
    /// MCAP, but not written by emns.
    #[error("{path}: an MCAP file without emns channels (no `/coils/command`; it has: {found}) — pass a recording written by emns")]
    NotEmns { path: PathBuf, found: String },
    /// The requested channel is not recorded.
    #[error("{path}: no channel `{name}` — the recording has: {available}")]
    MissingChannel {
        path: PathBuf,
        name: String,
        available: String,
    },
    /// A message or field is not what emns writes.
    #[error("{path}: {msg}")]
    Content { path: PathBuf, msg: String },
}

/// Per-agent per-tick messages of a recording.
pub struct AgentStreams {
    /// Agent names.
    pub names: Vec<String>,
    /// Per agent, per tick: state messages.
    pub states: Vec<Vec<serde_json::Value>>,
    /// Per agent, per tick: control messages.
    pub controls: Vec<Vec<serde_json::Value>>,
}

impl AgentStreams {
    /// Ticks every stream (and `others`) has.
    pub fn aligned_len(&self, others: &[usize]) -> usize {
        self.states
            .iter()
            .chain(&self.controls)
            .map(|v| v.len())
            .chain(others.iter().copied())
            .min()
            .unwrap_or(0)
    }
}

/// A recording's header: everything but the messages, which are streamed from the file on
/// demand (so memory does not grow with the recording's length).
#[derive(Clone, Debug, Default)]
pub struct Log {
    /// The file.
    pub path: PathBuf,
    /// Metadata records in file order.
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    /// Attachments (name, media type, bytes).
    pub attachments: Vec<(String, String, Vec<u8>)>,
    /// Channels by id.
    pub channels: BTreeMap<u16, ChannelInfo>,
    /// Messages per channel id (readable ones, up to the damage).
    pub message_counts: BTreeMap<u16, usize>,
    /// Messages in all.
    pub message_total: usize,
    /// Earliest and latest message log time (ns), if any message.
    pub log_time_ns: Option<(u64, u64)>,
    /// Why reading stopped before the end of a well-formed file (truncated, damaged).
    pub damage: Option<String>,
    /// The file had a footer and end magic (it was closed properly).
    pub complete: bool,
    /// Bytes after the magic that are read (`None`: all): the reader stops before a chunk
    /// whose records do not fit in it ([`first_inconsistent_chunk`](super::fields::first_inconsistent_chunk)).
    pub readable_bytes: Option<u64>,
    /// The log-time window (ns, both ends inclusive) every pass keeps to; the counts and the
    /// time span are those of the window. `None`: the whole recording.
    pub window_ns: Option<(u64, u64)>,
    /// The file's summary section when it has a usable one (then passes read only the chunks
    /// they need).
    pub index: Option<std::sync::Arc<mcap::Summary>>,
    /// The later parts of a split recording ([`super::split`]), each read on its own; the
    /// counts, time span and metadata above are the whole run's, and every pass runs
    /// through this file and then these in order.
    pub parts: Vec<Log>,
}

/// The largest number of messages one topic may run ahead of another in
/// [`Log::aligned`] (emns writes every topic of a tick together; a file that does not is
/// refused rather than buffered without bound).
pub const MAX_ALIGN_SKEW: usize = 100_000;

/// The messages of a recording in file order, streamed from the file (from each part in
/// turn for a split recording).
pub struct Messages {
    source: Source,
    later: VecDeque<Source>,
}

enum Source {
    /// A linear scan of every record (damaged files); the window is applied per message.
    Linear {
        records: Box<BoundedRecords<std::io::Take<std::io::BufReader<std::fs::File>>>>,
        window_ns: Option<(u64, u64)>,
        done: bool,
        /// The error that ended the scan, kept when the header did not expect one (it came
        /// from the summary, or found no damage).
        error: Option<String>,
        report: bool,
    },
    /// Through the summary's chunk indexes: only the chunks the window and topics need.
    Indexed(Box<super::index::IndexedMessages>),
}

impl Messages {
    /// Why the stream ended before the data did, where the reader could not know it in
    /// advance (a chunk that the summary indexes but that cannot be read).
    pub fn damage(&self) -> Option<&str> {
        match &self.source {
            Source::Linear { error, .. } => error.as_deref(),
            Source::Indexed(m) => m.error(),
        }
    }
}

impl Iterator for Messages {
    type Item = Msg;

    fn next(&mut self) -> Option<Msg> {
        loop {
            if let Some(m) = self.source.next() {
                return Some(m);
            }
            if self.damage().is_some() {
                return None;
            }
            self.source = self.later.pop_front()?;
        }
    }
}

impl Source {
    fn next(&mut self) -> Option<Msg> {
        let (records, window_ns, done, error, report) = match self {
            Source::Indexed(m) => return m.next(),
            Source::Linear {
                records,
                window_ns,
                done,
                error,
                report,
            } => (records, *window_ns, done, error, *report),
        };
        if *done {
            return None;
        }
        for r in records.by_ref() {
            match r {
                Ok(Record::Message { header, data }) => {
                    if let Some((from, to)) = window_ns {
                        if header.log_time < from || header.log_time > to {
                            continue;
                        }
                    }
                    return Some(Msg {
                        channel: header.channel_id,
                        sequence: header.sequence,
                        log_time_ns: header.log_time,
                        publish_time_ns: header.publish_time,
                        data: data.into_owned(),
                    });
                }
                Ok(_) => {}
                // a linear header pass recorded the damage: every pass ends at the same
                // place; otherwise the damage is news and is reported
                Err(e) => {
                    if report {
                        *error = Some(e);
                    }
                    break;
                }
            }
        }
        *done = true;
        None
    }
}

/// Open a recording for reading, checking the magic.
fn open_mcap(path: &Path) -> Result<std::io::BufReader<std::fs::File>, ReadError> {
    let io = |e: std::io::Error| ReadError::Io {
        path: path.to_path_buf(),
        msg: e.to_string(),
    };
    let f = std::fs::File::open(path).map_err(io)?;
    let mut r = std::io::BufReader::with_capacity(1 << 20, f);
    let mut magic = [0u8; 8];
    let mut got = 0;
    while got < magic.len() {
        match r.read(&mut magic[got..]).map_err(io)? {
            0 => break,
            n => got += n,
        }
    }
    if got < magic.len() || magic != *mcap::MAGIC {
        return Err(ReadError::NotMcap {
            path: path.to_path_buf(),
        });
    }
    Ok(r)
}

/// Whether the file ends with the MCAP magic.
fn ends_with_magic(path: &Path) -> bool {
    use std::io::{Seek, SeekFrom};
    let Ok(mut f) = std::fs::File::open(path) else {
        return false;
    };
    let n = mcap::MAGIC.len() as i64;
    if f.seek(SeekFrom::End(-n)).is_err() {
        return false;
    }
    let mut tail = [0u8; 8];
    f.read_exact(&mut tail).is_ok() && tail == *mcap::MAGIC
}

impl Log {
    /// Read any MCAP file's header, as far as it is readable: channels, metadata,
    /// attachments, counts and time span (the messages stay in the file). From the summary
    /// section when the file has a usable one, else by a linear pass.
    pub fn read_any(path: &Path) -> Result<Log, ReadError> {
        Log::read_window(path, None)
    }

    /// [`read_any`](Log::read_any) restricted to a log-time window (ns, inclusive): every
    /// later pass keeps to it, and the counts and time span are the window's.
    pub fn read_window(path: &Path, window_ns: Option<(u64, u64)>) -> Result<Log, ReadError> {
        let src = open_mcap(path)?;
        drop(src);
        if let Some(summary) = super::index::read_summary(path) {
            if let Some(log) = Log::from_summary(path, summary, window_ns)? {
                return Ok(log);
            }
        }
        Log::read_linear(path, window_ns)
    }

    /// The header from a usable summary (`None`: its indexed records cannot be read; the
    /// caller scans linearly).
    fn from_summary(
        path: &Path,
        summary: mcap::Summary,
        window_ns: Option<(u64, u64)>,
    ) -> Result<Option<Log>, ReadError> {
        let Ok((metadata, attachments)) = super::index::records(path, &summary) else {
            return Ok(None);
        };
        // whole passes scan linearly: a chunk the linear reader cannot take is damage the
        // linear header pass reports
        if !super::index::uncompressed_chunks_fit(path, &summary) {
            return Ok(None);
        }
        let mut log = Log {
            path: path.to_path_buf(),
            metadata,
            attachments,
            channels: super::index::channels(&summary),
            complete: true,
            window_ns,
            ..Log::default()
        };
        let summary = std::sync::Arc::new(summary);
        match (window_ns, &summary.stats) {
            (None, Some(st)) => {
                for (id, n) in &st.channel_message_counts {
                    let n = usize::try_from(*n).unwrap_or(usize::MAX);
                    log.message_counts.insert(*id, n);
                }
                log.message_total = usize::try_from(st.message_count).unwrap_or(usize::MAX);
                if st.message_count > 0 {
                    log.log_time_ns = Some((st.message_start_time, st.message_end_time));
                }
            }
            _ => {
                // the window's counts: one pass over the chunks that overlap it
                let mut it = super::index::IndexedMessages::new(path, &summary, window_ns, None)
                    .map_err(|e| log.content_error(e))?;
                let (mut lo, mut hi) = (u64::MAX, 0u64);
                for m in it.by_ref() {
                    *log.message_counts.entry(m.channel).or_insert(0) += 1;
                    log.message_total += 1;
                    lo = lo.min(m.log_time_ns);
                    hi = hi.max(m.log_time_ns);
                }
                if let Some(e) = it.error() {
                    return Err(log.content_error(damaged(e)));
                }
                if lo <= hi {
                    log.log_time_ns = Some((lo, hi));
                }
            }
        }
        log.index = Some(summary);
        Ok(Some(log))
    }

    /// The header by a linear pass over every record, as far as the file is readable (the
    /// path for files without a usable summary; `emns recover` always takes it).
    pub fn read_linear(path: &Path, window_ns: Option<(u64, u64)>) -> Result<Log, ReadError> {
        let src = open_mcap(path)?;
        let bad_chunk = std::fs::File::open(path)
            .ok()
            .map(std::io::BufReader::new)
            .and_then(|mut f| super::fields::first_inconsistent_chunk(&mut f));
        let mut log = Log {
            path: path.to_path_buf(),
            readable_bytes: bad_chunk.map(|at| at.saturating_sub(8)),
            window_ns,
            ..Log::default()
        };
        let src = src.take(log.readable_bytes.unwrap_or(u64::MAX));
        let mut schemas: BTreeMap<u16, (String, String, Vec<u8>)> = BTreeMap::new();
        let (mut lo, mut hi) = (u64::MAX, 0u64);
        for r in BoundedRecords::new(src) {
            match r {
                Ok(Record::Schema { header, data }) => {
                    schemas.insert(header.id, (header.name, header.encoding, data.into_owned()));
                }
                Ok(Record::Channel(c)) => {
                    let (sn, se, sd) = schemas.get(&c.schema_id).cloned().unwrap_or_default();
                    log.channels.insert(
                        c.id,
                        ChannelInfo {
                            topic: c.topic,
                            message_encoding: c.message_encoding,
                            schema_name: sn,
                            schema_encoding: se,
                            schema: sd,
                        },
                    );
                }
                Ok(Record::Message { header, .. }) => {
                    if let Some((from, to)) = window_ns {
                        if header.log_time < from || header.log_time > to {
                            continue;
                        }
                    }
                    *log.message_counts.entry(header.channel_id).or_insert(0) += 1;
                    log.message_total += 1;
                    lo = lo.min(header.log_time);
                    hi = hi.max(header.log_time);
                }
                Ok(Record::Metadata(m)) => log.metadata.push((m.name, m.metadata)),
                Ok(Record::Attachment { header, data, .. }) => {
                    log.attachments
                        .push((header.name, header.media_type, data.into_owned()))
                }
                Ok(Record::Footer(_)) => log.complete = true,
                Ok(_) => {}
                Err(e) => {
                    log.damage = Some(e);
                    break;
                }
            }
        }
        if lo <= hi {
            log.log_time_ns = Some((lo, hi));
        }
        if let Some(at) = bad_chunk {
            log.complete = false;
            log.damage = Some(format!(
                "the chunk at byte {at} holds a record longer than the chunk (read up to it)"
            ));
        }
        if log.complete && !ends_with_magic(path) {
            log.complete = false;
        }
        if !log.complete && log.damage.is_none() {
            log.damage = Some("the file ends before its footer (not closed)".into());
        }
        Ok(log)
    }

    /// The messages (of the window), in file order, streamed from the file.
    pub fn messages(&self) -> Result<Messages, ReadError> {
        self.messages_of(None)
    }

    /// The messages of the window, only of `topics` if given, in file order (through every
    /// part of a split recording).
    pub fn messages_of(&self, topics: Option<&[String]>) -> Result<Messages, ReadError> {
        let mut later = VecDeque::with_capacity(self.parts.len());
        for p in &self.parts {
            later.push_back(p.source(topics)?);
        }
        Ok(Messages {
            source: self.source(topics)?,
            later,
        })
    }

    /// This file's messages (not its later parts'): through the chunk indexes for a window
    /// (only the chunks it overlaps are read), else by the linear scan (faster for a whole
    /// pass: about 25 % less time than the indexed reader on a full file).
    fn source(&self, topics: Option<&[String]>) -> Result<Source, ReadError> {
        if let (Some(summary), Some(_)) = (&self.index, self.window_ns) {
            let m = super::index::IndexedMessages::new(&self.path, summary, self.window_ns, topics)
                .map_err(|e| self.content_error(e))?;
            return Ok(Source::Indexed(Box::new(m)));
        }
        Ok(Source::Linear {
            records: Box::new(BoundedRecords::new(
                open_mcap(&self.path)?.take(self.readable_bytes.unwrap_or(u64::MAX)),
            )),
            window_ns: self.window_ns,
            done: false,
            error: None,
            report: self.damage.is_none(),
        })
    }

    /// One pass over the messages of `topics` (each must be recorded), parsed: `f(k, msg)`
    /// with `k` the index in `topics`. Only those channels' messages are decoded.
    pub fn scan(
        &self,
        topics: &[String],
        mut f: impl FnMut(usize, serde_json::Value) -> Result<(), ReadError>,
    ) -> Result<(), ReadError> {
        let ids = topics
            .iter()
            .map(|t| self.require(t))
            .collect::<Result<Vec<u16>, _>>()?;
        let mut it = self.messages_of(Some(topics))?;
        for m in it.by_ref() {
            for (k, id) in ids.iter().enumerate() {
                if m.channel == *id {
                    f(k, self.parse(&topics[k], &m)?)?;
                }
            }
        }
        match it.damage() {
            Some(e) => Err(self.content_error(damaged(e))),
            None => Ok(()),
        }
    }

    /// One pass that joins `topics` tick by tick: the i-th message of every topic together
    /// (emns writes one message per topic per tick), `f(i, row)`. Stops at the shortest
    /// topic; returns the number of rows.
    pub fn aligned(
        &self,
        topics: &[String],
        mut f: impl FnMut(usize, &[serde_json::Value]) -> Result<(), ReadError>,
    ) -> Result<usize, ReadError> {
        let mut queues: Vec<VecDeque<serde_json::Value>> = vec![VecDeque::new(); topics.len()];
        let mut rows = 0usize;
        let mut row = Vec::with_capacity(topics.len());
        self.scan(topics, |k, v| {
            queues[k].push_back(v);
            if queues[k].len() > MAX_ALIGN_SKEW {
                return Err(self.content_error(format!(
                    "{} runs more than {MAX_ALIGN_SKEW} messages ahead of the other channels (not one message per tick)",
                    topics[k]
                )));
            }
            while queues.iter().all(|q| !q.is_empty()) {
                row.clear();
                for q in queues.iter_mut() {
                    if let Some(v) = q.pop_front() {
                        row.push(v);
                    }
                }
                f(rows, &row)?;
                rows += 1;
            }
            Ok(())
        })?;
        Ok(rows)
    }

    fn parse(&self, topic: &str, m: &Msg) -> Result<serde_json::Value, ReadError> {
        self.decode(m).map_err(|e| ReadError::Content {
            path: self.path.clone(),
            msg: format!("{topic}: message {}: {e}", m.sequence),
        })
    }

    /// A message as the JSON value the readers consume, whatever its channel's encoding
    /// (JSON or emns's protobuf, [`super::encode`]).
    pub fn decode(&self, m: &Msg) -> Result<serde_json::Value, String> {
        match self.channels.get(&m.channel) {
            Some(c) => super::encode::decode(&c.message_encoding, &c.schema_name, &m.data),
            None => Err(format!("channel {} is not declared", m.channel)),
        }
    }

    /// Read an emns recording (errors if it has no emns channels).
    pub fn read(path: &Path) -> Result<Log, ReadError> {
        Log::read_emns(path, None)
    }

    /// [`read`](Log::read) restricted to a log-time window (ns, inclusive).
    pub fn read_emns(path: &Path, window_ns: Option<(u64, u64)>) -> Result<Log, ReadError> {
        let log = Log::read_window(path, window_ns)?;
        if log.topic_id(super::schema::COILS_COMMAND).is_none() {
            return Err(ReadError::NotEmns {
                path: path.to_path_buf(),
                found: log.topic_list(),
            });
        }
        Ok(log)
    }

    /// Bytes on disk of the file and its later parts (`None` when one cannot be read).
    pub fn bytes_on_disk(&self) -> Option<u64> {
        let mut n = std::fs::metadata(&self.path).ok()?.len();
        for p in &self.parts {
            n += std::fs::metadata(&p.path).ok()?.len();
        }
        Some(n)
    }

    /// The file, or the first and last part and their number for a split recording.
    pub fn name(&self) -> String {
        match self.parts.last() {
            None => self.path.display().to_string(),
            Some(last) => format!(
                "{} … {} ({} files)",
                self.path.display(),
                last.path.display(),
                self.parts.len() + 1
            ),
        }
    }

    /// Comma-separated topics.
    pub fn topic_list(&self) -> String {
        let t: Vec<&str> = self.channels.values().map(|c| c.topic.as_str()).collect();
        if t.is_empty() {
            "no channels".into()
        } else {
            t.join(", ")
        }
    }

    /// Channel id of a topic.
    pub fn topic_id(&self, topic: &str) -> Option<u16> {
        self.channels
            .iter()
            .find(|(_, c)| c.topic == topic)
            .map(|(id, _)| *id)
    }

    /// A topic's id, or the error listing the recorded topics.
    pub fn require(&self, topic: &str) -> Result<u16, ReadError> {
        self.topic_id(topic)
            .ok_or_else(|| ReadError::MissingChannel {
                path: self.path.clone(),
                name: topic.to_string(),
                available: self.topic_list(),
            })
    }

    /// The messages of a topic, parsed.
    pub fn json(&self, topic: &str) -> Result<Vec<serde_json::Value>, ReadError> {
        let mut out = Vec::new();
        self.scan(&[topic.to_string()], |_, v| {
            out.push(v);
            Ok(())
        })?;
        Ok(out)
    }

    /// Per agent (setup order) the parsed `/agent/<name>/state` and `/agent/<name>/control`
    /// messages: one per tick each, aligned by index.
    pub fn agent_streams(&self) -> Result<AgentStreams, ReadError> {
        let names = self.agent_names();
        let mut states = Vec::new();
        let mut controls = Vec::new();
        for n in &names {
            states.push(self.json(&super::schema::agent_state(n))?);
            controls.push(self.json(&super::schema::agent_control(n))?);
        }
        Ok(AgentStreams {
            names,
            states,
            controls,
        })
    }

    /// Messages per channel id.
    pub fn counts(&self) -> BTreeMap<u16, usize> {
        self.message_counts.clone()
    }

    /// Messages of a topic (0 when not recorded).
    pub fn count_of(&self, topic: &str) -> usize {
        self.topic_id(topic)
            .and_then(|id| self.message_counts.get(&id).copied())
            .unwrap_or(0)
    }

    /// A metadata record by name.
    pub fn meta(&self, name: &str) -> Option<&BTreeMap<String, String>> {
        self.metadata
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, m)| m)
    }

    /// Agent names (from the run metadata, else from the state topics).
    pub fn agent_names(&self) -> Vec<String> {
        if let Some(v) = self
            .meta("emns.run")
            .and_then(|m| m.get("agents"))
            .and_then(|s| serde_json::from_str::<Vec<String>>(s).ok())
        {
            return v;
        }
        self.channels
            .values()
            .filter_map(|c| {
                c.topic
                    .strip_prefix("/agent/")
                    .and_then(|r| r.strip_suffix("/state"))
                    .map(str::to_string)
            })
            .collect()
    }

    /// (first, last) log time (s).
    pub fn time_span_s(&self) -> (f64, f64) {
        match self.log_time_ns {
            Some((lo, hi)) => (lo as f64 * 1e-9, hi as f64 * 1e-9),
            None => (0.0, 0.0),
        }
    }

    /// A content error for this file.
    pub fn content_error(&self, msg: impl Into<String>) -> ReadError {
        ReadError::Content {
            path: self.path.clone(),
            msg: msg.into(),
        }
    }
}

/// The error of a file whose data is damaged behind an intact summary.
fn damaged(e: &str) -> String {
    format!("damaged data ({e}) — `emns recover` copies what is readable into a new file")
}

/// A number field of a JSON message (`null` → NaN), or an error naming the field.
pub fn field(v: &serde_json::Value, path: &str) -> Option<f64> {
    let mut cur = v;
    for part in path.split('.') {
        cur = match part.parse::<usize>() {
            Ok(i) => cur.get(i)?,
            Err(_) => cur.get(part)?,
        };
    }
    if cur.is_null() {
        return Some(f64::NAN);
    }
    cur.as_f64()
        .or_else(|| cur.as_bool().map(|b| f64::from(u8::from(b))))
}

/// A numeric array field of a JSON message (`null` entries → NaN), if present.
pub fn numbers(v: &serde_json::Value, key: &str) -> Option<Vec<f64>> {
    v.get(key)?
        .as_array()
        .map(|a| a.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect())
}

/// Every record of an MCAP file in order, chunks unpacked, read from `src` as the `mcap`
/// crate's sans-io reader asks (one chunk in memory at a time), bounded by
/// [`RECORD_LENGTH_LIMIT`] and with chunk CRCs checked before a chunk is unpacked (so a
/// corrupt chunk header can neither make it allocate what it says nor feed garbage on).
struct BoundedRecords<R: Read> {
    src: R,
    reader: mcap::sans_io::LinearReader,
}

impl<R: Read> BoundedRecords<R> {
    /// `src` is positioned after the magic (the reader is told to skip it).
    fn new(src: R) -> BoundedRecords<R> {
        BoundedRecords {
            src,
            reader: mcap::sans_io::LinearReader::new_with_options(
                mcap::sans_io::LinearReaderOptions::default()
                    .with_skip_start_magic(true)
                    .with_skip_end_magic(true)
                    .with_prevalidate_chunk_crcs(true)
                    .with_record_length_limit(RECORD_LENGTH_LIMIT),
            ),
        }
    }
}

/// The records [`Log::read_any`] keeps; the others (indexes, statistics, the summary) are
/// skipped unparsed.
const KEPT_RECORDS: [u8; 6] = [
    mcap::records::op::FOOTER,
    mcap::records::op::SCHEMA,
    mcap::records::op::CHANNEL,
    mcap::records::op::MESSAGE,
    mcap::records::op::ATTACHMENT,
    mcap::records::op::METADATA,
];

impl<R: Read> Iterator for BoundedRecords<R> {
    type Item = Result<Record<'static>, String>;

    fn next(&mut self) -> Option<Self::Item> {
        while let Some(event) = self.reader.next_event() {
            match event {
                Ok(mcap::sans_io::LinearReadEvent::ReadRequest(need)) => {
                    let buf = self.reader.insert(need);
                    // fill as much of the request as the file has (0 at its end)
                    let mut got = 0;
                    while got < buf.len() {
                        match self.src.read(&mut buf[got..]) {
                            Ok(0) => break,
                            Ok(n) => got += n,
                            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                            Err(e) => return Some(Err(format!("cannot read: {e}"))),
                        }
                    }
                    self.reader.notify_read(got);
                }
                Ok(mcap::sans_io::LinearReadEvent::Record { data, opcode }) => {
                    if !KEPT_RECORDS.contains(&opcode) {
                        continue;
                    }
                    if !super::fields::prefixes_fit(opcode, data) {
                        return Some(Err(format!(
                            "a record (opcode {opcode:#04x}, {} bytes) has a field longer than the record",
                            data.len()
                        )));
                    }
                    return Some(
                        mcap::parse_record(opcode, data)
                            .map(|r| r.into_owned())
                            .map_err(|e| e.to_string()),
                    );
                }
                Err(e) => return Some(Err(e.to_string())),
            }
        }
        None
    }
}
