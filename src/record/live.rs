//! The live Foxglove server (`--foxglove [ADDR:]PORT`, ARCHITECTURE §9): a Foxglove
//! WebSocket server (the Foxglove SDK, subprotocol `foxglove.sdk.v1`, no TLS, loopback
//! unless an address is given) that advertises a run's channels — the recording's, with the
//! same topics, schemas and encoding, and the scene's — and publishes what the recorder's
//! writer thread encodes. It is fed from the recorder's path (tick → ring → writer thread,
//! [`super::writer`]): nothing here runs in the tick.
//!
//! Invariants: the writer never waits on the server — each message is copied into a bounded
//! hand-off queue ([`HANDOFF_MESSAGES`]) with `try_send`, and a full queue drops the message
//! and counts it ([`LiveStats::dropped`]); a publisher thread hands the queue to the SDK,
//! which keeps a bounded backlog per client ([`CLIENT_BACKLOG`]) and drops a slow client's
//! oldest messages (it does not report how many). A client that vanishes is the SDK's
//! business; a run never stalls on one. The server's clock follows the run's time
//! (`Time` capability: message log times are run time, as in the recording).

use foxglove::websocket::Capability;
use foxglove::{Context, RawChannel, Schema, WebSocketServer, WebSocketServerHandle};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};

/// Messages the writer may hand over before the publisher takes them (≈ 1 s of a 2-agent run).
pub const HANDOFF_MESSAGES: usize = 4096;
/// Messages the SDK queues per client before it drops that client's oldest.
pub const CLIENT_BACKLOG: usize = 4096;
/// The default address: loopback only.
pub const DEFAULT_HOST: &str = "127.0.0.1";

/// Errors of the server.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    /// The address is not `PORT` or `ADDR:PORT`.
    #[error("--foxglove {0}: give PORT or ADDR:PORT (e.g. --foxglove 8765, or 0.0.0.0:8765 to serve other machines)")]
    Address(String),
    /// The server could not start.
    #[error("--foxglove {addr}: the Foxglove server could not start: {msg}")]
    Start { addr: String, msg: String },
}

/// `PORT` or `ADDR:PORT` → (host, port); port 0 picks a free one.
pub fn parse_addr(s: &str) -> Result<(String, u16), LiveError> {
    let (host, port) = match s.rsplit_once(':') {
        Some((h, p)) if !h.is_empty() => (h.trim_matches(['[', ']']).to_string(), p),
        Some((_, p)) => (DEFAULT_HOST.to_string(), p),
        None => (DEFAULT_HOST.to_string(), s),
    };
    let port = port
        .parse::<u16>()
        .map_err(|_| LiveError::Address(s.to_string()))?;
    Ok((host, port))
}

/// What a server offers besides the channels.
#[derive(Default)]
pub struct ServeOptions {
    /// A recording's playback: its time range (ns) and the listener of the clients' play,
    /// pause, seek and speed requests (the `PlaybackControl` capability).
    pub playback: Option<((u64, u64), Arc<dyn foxglove::websocket::ServerListener>)>,
    /// The operator's actions as services (`--foxglove-control`); `None`: read-only.
    pub control: Option<super::live_control::RunControls>,
}

/// What the server did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LiveStats {
    /// Messages handed to the SDK.
    pub published: u64,
    /// Messages dropped because the hand-off queue was full (the server behind the run).
    pub dropped: u64,
    /// Clients connected at the end.
    pub clients: usize,
}

enum Hand {
    Msg {
        chan: usize,
        log_time_ns: u64,
        data: Vec<u8>,
    },
    Time(u64),
    State(foxglove::websocket::PlaybackState),
    Param(foxglove::websocket::Parameter),
}

/// A running Foxglove server.
pub struct LiveServer {
    ctx: Arc<Context>,
    handle: Mutex<Option<WebSocketServerHandle>>,
    port: u16,
    host: String,
    channels: Mutex<Vec<Arc<RawChannel>>>,
    tx: SyncSender<Hand>,
    published: Arc<AtomicU64>,
    /// The run's parameters (read-only for the clients).
    params: Arc<super::live_control::Params>,
    /// Messages handed over and not yet published.
    pending: Arc<AtomicU64>,
    dropped: AtomicU64,
    publisher: Mutex<Option<std::thread::JoinHandle<()>>>,
    _runtime: tokio::runtime::Runtime,
}

impl std::fmt::Debug for LiveServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveServer")
            .field("url", &self.url())
            .finish()
    }
}

impl LiveServer {
    /// Start a server on `addr` (`PORT` or `ADDR:PORT`) named `name` (the run: script or
    /// setup), before the run opens (its threads start before any real-time loop does).
    pub fn start(addr: &str, name: &str) -> Result<Arc<LiveServer>, LiveError> {
        LiveServer::start_with(addr, name, ServeOptions::default())
    }

    /// [`LiveServer::start`] with a recording's playback controls or the operator's
    /// services ([`ServeOptions`]).
    pub fn start_with(
        addr: &str,
        name: &str,
        opts: ServeOptions,
    ) -> Result<Arc<LiveServer>, LiveError> {
        let (host, port) = parse_addr(addr)?;
        let fail = |msg: String| LiveError::Start {
            addr: addr.to_string(),
            msg,
        };
        // one worker thread: the server is small next to the run it shows
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .thread_name("emns-foxglove")
            .enable_all()
            .build()
            .map_err(|e| fail(e.to_string()))?;
        let ctx = Context::new();
        let mut info = std::collections::HashMap::new();
        info.insert(
            "emns_version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        );
        info.insert("run".to_string(), name.to_string());
        let params = Arc::new(super::live_control::Params::default());
        let mut server = WebSocketServer::new()
            .name(format!("emns {name}"))
            .bind(host.clone(), port)
            .context(&ctx)
            .server_info(info)
            .message_backlog_size(CLIENT_BACKLOG)
            .parameter_handler(params.clone())
            .tokio_runtime(runtime.handle());
        let mut caps = vec![Capability::Time];
        if let Some(c) = &opts.control {
            caps.push(Capability::Services);
            server = server
                .services(super::live_control::services(c))
                .supported_encodings(["json"]);
        }
        server = match opts.playback {
            Some(((t0, t1), listener)) => {
                caps.push(Capability::PlaybackControl);
                server.playback_time_range(t0, t1).listener(listener)
            }
            None => server,
        };
        server = server.capabilities(caps);
        let handle = server.start_blocking().map_err(|e| fail(e.to_string()))?;
        let port = handle.port();
        let (tx, rx) = sync_channel::<Hand>(HANDOFF_MESSAGES);
        let published = Arc::new(AtomicU64::new(0));
        let pending = Arc::new(AtomicU64::new(0));
        let server = Arc::new(LiveServer {
            ctx,
            handle: Mutex::new(Some(handle)),
            port,
            host,
            channels: Mutex::new(Vec::new()),
            tx,
            published: published.clone(),
            params,
            pending: pending.clone(),
            dropped: AtomicU64::new(0),
            publisher: Mutex::new(None),
            _runtime: runtime,
        });
        let weak = Arc::downgrade(&server);
        let t = std::thread::Builder::new()
            .name("emns-foxglove-pub".into())
            .spawn(move || publish_loop(rx, weak, published, pending))
            .map_err(|e| fail(e.to_string()))?;
        if let Ok(mut p) = server.publisher.lock() {
            *p = Some(t);
        }
        Ok(server)
    }

    /// The port it listens on.
    pub fn port(&self) -> u16 {
        self.port
    }

    /// `ws://HOST:PORT`.
    pub fn url(&self) -> String {
        format!("ws://{}:{}", self.host, self.port)
    }

    /// Advertise a channel (`topic`, message encoding, schema name, schema encoding and
    /// data); returns its index for [`LiveServer::publish`]. A channel of the same topic
    /// advertised before (a new part of a split recording) is reused.
    pub fn channel(
        &self,
        topic: &str,
        message_encoding: &str,
        schema: (&str, &str, &[u8]),
    ) -> Result<usize, String> {
        let mut chans = self.channels.lock().map_err(|_| "poisoned".to_string())?;
        if let Some(k) = chans.iter().position(|c| c.topic() == topic) {
            return Ok(k);
        }
        let (name, enc, data) = schema;
        let ch = self
            .ctx
            .channel_builder(topic)
            .message_encoding(message_encoding)
            .schema(Schema::new(name, enc, data.to_vec()))
            .metadata(BTreeMap::new())
            .build_raw()
            .map_err(|e| format!("{topic}: {e}"))?;
        chans.push(ch);
        Ok(chans.len() - 1)
    }

    /// Hand one message over (never blocks; a full hand-off queue drops and counts it).
    pub fn publish(&self, chan: usize, log_time_ns: u64, data: &[u8]) {
        let m = Hand::Msg {
            chan,
            log_time_ns,
            data: data.to_vec(),
        };
        self.pending.fetch_add(1, Ordering::Relaxed);
        if let Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) = self.tx.try_send(m) {
            self.pending.fetch_sub(1, Ordering::Relaxed);
            self.dropped.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// Tell the clients the run's time (ns).
    pub fn time(&self, t_ns: u64) {
        let _ = self.tx.try_send(Hand::Time(t_ns));
    }

    /// A run parameter's value (from a `param` event): kept for the clients' requests and
    /// sent to those subscribed to parameter updates.
    pub fn param(&self, name: &str, value: &str) {
        let p = self.params.set(name, value);
        let _ = self.tx.try_send(Hand::Param(p));
    }

    /// Tell the clients the playback's state (after what was handed over so far).
    pub fn playback_state(&self, state: foxglove::websocket::PlaybackState) {
        let _ = self.tx.try_send(Hand::State(state));
    }

    /// Clients connected now.
    pub fn clients(&self) -> usize {
        self.handle
            .lock()
            .ok()
            .and_then(|h| h.as_ref().map(WebSocketServerHandle::client_count))
            .unwrap_or(0)
    }

    /// What it did so far.
    pub fn stats(&self) -> LiveStats {
        LiveStats {
            published: self.published.load(Ordering::Relaxed),
            dropped: self.dropped.load(Ordering::Relaxed),
            clients: self.clients(),
        }
    }

    /// Publish what is queued, close the channels (clients see them unadvertised), stop the
    /// server and wait for its tasks. Returns the final statistics.
    pub fn stop(&self) -> LiveStats {
        // the publisher ends when the hand-off queue is empty and this server is gone; wait
        // until it has taken everything queued so far
        for _ in 0..200 {
            if self.queue_empty() {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        let stats = self.stats();
        if let Ok(mut chans) = self.channels.lock() {
            for c in chans.drain(..) {
                c.close();
            }
        }
        if let Some(h) = self.handle.lock().ok().and_then(|mut h| h.take()) {
            h.stop().wait_blocking();
        }
        stats
    }

    fn queue_empty(&self) -> bool {
        self.pending.load(Ordering::Relaxed) == 0
    }
}

fn publish_loop(
    rx: Receiver<Hand>,
    server: std::sync::Weak<LiveServer>,
    published: Arc<AtomicU64>,
    pending: Arc<AtomicU64>,
) {
    while let Ok(h) = rx.recv() {
        let Some(s) = server.upgrade() else { return };
        match h {
            Hand::Msg {
                chan,
                log_time_ns,
                data,
            } => {
                let ch = s.channels.lock().ok().and_then(|c| c.get(chan).cloned());
                if let Some(ch) = ch {
                    ch.log_with_meta(&data, foxglove::PartialMetadata::with_log_time(log_time_ns));
                    published.fetch_add(1, Ordering::Relaxed);
                }
                pending.fetch_sub(1, Ordering::Relaxed);
            }
            Hand::Time(t) => {
                if let Ok(g) = s.handle.lock() {
                    if let Some(h) = g.as_ref() {
                        h.broadcast_time(t);
                    }
                }
            }
            Hand::State(st) => {
                if let Ok(g) = s.handle.lock() {
                    if let Some(h) = g.as_ref() {
                        h.broadcast_playback_state(st);
                    }
                }
            }
            Hand::Param(p) => {
                if let Ok(g) = s.handle.lock() {
                    if let Some(h) = g.as_ref() {
                        h.publish_parameter_values(vec![p]);
                    }
                }
            }
        }
    }
}

/// Serve the 3D scene of the ticks `rx` brings (the rig emulator's `--foxglove`: its true
/// state) on `server`'s scene channels, until the sender is gone; returns the frames served.
pub fn serve_scene(
    server: &LiveServer,
    geo: super::scene::SceneGeometry,
    hz: f64,
    rx: &std::sync::mpsc::Receiver<crate::runtime::sample::TickSample>,
) -> Result<u64, String> {
    use foxglove::Encode;
    let mut ids = Vec::new();
    for c in &super::channels::SCENE_CHANNELS {
        let schema = (c.schema)();
        ids.push(server.channel(
            c.topic,
            &schema.encoding,
            (&schema.name, &schema.encoding, &schema.data),
        )?);
    }
    let mut enc = super::scene::SceneEncoder::new(geo, hz);
    let mut buf = Vec::with_capacity(8192);
    let mut frames = 0;
    while let Ok(s) = rx.recv() {
        let Some(f) = enc.frame(&s) else { continue };
        let ns = (s.t_s.max(0.0) * 1e9).round() as u64;
        buf.clear();
        f.transforms.encode(&mut buf).map_err(|e| e.to_string())?;
        server.publish(ids[0], ns, &buf);
        if let Some(e) = &f.entities {
            buf.clear();
            e.encode(&mut buf).map_err(|e| e.to_string())?;
            server.publish(ids[1], ns, &buf);
        }
        server.time(ns);
        frames += 1;
    }
    Ok(frames)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_address_is_a_port_on_loopback_or_host_and_port() {
        assert_eq!(parse_addr("8765").ok(), Some(("127.0.0.1".into(), 8765)));
        assert_eq!(parse_addr(":0").ok(), Some(("127.0.0.1".into(), 0)));
        assert_eq!(
            parse_addr("0.0.0.0:9000").ok(),
            Some(("0.0.0.0".into(), 9000))
        );
        assert_eq!(parse_addr("[::1]:9000").ok(), Some(("::1".into(), 9000)));
        let e = parse_addr("localhost").expect_err("no port");
        assert!(e.to_string().contains("give PORT or ADDR:PORT"), "{e}");
        assert!(parse_addr("70000").is_err());
    }

    #[test]
    fn a_full_hand_off_drops_and_counts_and_stop_reports_it() {
        let s = LiveServer::start("127.0.0.1:0", "test").expect("server");
        let k = s
            .channel("/t", "json", ("T", "jsonschema", br#"{"type":"object"}"#))
            .expect("channel");
        // the same topic again is the same channel
        assert_eq!(
            s.channel("/t", "json", ("T", "jsonschema", br#"{"type":"object"}"#))
                .expect("again"),
            k
        );
        for i in 0..(3 * HANDOFF_MESSAGES as u64) {
            s.publish(k, i, b"{}");
        }
        let st = s.stop();
        assert_eq!(
            st.published + st.dropped,
            3 * HANDOFF_MESSAGES as u64,
            "{st:?}"
        );
        assert_eq!(st.clients, 0);
    }
}
