//! Long calls that Python can interrupt and watch: the work runs on a worker thread without
//! the interpreter's lock, while the calling thread wakes every [`POLL_EVERY`] to run
//! Python's signal handlers (`check_signals`: Ctrl-C becomes `KeyboardInterrupt` there, on
//! the main thread) and the caller's progress callback.
//!
//! Invariants: nothing here installs a signal handler (Python's stays in force); the work is
//! always joined — an interrupt only asks it to stop (`on_interrupt(presses)`: the first
//! press, the second…) and the call returns once it has, with the first error raised; a
//! panic in the work is re-raised as `RuntimeError`, never unwinds into the interpreter.

use pyo3::prelude::*;
use std::time::Duration;

/// How often the calling thread looks at signals and progress.
pub const POLL_EVERY: Duration = Duration::from_millis(50);

/// Run `work` on a worker thread; every [`POLL_EVERY`] call `progress` (with the lock) and
/// look at Python's signals. A `KeyboardInterrupt` (or any error of `progress`) calls
/// `on_interrupt` with the number of presses so far and is raised once the work has ended.
pub fn run_polled<T, W, P, I>(
    py: Python<'_>,
    work: W,
    mut progress: P,
    mut on_interrupt: I,
) -> PyResult<T>
where
    T: Send,
    W: FnOnce() -> T + Send,
    P: FnMut(Python<'_>) -> PyResult<()>,
    I: FnMut(usize),
{
    let mut first_error: Option<PyErr> = None;
    let mut presses = 0usize;
    let out = std::thread::scope(|scope| {
        let worker = std::thread::Builder::new()
            .name("emns-call".into())
            .spawn_scoped(scope, work)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(format!("cannot start: {e}")))?;
        loop {
            let finished = py.detach(|| {
                std::thread::sleep(POLL_EVERY);
                worker.is_finished()
            });
            let looked = py.check_signals().and_then(|()| {
                if first_error.is_none() {
                    progress(py)
                } else {
                    Ok(())
                }
            });
            if let Err(e) = looked {
                presses += 1;
                on_interrupt(presses);
                first_error.get_or_insert(e);
            }
            if finished {
                break;
            }
        }
        py.detach(|| worker.join()).map_err(|panic| {
            let what = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "a panic".into());
            pyo3::exceptions::PyRuntimeError::new_err(format!(
                "internal error in emns (the run was ended, coils at zero): {what}"
            ))
        })
    });
    match first_error {
        Some(e) => Err(e),
        None => out,
    }
}
