//! `--tui`: the live status view beside a run. The view runs on its own thread and owns the
//! terminal; the run publishes to the view's board ([`Telemetry`]) and takes its commands
//! through the run's Ctrl-C flags and the board's pause and release flags. When the run has
//! ended (every path: success, script error, safety stop, abort) the view leaves and the
//! terminal is back in its normal mode before the summary is printed.

use super::CliError;
use crate::runtime::telemetry::Telemetry;
use crate::tui::live::{self, Controls};
use crate::tui::model::RunInfo;
use std::io::IsTerminal;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// A running view.
pub struct LiveView {
    done: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<Result<(), String>>>,
    /// The board the run publishes to.
    pub board: Arc<Telemetry>,
}

/// Refuse `what` (`--tui`, `emns view`) when stdout is not a terminal (before anything is
/// energised).
pub fn check_terminal(what: &str) -> Result<(), CliError> {
    if std::io::stdout().is_terminal() {
        Ok(())
    } else if what == "--tui" {
        Err(CliError::input(
            "--tui needs a terminal: stdout is not one (run without --tui, or in a terminal or tmux)",
        ))
    } else {
        Err(CliError::input(format!(
            "{what} needs a terminal: stdout is not one (use --print or --png for a snapshot)"
        )))
    }
}

/// The `--tui --speed F` arguments of `emns script` and `emns simulate`: a speed in
/// (0, 1000] and, with `--tui`, a terminal.
pub fn check_args(tui: bool, speed: f64) -> Result<(), CliError> {
    if !(speed.is_finite() && speed > 0.0 && speed <= 1000.0) {
        return Err(CliError::input(format!(
            "--speed {speed}: a factor of real time in (0, 1000]"
        )));
    }
    if tui {
        check_terminal("--tui")?;
    }
    Ok(())
}

/// Start the view for a run of `script`; `flags` are the run's Ctrl-C flags; `console`: the
/// console pane under the view (`emns repl --tui`).
pub fn start(
    script: &Path,
    clock: String,
    recording: Option<&Path>,
    flags: &(Arc<AtomicBool>, Arc<AtomicBool>),
    console: Option<live::ConsoleLink>,
) -> Result<LiveView, CliError> {
    start_on(
        Arc::new(Telemetry::new()),
        script,
        clock,
        recording,
        flags,
        console,
    )
}

/// [`start`] on a board the run already publishes to (`emns repl --tui` opens its run before
/// the view, whose console needs the session's cancel flag).
pub fn start_on(
    board: Arc<Telemetry>,
    script: &Path,
    clock: String,
    recording: Option<&Path>,
    flags: &(Arc<AtomicBool>, Arc<AtomicBool>),
    console: Option<live::ConsoleLink>,
) -> Result<LiveView, CliError> {
    check_terminal("--tui")?;
    let done = Arc::new(AtomicBool::new(false));
    let info = RunInfo {
        script: script.display().to_string(),
        clock,
        recording: recording.map(|p| p.display().to_string()),
        ..RunInfo::default()
    };
    let controls = Controls {
        telemetry: board.clone(),
        abort: flags.0.clone(),
        hard: flags.1.clone(),
        done: done.clone(),
        recording: recording.map(Path::to_path_buf),
    };
    let abort = flags.0.clone();
    let thread = std::thread::Builder::new()
        .name("emns-tui".into())
        .spawn(move || {
            let r = live::run_with_console(info, controls, console);
            if r.is_err() {
                // no view, no operator: stop the run (ramp down) rather than run blind
                abort.store(true, Ordering::SeqCst);
            }
            r
        })
        .map_err(|e| CliError::input(format!("--tui: cannot start the view: {e}")))?;
    Ok(LiveView {
        done,
        thread: Some(thread),
        board,
    })
}

impl LiveView {
    /// The run has ended: let the view draw its last frame, leave, and restore the terminal.
    pub fn finish(mut self) -> Result<(), String> {
        self.stop()
    }

    /// Ask the view to leave and wait for it at most 2 s: a view whose terminal has gone
    /// away (a closed pty) can spin inside the terminal library and never return, and the
    /// process must still end (the run is over, the coils are at zero).
    fn stop(&mut self) -> Result<(), String> {
        self.done.store(true, Ordering::Release);
        let Some(t) = self.thread.take() else {
            return Ok(());
        };
        let t0 = std::time::Instant::now();
        while !t.is_finished() && t0.elapsed().as_secs_f64() < 2.0 {
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        if !t.is_finished() {
            live::restore_terminal();
            return Err("the live view did not stop within 2 s (its terminal is gone?)".into());
        }
        match t.join() {
            Ok(r) => r,
            Err(_) => {
                live::restore_terminal();
                Err("the live view panicked (the run itself ended normally)".into())
            }
        }
    }
}

impl Drop for LiveView {
    fn drop(&mut self) {
        let _ = self.stop();
    }
}
