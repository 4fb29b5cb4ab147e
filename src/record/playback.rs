//! A recording played back to Foxglove with time control (`emns view LOG --foxglove
//! [ADDR:]PORT`, ARCHITECTURE §9): the live server ([`super::live`]) advertises the
//! recording's channels — the same topics, schemas and encodings, the scene's included — with
//! the `PlaybackControl` and `Time` capabilities and the recording's time range; the app's
//! play, pause, seek and speed requests arrive through the SDK's listener ([`Control`]), and
//! the caller's thread streams the messages from the file ([`super::reader`], bounded memory:
//! a seek reads only the chunks from the new time on) at their log times × speed against the
//! wall clock.
//!
//! Invariants: messages go out in log-time order; after a seek none is older than the seek
//! time; while paused nothing is published; at the end the state says `Ended` and playback
//! waits for a seek (or returns, `exit_at_end`).

use super::live::LiveServer;
use super::reader::Log;
use foxglove::websocket::{
    PlaybackCommand, PlaybackControlRequest, PlaybackState, PlaybackStatus, ServerListener,
};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The server's time goes out this often while playing (s of wall time).
const TIME_EVERY: Duration = Duration::from_millis(33);

/// What the clients asked for.
#[derive(Clone, Debug, PartialEq)]
struct Wanted {
    playing: bool,
    speed: f64,
    /// A seek not yet carried out (ns).
    seek_ns: Option<u64>,
    /// The request that asked for it (answered once it is carried out).
    seek_request: Option<String>,
}

/// The playback's state shared with the SDK's listener.
pub struct Control {
    wanted: Mutex<Wanted>,
    /// The playback's present log time (ns).
    position_ns: Mutex<u64>,
    ended: AtomicBool,
}

impl Control {
    fn new(start_ns: u64, playing: bool, speed: f64) -> Control {
        Control {
            wanted: Mutex::new(Wanted {
                playing,
                speed,
                seek_ns: None,
                seek_request: None,
            }),
            position_ns: Mutex::new(start_ns),
            ended: AtomicBool::new(false),
        }
    }

    fn position(&self) -> u64 {
        self.position_ns.lock().map_or(0, |p| *p)
    }

    fn state(&self, did_seek: bool, request_id: Option<String>) -> PlaybackState {
        let w = self.wanted.lock().map(|w| w.clone()).unwrap_or(Wanted {
            playing: false,
            speed: 1.0,
            seek_ns: None,
            seek_request: None,
        });
        let status = if self.ended.load(Ordering::Relaxed) && !did_seek {
            PlaybackStatus::Ended
        } else if w.playing {
            PlaybackStatus::Playing
        } else {
            PlaybackStatus::Paused
        };
        PlaybackState {
            status,
            current_time: w.seek_ns.unwrap_or_else(|| self.position()),
            playback_speed: w.speed as f32,
            did_seek,
            request_id,
        }
    }
}

impl ServerListener for Control {
    fn on_playback_control_request(&self, r: PlaybackControlRequest) -> Option<PlaybackState> {
        if let Ok(mut w) = self.wanted.lock() {
            w.playing = matches!(r.playback_command, PlaybackCommand::Play);
            if r.playback_speed.is_finite() && r.playback_speed > 0.0 {
                w.speed = f64::from(r.playback_speed).clamp(0.01, 1000.0);
            }
            if let Some(t) = r.seek_time {
                // answered by the playback once carried out, after every message older
                // than the seek time has been handed over
                w.seek_ns = Some(t);
                w.seek_request = Some(r.request_id);
                return None;
            }
        }
        Some(self.state(false, Some(r.request_id)))
    }
}

/// What a playback did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PlaybackSummary {
    /// Messages handed to the server.
    pub published: u64,
    /// Seeks carried out.
    pub seeks: u64,
}

/// `log` restricted to log times from `from_ns` on (every part of a split recording).
fn from_time(log: &Log, from_ns: u64) -> Log {
    let mut l = log.clone();
    let end = log.log_time_ns.map_or(u64::MAX, |(_, e)| e);
    l.window_ns = Some((from_ns, end.max(from_ns)));
    for p in &mut l.parts {
        p.window_ns = l.window_ns;
    }
    l
}

/// Serve `log` on `addr` until `stop` is set (or, `exit_at_end`, the end is reached):
/// paused at the start (Foxglove's play button starts it) unless `autoplay`, at `speed`.
pub fn serve(
    log: &Log,
    addr: &str,
    speed: f64,
    autoplay: bool,
    exit_at_end: bool,
    stop: &AtomicBool,
) -> Result<PlaybackSummary, String> {
    let (t0, t1) = log.log_time_ns.unwrap_or((0, 0));
    let control = Arc::new(Control::new(t0, autoplay, speed));
    let opts = super::live::ServeOptions {
        playback: Some(((t0, t1), control.clone())),
        control: None,
    };
    let server = LiveServer::start_with(addr, &log.name(), opts).map_err(|e| e.to_string())?;
    eprintln!(
        "foxglove: serving {} ({} — {:.1} s; Foxglove → Open connection → Foxglove WebSocket; Ctrl-C ends)",
        server.url(),
        log.name(),
        (t1 - t0) as f64 / 1e9
    );
    let mut chans: BTreeMap<u16, usize> = BTreeMap::new();
    for (id, c) in &log.channels {
        let k = server.channel(
            &c.topic,
            &c.message_encoding,
            (&c.schema_name, &c.schema_encoding, &c.schema),
        )?;
        chans.insert(*id, k);
    }
    let mut sum = PlaybackSummary::default();
    let mut msgs = log.messages().map_err(|e| e.to_string())?.peekable();
    // the wall clock anchored to a log time
    let mut anchor = (Instant::now(), t0);
    let mut last_time = Instant::now();
    let result = loop {
        if stop.load(Ordering::Relaxed) {
            break Ok(sum);
        }
        let w = match control.wanted.lock() {
            Ok(mut w) => {
                let now = w.clone();
                w.seek_ns = None;
                w.seek_request = None;
                now
            }
            Err(_) => break Err("the playback state is poisoned".to_string()),
        };
        if let Some(s) = w.seek_ns {
            let s = s.clamp(t0, t1);
            msgs = from_time(log, s)
                .messages()
                .map_err(|e| e.to_string())?
                .peekable();
            anchor = (Instant::now(), s);
            set(&control.position_ns, s);
            control.ended.store(false, Ordering::Relaxed);
            sum.seeks += 1;
            server.time(s);
            server.playback_state(control.state(true, w.seek_request.clone()));
        }
        let pos = if w.playing {
            anchor.1 + (anchor.0.elapsed().as_secs_f64() * w.speed * 1e9) as u64
        } else {
            anchor = (Instant::now(), control.position());
            std::thread::sleep(Duration::from_millis(10));
            continue;
        };
        // keep the anchor when the speed changes: re-anchor at the present position
        anchor = (Instant::now(), pos);
        let mut sent = false;
        while let Some(m) = msgs.peek() {
            if m.log_time_ns > pos {
                break;
            }
            if let Some(m) = msgs.next() {
                if let Some(&k) = chans.get(&m.channel) {
                    server.publish(k, m.log_time_ns, &m.data);
                    sum.published += 1;
                    sent = true;
                }
            }
        }
        set(&control.position_ns, pos.min(t1));
        if last_time.elapsed() >= TIME_EVERY || sent {
            server.time(pos.min(t1));
            last_time = Instant::now();
        }
        if msgs.peek().is_none() && !control.ended.load(Ordering::Relaxed) {
            control.ended.store(true, Ordering::Relaxed);
            if let Ok(mut w) = control.wanted.lock() {
                w.playing = false;
            }
            server.playback_state(control.state(false, None));
            if exit_at_end {
                break Ok(sum);
            }
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let st = server.stop();
    eprintln!(
        "foxglove: {} — {} messages played, {} seek(s), {} dropped",
        server.url(),
        st.published,
        sum.seeks,
        st.dropped
    );
    result
}

fn set(v: &Mutex<u64>, x: u64) {
    if let Ok(mut g) = v.lock() {
        *g = x;
    }
}
