//! Ctrl-C during a scripted run called from Python. The script runs on the calling thread
//! inside the library, where Python cannot look at its signal flags; so for the length of
//! the run SIGINT gets a handler of its own that does what the command line's does — the
//! first press aborts the script (the coils ramp down, the recording is finalized), the
//! second zeroes the coils at once — and Python's handler is put back afterwards, when the
//! call raises `KeyboardInterrupt` if the key was pressed.
//!
//! Invariants: the handler only stores to atomics (async-signal-safe); a watcher thread
//! copies them to the run's flags; nested or concurrent runs share one installation (the
//! first installs, the last restores).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

static PRESSED: AtomicBool = AtomicBool::new(false);
static PRESSED_TWICE: AtomicBool = AtomicBool::new(false);

/// Installations in force, and the handler they replaced.
static STATE: Mutex<(usize, Option<libc::sigaction>)> = Mutex::new((0, None));

extern "C" fn on_sigint(_: libc::c_int) {
    if PRESSED.swap(true, Ordering::SeqCst) {
        PRESSED_TWICE.store(true, Ordering::SeqCst);
    }
}

/// The handler, for as long as the guard lives.
pub struct SigintGuard {
    stop: Arc<AtomicBool>,
    watcher: Option<std::thread::JoinHandle<()>>,
    done: bool,
}

impl SigintGuard {
    /// Install the handler; `abort` and `hard` are the run's interrupt flags.
    pub fn install(abort: Arc<AtomicBool>, hard: Arc<AtomicBool>) -> SigintGuard {
        {
            let mut st = STATE.lock().unwrap_or_else(|e| e.into_inner());
            if st.0 == 0 {
                PRESSED.store(false, Ordering::SeqCst);
                PRESSED_TWICE.store(false, Ordering::SeqCst);
                // SAFETY: sigaction with a handler that only touches atomics; the old action
                // is kept to be restored.
                unsafe {
                    let mut new: libc::sigaction = std::mem::zeroed();
                    let handler: extern "C" fn(libc::c_int) = on_sigint;
                    new.sa_sigaction = handler as *const () as usize;
                    libc::sigemptyset(&mut new.sa_mask);
                    let mut old: libc::sigaction = std::mem::zeroed();
                    if libc::sigaction(libc::SIGINT, &new, &mut old) == 0 {
                        st.1 = Some(old);
                    }
                }
            }
            st.0 += 1;
        }
        let stop = Arc::new(AtomicBool::new(false));
        let s = stop.clone();
        let watcher = std::thread::Builder::new()
            .name("emns-sigint".into())
            .spawn(move || {
                while !s.load(Ordering::SeqCst) {
                    if PRESSED.load(Ordering::SeqCst) {
                        abort.store(true, Ordering::SeqCst);
                    }
                    if PRESSED_TWICE.load(Ordering::SeqCst) {
                        hard.store(true, Ordering::SeqCst);
                    }
                    std::thread::sleep(Duration::from_millis(5));
                }
            })
            .ok();
        SigintGuard {
            stop,
            watcher,
            done: false,
        }
    }

    /// Put Python's handler back (the last guard does); whether Ctrl-C was pressed.
    pub fn restore(mut self) -> bool {
        self.finish()
    }

    fn finish(&mut self) -> bool {
        self.done = true;
        self.stop.store(true, Ordering::SeqCst);
        if let Some(w) = self.watcher.take() {
            let _ = w.join();
        }
        let pressed = PRESSED.load(Ordering::SeqCst);
        let mut st = STATE.lock().unwrap_or_else(|e| e.into_inner());
        if st.0 > 0 {
            st.0 -= 1;
            if st.0 == 0 {
                if let Some(old) = st.1.take() {
                    // SAFETY: restores the action saved by `install`.
                    unsafe {
                        libc::sigaction(libc::SIGINT, &old, std::ptr::null_mut());
                    }
                }
            }
        }
        pressed
    }
}

impl Drop for SigintGuard {
    fn drop(&mut self) {
        if !self.done {
            self.finish();
        }
    }
}
