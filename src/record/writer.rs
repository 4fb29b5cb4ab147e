//! The MCAP writer thread (ARCHITECTURE §9). The tick hands its [`TickSample`] to the
//! [`Recorder`] sink, which encodes the used part into a preallocated single-producer ring
//! ([`super::ring`]): the tick never blocks and never allocates; a full ring drops the
//! sample and counts the drop (real time). In lockstep the sink waits instead
//! (`block_when_full`), so a simulated run is recorded completely and deterministically.
//! Events (rare, allocating) travel on a bounded channel, tagged with the index of the
//! next tick, and the writer interleaves them with the ticks by that tag — the file's
//! message order does not depend on thread timing.
//!
//! The writer thread turns samples into messages (one per channel per tick; JSON or
//! protobuf, [`super::encode`]), writes
//! zstd chunks of about 128 KiB and closes the open chunk at least once per second of
//! wall time, so a crash loses at most about a second. Metadata and attachments are
//! written before the first message and after the last one (an MCAP metadata write
//! closes the open chunk), never in between.

use super::channels as table;
use super::encode::{Buffers, Encoding};
use super::proto;
use super::schema as sch;
use crate::runtime::sample::{EventKind, RecordSink, RunEvent, TickSample};
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TryRecvError};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Target uncompressed chunk size (bytes).
pub const CHUNK_BYTES: u64 = 128 * 1024;
/// Longest time an open chunk stays unflushed (wall time).
pub const FLUSH_EVERY: Duration = Duration::from_millis(500);
/// Capacity of the sample ring (≈ 0.9 KB each for 2 agents × 8 coils, preallocated; 2.5 s
/// at 200 Hz).
pub const QUEUE_SAMPLES: usize = 512;
/// Capacity of the event channel.
pub const QUEUE_EVENTS: usize = 1024;
/// The writer's polling interval when the queue is empty.
pub const POLL: Duration = Duration::from_millis(10);
/// Every this many ticks a periodic `/safety` state message is written.
pub const SAFETY_EVERY_TICKS: u64 = 20;

/// Errors of the recorder.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The output could not be created or written.
    #[error("{path}: cannot write the recording: {msg}")]
    Io { path: PathBuf, msg: String },
    /// The writer thread failed.
    #[error("{path}: the recorder failed: {msg}")]
    Writer { path: PathBuf, msg: String },
}

/// What goes into a recording besides the samples.
#[derive(Clone, Debug, Default)]
pub struct RecordingSpec {
    /// Output file.
    pub path: PathBuf,
    /// Agent names in setup order.
    pub agent_names: Vec<String>,
    /// Coils.
    pub n_coils: usize,
    /// Metadata records (name → key/value) written before the first message.
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    /// Attachments (name, media type, bytes) written before the first message.
    pub attachments: Vec<(String, String, Vec<u8>)>,
    /// Block the tick when the queue is full (lockstep) instead of dropping (real time).
    pub block_when_full: bool,
    /// Start a new file when the present one reaches a size or a duration.
    pub split: Split,
    /// Message encoding of every channel.
    pub encoding: Encoding,
    /// The scene channels (`/scene/transforms`, `/scene/entities`) of this geometry at this
    /// rate (Hz); `None`: none.
    pub scene: Option<(super::scene::SceneGeometry, f64)>,
    /// Publish every message to this live Foxglove server as well.
    pub live: Option<Arc<super::live::LiveServer>>,
    /// Write no file: only the live server gets the messages (`--foxglove` without
    /// `--record`).
    pub live_only: bool,
}

/// When a long recording starts a new file (as rosbag2's size and duration limits do).
/// With either limit set, the files are `STEM_000.mcap`, `STEM_001.mcap`, … next to the
/// given path; each is a valid MCAP on its own with the start metadata, the attachments and
/// an `emns.split` record (run id, part number) repeated; `emns.end` goes in the last one.
/// A split happens between ticks, at the first tick past a limit (so a file is at most one
/// tick's messages past the size, plus the chunk the writer has open).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Split {
    /// Start a new file at this many bytes written.
    pub max_bytes: Option<u64>,
    /// Start a new file after this much log time (s) in the present one.
    pub max_s: Option<f64>,
}

impl Split {
    /// Whether any limit is set.
    pub fn active(&self) -> bool {
        self.max_bytes.is_some() || self.max_s.is_some()
    }
}

enum Item {
    /// An event and the index of the tick it precedes.
    Event(RunEvent, u64),
    Finish(Vec<(String, BTreeMap<String, String>)>),
}

/// The tick-side sink.
pub struct Recorder {
    ring: Arc<super::ring::Ring>,
    tx: SyncSender<Item>,
    dropped: Arc<AtomicU64>,
    block: bool,
    next_tick: u64,
}

impl RecordSink for Recorder {
    fn tick(&mut self, s: &TickSample) {
        self.next_tick = s.tick + 1;
        if self.ring.push(s) {
            return;
        }
        if self.block {
            // lockstep: wait for the writer (deterministic, complete recordings)
            while !self.ring.push(s) {
                std::thread::sleep(Duration::from_micros(100));
            }
        } else {
            self.dropped.fetch_add(1, Ordering::Relaxed);
        }
    }

    fn event(&mut self, e: RunEvent) {
        let item = Item::Event(e, self.next_tick);
        // lockstep waits for room; in real time events are sent from the runtime thread
        // (host calls run there), which must not block: a full channel drops and counts
        let sent = if self.block {
            self.tx.send(item).is_ok()
        } else {
            self.tx.try_send(item).is_ok()
        };
        if !sent {
            self.dropped.fetch_add(1, Ordering::Relaxed);
        }
    }
}

/// What the writer wrote.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WriteSummary {
    /// Ticks recorded.
    pub ticks: u64,
    /// Messages written.
    pub messages: u64,
    /// Samples dropped because the queue was full.
    pub dropped: u64,
    /// Output file (the first part of a split recording).
    pub path: PathBuf,
    /// Every file written, in order (one unless the recording was split).
    pub parts: Vec<PathBuf>,
}

/// The owner's side of a recording: finish it at the end of the run.
pub struct Recording {
    tx: SyncSender<Item>,
    thread: Option<std::thread::JoinHandle<Result<WriteSummary, String>>>,
    dropped: Arc<AtomicU64>,
    path: PathBuf,
}

impl Recording {
    /// Create the file, write the header, metadata and attachments, and start the writer
    /// thread. Returns the owner handle and the sink for the runtime.
    pub fn start(spec: RecordingSpec) -> Result<(Recording, Recorder), RecordError> {
        let io = |e: &dyn std::fmt::Display| RecordError::Io {
            path: spec.path.clone(),
            msg: e.to_string(),
        };
        if spec.agent_names.len() > crate::runtime::sample::SAMPLE_MAX_AGENTS {
            return Err(RecordError::Io {
                path: spec.path.clone(),
                msg: format!(
                    "{} agents: recordings hold up to {} agents per run",
                    spec.agent_names.len(),
                    crate::runtime::sample::SAMPLE_MAX_AGENTS
                ),
            });
        }
        let parts = Parts::new(&spec);
        let first = parts.path(0);
        let file = if !spec.live_only {
            Some(
                create_with_provenance(
                    &first,
                    &format!("emns {}", env!("CARGO_PKG_VERSION")),
                    &parts.metadata(0),
                    &spec.attachments,
                )
                .map_err(|e| RecordError::Io {
                    path: first.clone(),
                    msg: e.to_string(),
                })?,
            )
        } else {
            None
        };
        let mut w = Out {
            file,
            live: spec.live.clone(),
        };
        let channels = Channels::add(
            &mut w,
            &spec.agent_names,
            spec.encoding,
            spec.scene.is_some(),
        )
        .map_err(|e| io(&e))?;
        w.flush().map_err(|e| io(&e))?;
        let scene = spec
            .scene
            .clone()
            .map(|(g, hz)| super::scene::SceneEncoder::new(g, hz));
        let (tx, rx) = sync_channel::<Item>(QUEUE_EVENTS);
        let ring = Arc::new(super::ring::Ring::new(
            QUEUE_SAMPLES,
            spec.agent_names.len(),
            spec.n_coils,
        ));
        let dropped = Arc::new(AtomicU64::new(0));
        let d2 = dropped.clone();
        let r2 = ring.clone();
        let thread = std::thread::Builder::new()
            .name("emns-recorder".into())
            .spawn(move || write_loop(w, channels, scene, r2, rx, d2, parts))
            .map_err(|e| io(&e))?;
        Ok((
            Recording {
                tx: tx.clone(),
                thread: Some(thread),
                dropped: dropped.clone(),
                path: spec.path.clone(),
            },
            Recorder {
                ring,
                tx,
                dropped,
                block: spec.block_when_full,
                next_tick: 0,
            },
        ))
    }

    /// Samples dropped so far.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }

    /// The dropped-sample counter itself (for the live view).
    pub fn dropped_counter(&self) -> Arc<AtomicU64> {
        self.dropped.clone()
    }

    /// Write the closing metadata after every queued message, finish the file (summary,
    /// footer) and stop the writer thread.
    pub fn finish(
        mut self,
        end_metadata: Vec<(String, BTreeMap<String, String>)>,
    ) -> Result<WriteSummary, RecordError> {
        let _ = self.tx.send(Item::Finish(end_metadata));
        self.join()
    }

    fn join(&mut self) -> Result<WriteSummary, RecordError> {
        let Some(t) = self.thread.take() else {
            return Err(RecordError::Writer {
                path: self.path.clone(),
                msg: "already finished".into(),
            });
        };
        match t.join() {
            Ok(Ok(s)) => Ok(s),
            Ok(Err(msg)) => Err(RecordError::Writer {
                path: self.path.clone(),
                msg,
            }),
            Err(_) => Err(RecordError::Writer {
                path: self.path.clone(),
                msg: "the writer thread panicked".into(),
            }),
        }
    }
}

impl Drop for Recording {
    /// A recording dropped without `finish` (an early error) is still finalized.
    fn drop(&mut self) {
        if self.thread.is_some() {
            let _ = self.tx.send(Item::Finish(Vec::new()));
            let _ = self.join();
        }
    }
}

/// An MCAP writer on a file.
pub type McapWriter = mcap::Writer<BufWriter<std::fs::File>>;

/// Create an MCAP file (zstd chunks of [`CHUNK_BYTES`]) and write its metadata records and
/// attachments first, so they never split a chunk of messages.
pub fn create_with_provenance(
    path: &Path,
    library: &str,
    metadata: &[(String, BTreeMap<String, String>)],
    attachments: &[(String, String, Vec<u8>)],
) -> Result<McapWriter, String> {
    let file = std::fs::File::create(path).map_err(|e| e.to_string())?;
    let mut w = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .chunk_size(Some(CHUNK_BYTES))
        .profile("")
        .library(library)
        .create(BufWriter::new(file))
        .map_err(|e| e.to_string())?;
    for (name, map) in metadata {
        w.write_metadata(&mcap::records::Metadata {
            name: name.clone(),
            metadata: map.clone(),
        })
        .map_err(|e| e.to_string())?;
    }
    for (name, media, data) in attachments {
        w.attach(&mcap::Attachment {
            log_time: 0,
            create_time: 0,
            name: name.clone(),
            media_type: media.clone(),
            data: std::borrow::Cow::Borrowed(data),
        })
        .map_err(|e| e.to_string())?;
    }
    Ok(w)
}

/// Where the writer's messages go: the file (unless live only) and the live server.
struct Out {
    file: Option<McapWriter>,
    live: Option<Arc<super::live::LiveServer>>,
}

impl Out {
    fn flush(&mut self) -> mcap::McapResult<()> {
        match &mut self.file {
            Some(w) => w.flush(),
            None => Ok(()),
        }
    }

    /// Register a schema and a channel on both outputs.
    fn channel(
        &mut self,
        topic: &str,
        message_encoding: &str,
        schema: (&str, &str, &[u8]),
    ) -> mcap::McapResult<Chan> {
        let (name, enc, data) = schema;
        let id = match &mut self.file {
            Some(w) => {
                let sid = w.add_schema(name, enc, data)?;
                w.add_channel(sid, topic, message_encoding, &BTreeMap::new())?
            }
            None => 0,
        };
        let live = match &self.live {
            Some(l) => Some(
                l.channel(topic, message_encoding, schema)
                    .map_err(|e| mcap::McapError::Io(std::io::Error::other(e)))?,
            ),
            None => None,
        };
        Ok(Chan {
            id,
            live,
            seq: 0,
            bytes: 0,
        })
    }
}

struct Chan {
    id: u16,
    /// The channel's index on the live server.
    live: Option<usize>,
    seq: u32,
    /// Message payload written on this channel (bytes, before compression).
    bytes: u64,
}

/// The files of a recording: one, or the parts of a split one, with what each repeats.
struct Parts {
    base: PathBuf,
    split: Split,
    metadata: Vec<(String, BTreeMap<String, String>)>,
    attachments: Vec<(String, String, Vec<u8>)>,
    agent_names: Vec<String>,
    run_id: String,
    encoding: Encoding,
}

impl Parts {
    fn new(spec: &RecordingSpec) -> Parts {
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        let seed = format!("{now}-{}-{}", std::process::id(), spec.path.display());
        Parts {
            base: spec.path.clone(),
            split: spec.split,
            metadata: spec.metadata.clone(),
            attachments: spec.attachments.clone(),
            agent_names: spec.agent_names.clone(),
            run_id: super::meta::fnv1a64(seed.as_bytes()),
            encoding: spec.encoding,
        }
    }

    fn path(&self, k: usize) -> PathBuf {
        if self.split.active() {
            super::split::part_path(&self.base, k)
        } else {
            self.base.clone()
        }
    }

    /// The start metadata of part `k` (with its `emns.split` record when split).
    fn metadata(&self, k: usize) -> Vec<(String, BTreeMap<String, String>)> {
        let mut m = self.metadata.clone();
        if self.split.active() {
            let mut rec = BTreeMap::new();
            rec.insert("run_id".to_string(), self.run_id.clone());
            rec.insert("part".to_string(), k.to_string());
            if let Some(b) = self.split.max_bytes {
                rec.insert("max_bytes".to_string(), b.to_string());
            }
            if let Some(t) = self.split.max_s {
                rec.insert("max_s".to_string(), t.to_string());
            }
            m.push((super::split::SPLIT_META.to_string(), rec));
        }
        m
    }

    /// Close `w` and open part `k`, with the same channels (same ids) continuing their
    /// sequence numbers.
    fn next(&self, w: &mut Out, ch: &mut Channels, k: usize) -> Result<(), String> {
        if let Some(mut old) = w.file.take() {
            old.finish().map_err(|e| e.to_string())?;
        }
        let path = self.path(k);
        w.file = Some(
            create_with_provenance(
                &path,
                &format!("emns {}", env!("CARGO_PKG_VERSION")),
                &self.metadata(k),
                &self.attachments,
            )
            .map_err(|e| format!("{}: {e}", path.display()))?,
        );
        let fresh = Channels::add(w, &self.agent_names, self.encoding, !ch.scene.is_empty())
            .map_err(|e| e.to_string())?;
        ch.continue_as(fresh);
        Ok(())
    }
}

struct Channels {
    state: Vec<Chan>,
    setpoint: Vec<Chan>,
    control: Vec<Chan>,
    command: Chan,
    measured: Chan,
    allocation: Chan,
    safety: Chan,
    lp: Chan,
    log: Chan,
    events: Chan,
    /// `/scene/transforms`, `/scene/entities` (empty: no scene).
    scene: Vec<Chan>,
}

impl Channels {
    /// Take the channel ids of `fresh` (a new file's), keeping the sequence numbers.
    fn continue_as(&mut self, mut fresh: Channels) {
        let pairs = self
            .state
            .iter()
            .chain(&self.setpoint)
            .chain(&self.control)
            .chain([
                &self.command,
                &self.measured,
                &self.allocation,
                &self.safety,
                &self.lp,
                &self.log,
                &self.events,
            ])
            .chain(&self.scene)
            .map(|c| c.seq)
            .collect::<Vec<u32>>();
        let news = fresh
            .state
            .iter_mut()
            .chain(fresh.setpoint.iter_mut())
            .chain(fresh.control.iter_mut())
            .chain([
                &mut fresh.command,
                &mut fresh.measured,
                &mut fresh.allocation,
                &mut fresh.safety,
                &mut fresh.lp,
                &mut fresh.log,
                &mut fresh.events,
            ])
            .chain(fresh.scene.iter_mut());
        for (c, seq) in news.zip(pairs) {
            c.seq = seq;
        }
        *self = fresh;
    }

    fn add(
        w: &mut Out,
        agents: &[String],
        enc: Encoding,
        scene: bool,
    ) -> mcap::McapResult<Channels> {
        let descriptors = match enc {
            Encoding::Json => Vec::new(),
            Encoding::Protobuf => proto::descriptor_set(),
        };
        // every channel of the table, in its order: the agents' (state, setpoint, control
        // per agent), then the run's
        let mut opened = Vec::new();
        let per_agent = table::CHANNELS
            .iter()
            .filter(|c| matches!(c.topic, table::Topic::Agent(_)));
        let agent_channels: Vec<_> = agents
            .iter()
            .flat_map(|a| per_agent.clone().map(move |c| (c.topic_of(a), c.msg)))
            .collect();
        let run_channels = table::CHANNELS.iter().filter_map(|c| match c.topic {
            table::Topic::Run(t) => Some((t.to_string(), c.msg)),
            table::Topic::Agent(_) => None,
        });
        for (topic, def) in agent_channels.into_iter().chain(run_channels) {
            let name = def.full_name;
            let json;
            // the JSON schema's title is the protobuf message's full name
            let data: &[u8] = match enc {
                Encoding::Json => {
                    json = serde_json::to_vec(&sch::json_schema(def)).unwrap_or_default();
                    &json
                }
                Encoding::Protobuf => &descriptors,
            };
            let chan = w.channel(
                &topic,
                enc.message_encoding(),
                (name, enc.schema_encoding(), data),
            )?;
            opened.push((topic, chan));
        }
        let mut scene_channels = Vec::new();
        if scene {
            for c in &table::SCENE_CHANNELS {
                let schema = (c.schema)();
                scene_channels.push(w.channel(
                    c.topic,
                    &schema.encoding,
                    (&schema.name, &schema.encoding, &schema.data),
                )?);
            }
        }
        let mut take = |topic: &str| {
            let k = opened.iter().position(|(t, _)| t == topic);
            k.map(|k| opened.swap_remove(k).1).ok_or_else(|| {
                let msg = format!("the channel table has no channel `{topic}`");
                mcap::McapError::Io(std::io::Error::other(msg))
            })
        };
        let mut state = Vec::new();
        let mut setpoint = Vec::new();
        let mut control = Vec::new();
        for a in agents {
            state.push(take(&sch::agent_state(a))?);
            setpoint.push(take(&sch::agent_setpoint(a))?);
            control.push(take(&sch::agent_control(a))?);
        }
        Ok(Channels {
            state,
            setpoint,
            control,
            command: take(sch::COILS_COMMAND)?,
            measured: take(sch::COILS_MEASURED)?,
            allocation: take(sch::ALLOCATION)?,
            safety: take(sch::SAFETY)?,
            lp: take(sch::LOOP)?,
            log: take(sch::SCRIPT_LOG)?,
            events: take(sch::EVENTS)?,
            scene: scene_channels,
        })
    }
}

fn put(w: &mut Out, c: &mut Chan, t_s: f64, data: &[u8]) -> mcap::McapResult<()> {
    let ns = (t_s.max(0.0) * 1e9).round() as u64;
    c.seq = c.seq.wrapping_add(1);
    c.bytes += data.len() as u64;
    if let (Some(l), Some(k)) = (&w.live, c.live) {
        l.publish(k, ns, data);
    }
    match &mut w.file {
        Some(f) => f.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: c.id,
                sequence: c.seq,
                log_time: ns,
                publish_time: ns,
            },
            data,
        ),
        None => Ok(()),
    }
}

/// The scene frame of `s`, when one is due: both scene channels, and the live clock.
fn write_scene(
    w: &mut Out,
    ch: &mut Channels,
    scene: &mut super::scene::SceneEncoder,
    s: &TickSample,
    buf: &mut Vec<u8>,
) -> mcap::McapResult<u64> {
    use foxglove::Encode;
    let Some(f) = scene.frame(s) else {
        return Ok(0);
    };
    let [tf, ent] = ch.scene.as_mut_slice() else {
        return Ok(0);
    };
    let enc = |e: <foxglove::messages::SceneUpdate as Encode>::Error| {
        mcap::McapError::Io(std::io::Error::other(e.to_string()))
    };
    buf.clear();
    f.transforms.encode(buf).map_err(enc)?;
    put(w, tf, s.t_s, buf)?;
    let mut n = 1;
    if let Some(e) = &f.entities {
        buf.clear();
        e.encode(buf).map_err(enc)?;
        put(w, ent, s.t_s, buf)?;
        n += 1;
    }
    if let Some(l) = &w.live {
        l.time((s.t_s.max(0.0) * 1e9).round() as u64);
    }
    Ok(n)
}

fn write_tick(
    w: &mut Out,
    ch: &mut Channels,
    s: &TickSample,
    buf: &mut Buffers,
) -> mcap::McapResult<u64> {
    let t = s.t_s;
    let ang = ["alpha", "beta", "phi", "theta"];
    let paradigm = if s.field_paradigm { "field" } else { "torque" };
    for k in 0..s.n_agents.min(ch.state.len()) {
        let a = &s.agents[k];
        buf.message(&table::AGENT_STATE)
            .time("timestamp", t)
            .num("t_s", t)
            .named("true_rad", &ang, &a.true_rad)
            .named("measured_rad", &ang, &a.meas_rad)
            .named("rate_rad_s", &ang, &a.rate_rad_s)
            .named("magnet_m", &["x", "y", "z"], &a.magnet_m)
            .bool("released", a.released)
            .bool("active", a.active)
            .end();
        put(w, &mut ch.state[k], t, buf.bytes())?;
        buf.message(&table::AGENT_SETPOINT)
            .time("timestamp", t)
            .num("t_s", t)
            .num("alpha", a.setpoint[0])
            .num("beta", a.setpoint[1])
            .num("alpha_rate", a.setpoint[2])
            .num("beta_rate", a.setpoint[3])
            .end();
        put(w, &mut ch.setpoint[k], t, buf.bytes())?;
        buf.message(&table::AGENT_CONTROL)
            .time("timestamp", t)
            .num("t_s", t)
            .str("paradigm", paradigm)
            .num("u_alpha", a.output[0])
            .num("u_beta", a.output[1])
            .num("integrator_alpha", a.integrator[0])
            .num("integrator_beta", a.integrator[1])
            .bool("integrator_on", a.integrator_on)
            .num("lever_m", a.lever_m)
            .num("moment_am2", a.moment_am2)
            .num("field_cmd_t", a.field_cmd_t)
            .end();
        put(w, &mut ch.control[k], t, buf.bytes())?;
    }
    let n = s.n_coils;
    buf.message(&table::COIL_CURRENTS)
        .time("timestamp", t)
        .num("t_s", t)
        .nums("currents_a", &s.cmd_a[..n])
        .end();
    put(w, &mut ch.command, t, buf.bytes())?;
    buf.message(&table::COIL_CURRENTS)
        .time("timestamp", t)
        .num("t_s", t)
        .nums("currents_a", &s.meas_a[..n])
        .end();
    put(w, &mut ch.measured, t, buf.bytes())?;
    let mut fields = [[0.0; 3]; crate::runtime::sample::SAMPLE_MAX_AGENTS];
    for (f, a) in fields.iter_mut().zip(&s.agents) {
        *f = a.field_t;
    }
    {
        let mut o = buf.message(&table::ALLOCATION);
        o.time("timestamp", t)
            .num("t_s", t)
            .str("strategy", s.strategy)
            .str("policy", s.policy)
            .bool("controlling", s.controlling)
            .nums("currents_a", &s.alloc_a[..n])
            .num("norm2_a", s.norm2_a)
            .num(
                "norm_inf_a",
                if s.controlling {
                    s.norm_inf_a
                } else {
                    f64::NAN
                },
            )
            .num("condition", s.condition)
            .nums("limits_a", &s.limits_a[..n])
            .bools("saturated", &s.saturated[..n])
            .bool("any_saturated", s.saturated[..n].iter().any(|&b| b))
            .bool("infeasible", s.infeasible)
            .str("shadow_strategy", s.shadow)
            .num("shadow_norm2_a", s.shadow_norm2_a)
            .rows3("field_t", &fields[..s.n_agents]);
        o.end();
    }
    put(w, &mut ch.allocation, t, buf.bytes())?;
    buf.message(&table::LOOP)
        .time("timestamp", t)
        .num("t_s", t)
        .int("tick", s.tick)
        .num("period_s", s.period_s)
        .num("jitter_s", s.jitter_s)
        .bool("overrun", s.overrun)
        .num("latency_s", s.latency_s)
        .end();
    put(w, &mut ch.lp, t, buf.bytes())?;
    let mut written = 4 + 3 * s.n_agents as u64;
    if s.tick.is_multiple_of(SAFETY_EVERY_TICKS) {
        buf.message(&table::SAFETY)
            .time("timestamp", t)
            .num("t_s", t)
            .str("state", s.safety_state.name())
            .num("thermal_max", s.thermal_max)
            .str("event", "")
            .nums("coil_temp_c", board_reading(&s.coil_temp_c[..n]))
            .nums("drive_temp_c", board_reading(&s.drive_temp_c[..n]))
            .end();
        put(w, &mut ch.safety, t, buf.bytes())?;
        written += 1;
    }
    Ok(written)
}

/// A board's temperature readings, or none when it reported none (the simulated rig).
fn board_reading(temps_c: &[f64]) -> &[f64] {
    if temps_c.iter().any(|t| t.is_finite()) {
        temps_c
    } else {
        &[]
    }
}

fn log_level(level: &str) -> u64 {
    match level {
        "debug" => 1,
        "warn" | "FAIL" => 3,
        "error" => 4,
        _ => 2,
    }
}

fn write_event(
    w: &mut Out,
    ch: &mut Channels,
    e: &RunEvent,
    last: (&str, f64, &TickSample),
    buf: &mut Buffers,
) -> mcap::McapResult<u64> {
    let (last_state, last_thermal, sample) = last;
    let coils = sample.n_coils;
    let t = e.t_s;
    let mut n = 0;
    let kind = match &e.kind {
        EventKind::Log { level, file, line } => {
            buf.message(&table::LOG)
                .time("timestamp", t)
                .int("level", log_level(level))
                .str("message", &e.text)
                .str("name", level)
                .str("file", file)
                .int("line", u64::from(*line))
                .end();
            put(w, &mut ch.log, t, buf.bytes())?;
            return Ok(1);
        }
        EventKind::Mark => "mark",
        EventKind::Release => "release",
        EventKind::Control => "control",
        EventKind::Param => {
            if let (Some(l), Some((k, v))) = (&w.live, e.text.split_once('=')) {
                l.param(k, v);
            }
            "param"
        }
        EventKind::Preflight => "preflight",
        EventKind::Expect { .. } => "expect",
        EventKind::Safety => {
            buf.message(&table::SAFETY)
                .time("timestamp", t)
                .num("t_s", t)
                .str("state", last_state)
                // the level of the last tick (a number, as the channel's schema says)
                .num("thermal_max", last_thermal)
                .str("event", &e.text)
                .nums("coil_temp_c", board_reading(&sample.coil_temp_c[..coils]))
                .nums("drive_temp_c", board_reading(&sample.drive_temp_c[..coils]))
                .end();
            put(w, &mut ch.safety, t, buf.bytes())?;
            n += 1;
            "safety"
        }
    };
    let mut o = buf.message(&table::EVENT);
    o.time("timestamp", t)
        .num("t_s", t)
        .str("kind", kind)
        .str("label", &e.text);
    if let EventKind::Expect { passed } = e.kind {
        o.bool("passed", passed);
    }
    o.end();
    put(w, &mut ch.events, t, buf.bytes())?;
    Ok(n + 1)
}

fn write_loop(
    mut w: Out,
    mut ch: Channels,
    mut scene: Option<super::scene::SceneEncoder>,
    ring: Arc<super::ring::Ring>,
    rx: Receiver<Item>,
    dropped: Arc<AtomicU64>,
    parts: Parts,
) -> Result<WriteSummary, String> {
    let mut buf = Buffers::new(parts.encoding);
    let mut sum = WriteSummary {
        path: parts.path(0),
        parts: vec![parts.path(0)],
        ..WriteSummary::default()
    };
    let mut part_start_t: Option<f64> = None;
    let mut ticks_in_part = 0u64;
    let mut last_flush = Instant::now();
    let mut last_state = "normal";
    let mut last_thermal = 0.0;
    let mut pending: std::collections::VecDeque<(u64, RunEvent)> = Default::default();
    let mut finish: Option<Vec<(String, BTreeMap<String, String>)>> = None;
    let mut closed = false;
    let mut sample = TickSample::default();
    let mut scene_buf = Vec::with_capacity(8192);
    let err = |e: mcap::McapError| e.to_string();
    loop {
        // observe the published ticks first, then take every event: an event sent before
        // one of those ticks is then already here, so tags order them exactly
        let limit = ring.published();
        loop {
            match rx.try_recv() {
                Ok(Item::Event(e, after)) => pending.push_back((after, e)),
                Ok(Item::Finish(m)) => finish = Some(m),
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => {
                    closed = true;
                    break;
                }
            }
        }
        let mut busy = false;
        while ring.pop(limit, &mut sample) {
            busy = true;
            if parts.split.active() && ticks_in_part > 0 && w.file.is_some() {
                let start = *part_start_t.get_or_insert(sample.t_s);
                let by_time = parts.split.max_s.is_some_and(|s| sample.t_s - start >= s);
                // the file's size on disk: checked every 50 ticks (a flush every 500 ms and
                // every closed chunk reach the disk)
                let by_size = ticks_in_part.is_multiple_of(50)
                    && parts.split.max_bytes.is_some_and(|b| {
                        std::fs::metadata(&sum.parts[sum.parts.len() - 1])
                            .is_ok_and(|m| m.len() >= b)
                    });
                if by_time || by_size {
                    parts.next(&mut w, &mut ch, sum.parts.len())?;
                    sum.parts.push(parts.path(sum.parts.len()));
                    part_start_t = Some(sample.t_s);
                    ticks_in_part = 0;
                }
            }
            while pending
                .front()
                .is_some_and(|(after, _)| *after <= sample.tick)
            {
                if let Some((_, e)) = pending.pop_front() {
                    sum.messages += write_event(
                        &mut w,
                        &mut ch,
                        &e,
                        (last_state, last_thermal, &sample),
                        &mut buf,
                    )
                    .map_err(err)?;
                }
            }
            part_start_t.get_or_insert(sample.t_s);
            sum.messages += write_tick(&mut w, &mut ch, &sample, &mut buf).map_err(err)?;
            if let Some(sc) = &mut scene {
                sum.messages +=
                    write_scene(&mut w, &mut ch, sc, &sample, &mut scene_buf).map_err(err)?;
            }
            sum.ticks += 1;
            ticks_in_part += 1;
            last_state = sample.safety_state.name();
            if sample.thermal_max.is_finite() {
                last_thermal = sample.thermal_max;
            }
        }
        if (finish.is_some() || closed) && ring.next_index() >= ring.published() {
            // the owner finishes after the last tick: nothing more can arrive
            for (_, e) in pending.drain(..) {
                sum.messages += write_event(
                    &mut w,
                    &mut ch,
                    &e,
                    (last_state, last_thermal, &sample),
                    &mut buf,
                )
                .map_err(err)?;
            }
            break;
        }
        if last_flush.elapsed() >= FLUSH_EVERY {
            w.flush().map_err(err)?;
            last_flush = Instant::now();
        }
        if !busy {
            // poll, never park: the tick's side stays a plain store into the ring
            std::thread::sleep(POLL);
        }
    }
    sum.dropped = dropped.load(Ordering::Relaxed);
    let Some(mut f) = w.file.take() else {
        // live only: no file to close
        sum.parts.clear();
        return Ok(sum);
    };
    for (name, mut map) in finish.unwrap_or_default() {
        if name == "emns.end" {
            map.insert("ticks_recorded".into(), sum.ticks.to_string());
            map.insert("samples_dropped".into(), sum.dropped.to_string());
        }
        f.write_metadata(&mcap::records::Metadata {
            name,
            metadata: map,
        })
        .map_err(err)?;
    }
    f.finish().map_err(err)?;
    Ok(sum)
}

/// Is `path` writable as a recording (its folder exists)?
pub fn check_output(path: &Path) -> Result<(), RecordError> {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() && !d.is_dir() => Err(RecordError::Io {
            path: path.to_path_buf(),
            msg: format!("the folder {} does not exist", d.display()),
        }),
        _ => Ok(()),
    }
}

/// Where a run's messages go besides the tick: the file's split and encoding, the scene
/// channels, the live server.
#[derive(Clone, Debug, Default)]
pub struct RunOutputs {
    /// The recording file (`None`: live only).
    pub path: Option<PathBuf>,
    /// Split the file.
    pub split: Split,
    /// Message encoding of the run's own channels.
    pub encoding: Encoding,
    /// The scene channels: geometry and rate (Hz).
    pub scene: Option<(super::scene::SceneGeometry, f64)>,
    /// The live Foxglove server.
    pub live: Option<Arc<super::live::LiveServer>>,
}

impl RunOutputs {
    /// Whether anything would be written or served.
    pub fn any(&self) -> bool {
        self.path.is_some() || self.live.is_some()
    }
}

/// Start recording a run: check the output, collect the metadata of `info`, write it and
/// start the writer thread (lockstep runs block instead of dropping samples).
pub fn start_run(
    out: &RunOutputs,
    info: &super::meta::RunInfo,
) -> Result<(Recording, Recorder), RecordError> {
    if let Some(p) = &out.path {
        check_output(p)?;
    }
    let (metadata, attachments) = super::meta::start_metadata(info);
    Recording::start(RecordingSpec {
        path: out.path.clone().unwrap_or_default(),
        agent_names: info.setup.agents.iter().map(|a| a.name.clone()).collect(),
        n_coils: info.setup.system.coils.len(),
        metadata,
        attachments,
        block_when_full: info.clock != "realtime",
        split: out.split,
        encoding: out.encoding,
        scene: out.scene.clone(),
        live: out.live.clone(),
        live_only: out.path.is_none(),
    })
}

/// What an encoding costs the writer thread ([`encoding_cost`], `emns bench`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EncodingCost {
    /// Wall time per tick of the writer's work: encoding, chunking, zstd, file writes (ns).
    pub ns_per_tick: f64,
    /// Message payload per tick before compression (bytes).
    pub message_bytes_per_tick: f64,
    /// File size per tick (bytes, zstd chunks and indexes included).
    pub file_bytes_per_tick: f64,
}

/// Write `samples` to `path` as the recorder's thread does (same channels, chunk size and
/// compression) in `encoding`, and measure what it cost.
pub fn encoding_cost(
    path: &Path,
    encoding: Encoding,
    agent_names: &[String],
    samples: &[TickSample],
) -> Result<EncodingCost, String> {
    let ticks = samples.len().max(1) as f64;
    let mut w = Out {
        file: Some(create_with_provenance(path, "emns bench", &[], &[])?),
        live: None,
    };
    let mut ch = Channels::add(&mut w, agent_names, encoding, false).map_err(|e| e.to_string())?;
    let mut buf = Buffers::new(encoding);
    let t0 = Instant::now();
    for s in samples {
        write_tick(&mut w, &mut ch, s, &mut buf).map_err(|e| e.to_string())?;
    }
    if let Some(mut f) = w.file.take() {
        f.finish().map_err(|e| e.to_string())?;
    }
    let ns_per_tick = t0.elapsed().as_nanos() as f64 / ticks;
    let file_bytes = std::fs::metadata(path).map_err(|e| e.to_string())?.len();
    let message_bytes: u64 = ch
        .state
        .iter()
        .chain(&ch.setpoint)
        .chain(&ch.control)
        .chain([
            &ch.command,
            &ch.measured,
            &ch.allocation,
            &ch.safety,
            &ch.lp,
        ])
        .map(|c| c.bytes)
        .sum();
    Ok(EncodingCost {
        ns_per_tick,
        message_bytes_per_tick: message_bytes as f64 / ticks,
        file_bytes_per_tick: file_bytes as f64 / ticks,
    })
}
