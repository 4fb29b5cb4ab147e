//! `emns repl`: an interactive console on a live rig — the terminal side of
//! `script::console` (which evaluates) and `script::prompt` (completion, `:help`, the
//! front ends' protocol). Two front ends: in a plain terminal a line editor (rustyline:
//! editing, history in the stores folder, multi-line input while brackets are open,
//! completion) runs on its own thread; with `--tui` the live view owns the terminal and the
//! console is its bottom pane (`tui::console_pane`), the same history file and completion.
//! Both hand each input to the script thread, which answers with results and the next
//! prompt; `:help NAME` prints the reference entry, `:save FILE` the accepted commands as a
//! script.
//!
//! Signals: Ctrl-C while a command is evaluated cancels that command (a long `wait` ends,
//! the run goes on; the agents keep balancing); a second one, or SIGTERM / SIGHUP at any
//! time, ends the session. At the prompt Ctrl-C clears the line. Ctrl-D, `:quit`, every
//! signal and an abort from the view end the session through the usual controlled stop:
//! coils ramped to zero, the recording finalized, the summary of `emns script`.

use super::script::{run_options, summarize, RunArgs};
use super::CliError;
use crate::runtime::telemetry::Telemetry;
use crate::script::console::{is_complete, Console};
use crate::script::console_driver::{drive, refresh, Front};
use crate::script::prompt::{
    complete, history_config, history_file, load_history, save_history, Names,
};
use crate::script::reference::Generated;
use crate::script::runner::OpenRun;
use crate::tui::console_pane::{Input, ToFront};
use rustyline::completion::{Completer, Pair};
use rustyline::highlight::Highlighter;
use rustyline::hint::Hinter;
use rustyline::validate::{ValidationContext, ValidationResult, Validator};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Mutex};

/// `emns repl`.
#[derive(clap::Args, Debug)]
pub struct ReplArgs {
    #[command(flatten)]
    run: RunArgs,
}

struct Helper {
    names: Arc<Mutex<Names>>,
}

impl Completer for Helper {
    type Candidate = Pair;

    fn complete(
        &self,
        line: &str,
        pos: usize,
        _ctx: &rustyline::Context<'_>,
    ) -> rustyline::Result<(usize, Vec<Pair>)> {
        let names = self.names.lock().unwrap_or_else(|e| e.into_inner());
        let (start, found) = complete(&names, line, pos);
        let pairs = found
            .into_iter()
            .map(|n| Pair {
                display: n.clone(),
                replacement: n,
            })
            .collect();
        Ok((start, pairs))
    }
}

impl Hinter for Helper {
    type Hint = String;
}

impl Highlighter for Helper {}

impl Validator for Helper {
    fn validate(&self, ctx: &mut ValidationContext) -> rustyline::Result<ValidationResult> {
        Ok(if is_complete(ctx.input()) {
            ValidationResult::Valid(None)
        } else {
            ValidationResult::Incomplete
        })
    }
}

impl rustyline::Helper for Helper {}

/// The language for the view's console pane: the same rules as the line editor's.
struct Rules(Arc<Mutex<Names>>);

impl crate::tui::console_pane::Language for Rules {
    fn is_complete(&self, src: &str) -> bool {
        is_complete(src)
    }

    fn complete(&self, line: &str, pos: usize) -> (usize, Vec<String>) {
        complete(&self.0.lock().unwrap_or_else(|e| e.into_inner()), line, pos)
    }
}

/// The terminal's settings at the start, restored on every way out (the editor's thread
/// may still hold the terminal in raw mode when a signal ends the session).
struct Terminal(Option<libc::termios>);

impl Terminal {
    fn save() -> Terminal {
        // SAFETY: isatty and tcgetattr only read; the termios is ours.
        unsafe {
            if libc::isatty(0) != 1 {
                return Terminal(None);
            }
            let mut t: libc::termios = std::mem::zeroed();
            if libc::tcgetattr(0, &mut t) == 0 {
                Terminal(Some(t))
            } else {
                Terminal(None)
            }
        }
    }

    fn restore(&self) {
        if let Some(t) = &self.0 {
            // SAFETY: restores the settings read at the start on the same descriptor.
            unsafe { libc::tcsetattr(0, libc::TCSANOW, t) };
        }
    }
}

/// The editor's thread: one `readline` per prompt the script thread sends.
fn editor_thread(
    names: Arc<Mutex<Names>>,
    prompts: Receiver<String>,
    inputs: Sender<Input>,
) -> Result<std::thread::JoinHandle<()>, CliError> {
    let config = history_config().map_err(CliError::input)?;
    let mut ed: rustyline::Editor<Helper, rustyline::history::FileHistory> =
        rustyline::Editor::with_config(config)
            .map_err(|e| CliError::input(format!("line editor: {e}")))?;
    ed.set_helper(Some(Helper { names }));
    let hist = history_file();
    let _ = ed.load_history(&hist);
    std::thread::Builder::new()
        .name("emns-repl-editor".into())
        .spawn(move || {
            for prompt in prompts {
                let input = match ed.readline(&prompt) {
                    Ok(l) => Input::Line(l),
                    Err(rustyline::error::ReadlineError::Interrupted) => Input::Cleared,
                    Err(_) => Input::End,
                };
                let end = matches!(input, Input::End);
                if inputs.send(input).is_err() || end {
                    break;
                }
            }
            if let Some(d) = hist.parent() {
                let _ = std::fs::create_dir_all(d);
            }
            let _ = ed.save_history(&hist);
        })
        .map_err(|e| CliError::input(format!("line editor: {e}")))
}

/// The front end of a session: where output goes, and what to stop at the end.
struct Started {
    front: Front,
    editor: Option<std::thread::JoinHandle<()>>,
    view: Option<super::tui_run::LiveView>,
}

impl Started {
    /// The session is over: the front end leaves (the view restores the terminal, the
    /// editor's thread ends with its prompt channel) before the summary is printed.
    fn finish(self, history: &Mutex<Vec<String>>, config: &rustyline::Config) {
        drop(self.front);
        if let Some(v) = self.view {
            if let Err(e) = v.finish() {
                eprintln!("warning: {e}");
            }
            save_history(config, &history.lock().unwrap_or_else(|e| e.into_inner()));
        }
        // (or with the process, if a signal came while it was reading)
        if let Some(ed) = self.editor {
            if ed.is_finished() {
                let _ = ed.join();
            }
        }
    }
}

/// Start the front end — the view with its console pane (`--tui`) or the line editor's
/// thread — before the run opens: nothing is started beside a running real-time loop
/// (a thread started then, with memory locked, can stall it for a period), and the driver
/// sees no gap between the run's first command and its clock.
fn start_front(
    a: &ReplArgs,
    board: Option<&Arc<Telemetry>>,
    flags: &(Arc<AtomicBool>, Arc<AtomicBool>),
    link: (Sender<Input>, Arc<AtomicBool>, Arc<Mutex<Names>>),
    history: &Arc<Mutex<Vec<String>>>,
    config: &rustyline::Config,
) -> Result<Started, CliError> {
    let (input_tx, cancel, names) = link;
    let Some(board) = board else {
        let (prompt_tx, prompt_rx) = channel::<String>();
        let editor = editor_thread(names, prompt_rx, input_tx)?;
        return Ok(Started {
            front: Front::Editor(prompt_tx),
            editor: Some(editor),
            view: None,
        });
    };
    *history.lock().unwrap_or_else(|e| e.into_inner()) = load_history(config);
    let (to_pane, from_console) = channel::<ToFront>();
    let link = crate::tui::live::ConsoleLink {
        inputs: input_tx,
        from: from_console,
        cancel,
        language: Box::new(Rules(names)),
        history: history.clone(),
    };
    // (a hardware backend's view says "real time" whatever this is)
    let clock = if a.run.realtime {
        "real time".to_string()
    } else {
        format!("paced ×{}", a.run.speed)
    };
    let view = super::tui_run::start_on(
        board.clone(),
        Path::new("repl"),
        clock,
        a.run.record.as_deref(),
        flags,
        Some(link),
    )?;
    Ok(Started {
        front: Front::Pane(to_pane),
        editor: None,
        view: Some(view),
    })
}

pub fn run(a: ReplArgs) -> Result<(), CliError> {
    // --foxglove: the server starts before the console's run opens and stops after it
    let live = a.run.split.start_foxglove("repl", None)?;
    let r = run_with(a, live.clone());
    super::record_args::stop_foxglove(live);
    r
}

fn run_with(
    a: ReplArgs,
    live: Option<Arc<crate::record::live::LiveServer>>,
) -> Result<(), CliError> {
    if a.run.tui {
        super::tui_run::check_args(true, a.run.speed)?;
    }
    let reference = Generated::new().map_err(CliError::input)?;
    let index = reference.index();
    let flags = (
        Arc::new(AtomicBool::new(false)),
        Arc::new(AtomicBool::new(false)),
    );
    let cancel = Arc::new(AtomicBool::new(false));
    let mut opts = run_options(&a.run, None, Some(flags.clone()))?;
    opts.echo = !a.run.quiet && !a.run.tui;
    opts.cancel = Some(cancel.clone());
    let board = a.run.tui.then(|| Arc::new(Telemetry::new()));
    if let Some(b) = &board {
        opts.telemetry = Some(b.clone());
        opts.pace_speed = Some(a.run.speed);
    }
    // a simulated console run served to Foxglove is paced at --speed × real time
    opts.foxglove = live;
    if opts.foxglove.is_some() && opts.pace_speed.is_none() {
        opts.pace_speed = Some(a.run.speed);
    }
    let setup_line = a
        .run
        .setup
        .as_deref()
        .map(|s| format!("// setup: {s}\n"))
        .unwrap_or_default();
    let config = history_config().map_err(CliError::input)?;
    let history = Arc::new(Mutex::new(Vec::new()));
    let names = Arc::new(Mutex::new(Names::new(&reference, &[])));
    let terminal = Terminal::save();
    let (input_tx, input_rx) = channel::<Input>();
    let evaluating = Arc::new(AtomicBool::new(false));
    {
        let (evaluating, cancel, tx) = (evaluating.clone(), cancel.clone(), input_tx.clone());
        let _ = ctrlc::set_handler(move || {
            // during a command the first signal cancels it; any other ends the session
            if !evaluating.load(Ordering::SeqCst) || cancel.swap(true, Ordering::SeqCst) {
                let _ = tx.send(Input::Signal);
            }
        });
    }
    let started = start_front(
        &a,
        board.as_ref(),
        &flags,
        (input_tx, cancel, names.clone()),
        &history,
        &config,
    )?;
    let mut run = match OpenRun::open(Path::new("repl"), &setup_line, &opts) {
        Ok(Ok(r)) => r,
        Ok(Err(ended)) => {
            started.finish(&history, &config);
            terminal.restore();
            return summarize(ended, "emns repl", &a.run);
        }
        Err(e) => {
            started.finish(&history, &config);
            terminal.restore();
            return Err(CliError::input(e));
        }
    };
    let setup = run.session.setup().clone();
    names.lock().unwrap_or_else(|e| e.into_inner()).agents =
        setup.agents.iter().map(|x| x.name.clone()).collect();
    if let Err(e) = run.start_clock(&opts) {
        let out = run.end_before_start("the clock did not start", format!("error: {e}"));
        started.finish(&history, &config);
        terminal.restore();
        return summarize(out, "emns repl", &a.run);
    }
    let realtime = run.session.is_realtime();
    let console = Console::new(run, &setup.name, realtime);
    refresh(&names, &console);
    let front = &started.front;
    front.say(&format!(
        "emns repl on {} ({}, {}) — :help for help, Tab completes, Ctrl-D ends",
        setup.name,
        if console.session().simulated() {
            "simulated rig"
        } else {
            "hardware"
        },
        if realtime {
            "real time"
        } else {
            "lockstep: time advances with wait"
        }
    ));
    let (console, ended) = drive(console, &index, &names, front, &input_rx, &evaluating);
    let out = console.close(ended);
    // the front end leaves first: the summary goes to the normal screen
    started.finish(&history, &config);
    terminal.restore();
    summarize(out, "emns repl", &a.run)
}
