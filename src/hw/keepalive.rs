//! The driver link's heartbeat outside the loop: from a hardware backend's first command
//! to its last, the driver hears from emns every control period — also while emns connects,
//! computes a preflight, waits for the operator before the loop starts, and after the loop
//! has ramped the coils to zero until the backend is dropped. A driver's command timeout
//! (the lab's ECB heartbeat timeout, a bridge's 20–50 ms) therefore never trips on a
//! healthy run; it trips only when emns dies or the link breaks, which is what it is for.
//!
//! A [`Keepalive`] owns a thread that calls its `send` (a disabled zero command) at the
//! period while the link is *idle*. The backend's `write` (the tick) calls
//! [`Keepalive::ticking`] before it sends: the hand-over takes the lock once, so a
//! heartbeat in flight is sent before the tick's first command and none after it (commands
//! stay in sequence order on the wire); from then on the tick never touches the lock and
//! the thread sleeps (parked) until [`Keepalive::idle`] hands the link back.
//!
//! Invariants: `send` is only ever called with the lock held and the link idle; dropping
//! the keepalive stops and joins its thread, after which nothing of it is sent.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The heartbeat thread of a backend's driver link.
pub struct Keepalive {
    idle: Arc<Mutex<bool>>,
    stop: Arc<AtomicBool>,
    /// Whether the tick owns the link (the tick's side of the flag, read without the lock).
    ticking: bool,
    thread: Option<JoinHandle<u64>>,
}

impl Keepalive {
    /// Start sending `send()` every `period_s`, idle from the start (the first call
    /// happens at once).
    pub fn start(
        name: &str,
        period_s: f64,
        mut send: impl FnMut() + Send + 'static,
    ) -> Result<Keepalive, String> {
        let idle = Arc::new(Mutex::new(true));
        let stop = Arc::new(AtomicBool::new(false));
        let (i2, s2) = (idle.clone(), stop.clone());
        let period = Duration::from_secs_f64(period_s.max(1e-4));
        let thread = std::thread::Builder::new()
            .name(name.into())
            .spawn(move || {
                let mut sent = 0u64;
                let mut next = Instant::now();
                while !s2.load(Ordering::Acquire) {
                    let was_idle = {
                        let g = i2.lock().unwrap_or_else(|e| e.into_inner());
                        if *g && !s2.load(Ordering::Acquire) {
                            send();
                            sent += 1;
                        }
                        *g
                    };
                    if was_idle {
                        // absolute deadlines: the heartbeat keeps the period, no drift
                        next += period;
                        let now = Instant::now();
                        if next > now {
                            std::thread::park_timeout(next - now);
                        } else {
                            next = now;
                        }
                    } else {
                        // the tick owns the link: sleep until handed back (or stopped)
                        std::thread::park();
                        next = Instant::now();
                    }
                }
                sent
            })
            .map_err(|e| format!("cannot start the driver link's heartbeat: {e}"))?;
        Ok(Keepalive {
            idle,
            stop,
            ticking: false,
            thread: Some(thread),
        })
    }

    /// The tick is about to send: from here on it owns the link. Takes the lock only on
    /// the hand-over (the first command after idle), never in steady state.
    pub fn ticking(&mut self) {
        if !self.ticking {
            *self.idle.lock().unwrap_or_else(|e| e.into_inner()) = false;
            self.ticking = true;
        }
    }

    /// The loop has stopped ticking (coils at zero): the heartbeat takes the link back until
    /// the backend is dropped or ticks again.
    pub fn idle(&mut self) {
        if self.ticking {
            *self.idle.lock().unwrap_or_else(|e| e.into_inner()) = true;
            self.ticking = false;
            if let Some(t) = &self.thread {
                t.thread().unpark();
            }
        }
    }

    /// Stop the thread and wait for it: nothing more is sent by it. Returns the number of
    /// heartbeats it sent.
    pub fn stop(&mut self) -> u64 {
        self.stop.store(true, Ordering::Release);
        match self.thread.take() {
            Some(t) => {
                t.thread().unpark();
                t.join().unwrap_or(0)
            }
            None => 0,
        }
    }
}

impl Drop for Keepalive {
    fn drop(&mut self) {
        self.stop();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicU64;

    /// A shared wire: (who, seq) in the order sent.
    fn wire() -> Arc<Mutex<Vec<(char, u64)>>> {
        Arc::new(Mutex::new(Vec::new()))
    }

    #[test]
    fn the_heartbeat_runs_while_idle_and_hands_over_in_sequence_order() {
        let w = wire();
        let seq = Arc::new(AtomicU64::new(0));
        let (w2, s2) = (w.clone(), seq.clone());
        let mut k = Keepalive::start("test-keepalive", 0.002, move || {
            let n = s2.fetch_add(1, Ordering::Relaxed) + 1;
            w2.lock().expect("lock").push(('h', n));
        })
        .expect("starts");
        std::thread::sleep(Duration::from_millis(30));
        let tick = |w: &Arc<Mutex<Vec<(char, u64)>>>| {
            let n = seq.fetch_add(1, Ordering::Relaxed) + 1;
            w.lock().expect("lock").push(('t', n));
        };
        for _ in 0..10 {
            k.ticking();
            tick(&w);
            std::thread::sleep(Duration::from_millis(2));
        }
        let before_idle = w.lock().expect("lock").len();
        k.idle();
        std::thread::sleep(Duration::from_millis(30));
        let sent = k.stop();
        let after_stop = w.lock().expect("lock").len();
        std::thread::sleep(Duration::from_millis(10));
        let v = w.lock().expect("lock").clone();
        assert_eq!(v.len(), after_stop, "nothing after stop");
        // sequence numbers strictly increasing on the wire
        assert!(v.windows(2).all(|p| p[1].1 == p[0].1 + 1), "{v:?}");
        // heartbeats before the first tick, none between the ticks, heartbeats after idle
        let first_t = v.iter().position(|e| e.0 == 't').expect("ticks");
        let last_t = v.iter().rposition(|e| e.0 == 't').expect("ticks");
        assert!(first_t >= 5, "a heartbeat every 2 ms while idle: {v:?}");
        assert!(v[first_t..=last_t].iter().all(|e| e.0 == 't'), "{v:?}");
        assert!(v.len() - before_idle >= 5, "the heartbeat resumes: {v:?}");
        assert_eq!(sent as usize, v.iter().filter(|e| e.0 == 'h').count());
    }
}
