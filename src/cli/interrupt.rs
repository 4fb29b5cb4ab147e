//! The interrupt flags every run command installs (`script`, `simulate`, `check
//! --preflight`): what Ctrl-C, SIGTERM and SIGHUP mean to a run.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Ctrl-C, SIGTERM (`kill`) and SIGHUP (the terminal or SSH session went away): the first
/// sets the abort flag (the script stops, the coils ramp down), the second sets the hard
/// flag (the coils go to zero at once).
pub fn install_ctrl_c() -> (Arc<AtomicBool>, Arc<AtomicBool>) {
    let abort = Arc::new(AtomicBool::new(false));
    let hard = Arc::new(AtomicBool::new(false));
    let (a, h) = (abort.clone(), hard.clone());
    let _ = ctrlc::set_handler(move || {
        if a.swap(true, Ordering::SeqCst) {
            h.store(true, Ordering::SeqCst);
        }
    });
    (abort, hard)
}
