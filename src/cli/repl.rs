//! `emns repl`: an interactive console on a live rig — the terminal side of
//! `script::console` (which evaluates). A line editor (rustyline: editing, history in the
//! stores folder, multi-line input while brackets are open, completion of host functions,
//! methods, agent names, stdlib modules, map keys and variables) runs on its own thread and
//! hands each input to the script thread; `:help NAME` prints the reference entry
//! (`script::reference`), `:save FILE` the accepted commands as a script.
//!
//! Signals: Ctrl-C while a command is evaluated cancels that command (a long `wait` ends,
//! the run goes on; the agents keep balancing); a second one, or SIGTERM / SIGHUP at any
//! time, ends the session. At the prompt Ctrl-C clears the line. Ctrl-D, `:quit` and every
//! signal end the session through the usual controlled stop: coils ramped to zero, the
//! recording finalized, the summary of `emns script`.

use super::script::{run_options, summarize, RunArgs};
use super::CliError;
use crate::script::console::{is_complete, Console, Ended, Evaluated};
use crate::script::reference::Generated;
use crate::script::runner::OpenRun;
use rustyline::completion::{Completer, Pair};
use rustyline::highlight::Highlighter;
use rustyline::hint::Hinter;
use rustyline::validate::{ValidationContext, ValidationResult, Validator};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Mutex};

/// `emns repl`.
#[derive(clap::Args, Debug)]
pub struct ReplArgs {
    #[command(flatten)]
    run: RunArgs,
}

/// What the completer offers, refreshed before every prompt.
#[derive(Default)]
struct Names {
    functions: BTreeSet<String>,
    methods: BTreeSet<String>,
    agents: Vec<String>,
    modules: Vec<String>,
    keys: BTreeSet<String>,
    variables: Vec<String>,
    module_functions: BTreeSet<String>,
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
        let before = &line[..pos];
        let start = before
            .char_indices()
            .rev()
            .find(|(_, c)| !(c.is_alphanumeric() || *c == '_' || *c == '/' || *c == ':'))
            .map_or(0, |(i, c)| i + c.len_utf8());
        let word = &before[start..];
        let prev = before[..start].chars().next_back();
        let ctx = before[..start].trim_end();
        let pool: Vec<String> = if ctx.ends_with("agent(\"") {
            names.agents.clone()
        } else if ctx.ends_with("import \"") {
            names.modules.iter().map(|m| format!("emns/{m}")).collect()
        } else if prev == Some('.') {
            names.methods.iter().cloned().collect()
        } else if word.contains("::") {
            names.module_functions.iter().cloned().collect()
        } else if ctx.ends_with("#{") || ctx.ends_with(',') && before.contains("#{") {
            names.keys.iter().cloned().collect()
        } else {
            names
                .functions
                .iter()
                .chain(names.variables.iter())
                .cloned()
                .collect()
        };
        let mut out: Vec<Pair> = pool
            .into_iter()
            .filter(|n| n.starts_with(word))
            .map(|n| Pair {
                display: n.clone(),
                replacement: n,
            })
            .collect();
        out.dedup_by(|a, b| a.replacement == b.replacement);
        Ok((start, out))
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

/// `println!` that never panics: the console must reach its controlled stop even when its
/// stdout went away (a closed pipe, a lost terminal).
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

/// From the line editor's thread.
enum Input {
    Line(String),
    /// Ctrl-C at the prompt.
    Cleared,
    /// Ctrl-D or the terminal went away.
    End,
    /// SIGTERM, SIGHUP, or a second Ctrl-C during a command.
    Signal,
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

/// The console commands, for `:help`.
const CONSOLE_HELP: &str = "console commands:
  :help            this text and the reference's sections
  :help NAME       the reference entry: a function (setpoint), a method (agent.setpoint),
                   a stdlib function (release::sequential) or module (emns/release)
  :save FILE       the accepted commands as a runnable script (with its // setup: line)
  :quit            end the session (as Ctrl-D): coils ramped to zero, recording finalized
keys: Tab completes; Ctrl-C cancels the running command (the run goes on) or clears the
line; Ctrl-D ends the session; an open bracket continues the input on the next line";

fn help(index: &BTreeMap<String, String>, arg: &str) -> String {
    let name = arg.trim().trim_end_matches("()");
    if name.is_empty() {
        let mut groups: Vec<&str> = index
            .keys()
            .filter(|k| k.starts_with("emns/"))
            .map(String::as_str)
            .collect();
        groups.dedup();
        return format!(
            "{CONSOLE_HELP}\nthe reference (docs/script-api.md): rig(), rig.agent(name), agent.*, \
             agent.integrator.*, rig.sim().*, traj_*, wait, param, expect*, store_*; stdlib: {}",
            groups.join(", ")
        );
    }
    if let Some(t) = index.get(name) {
        return t.clone();
    }
    let keys: Vec<String> = index.keys().cloned().collect();
    match crate::script::check::did_you_mean(name, keys.iter()) {
        Some(k) => format!("no reference entry `{name}` — did you mean `{k}`? (:help {k})"),
        None => format!("no reference entry `{name}` — :help lists the sections"),
    }
}

fn refresh(names: &Arc<Mutex<Names>>, console: &Console) {
    let mut n = names.lock().unwrap_or_else(|e| e.into_inner());
    n.functions = console.callable();
    n.variables = console.variables();
}

fn history_file() -> PathBuf {
    crate::config::paths::state_dir()
        .dir
        .join("repl_history.txt")
}

/// The editor's thread: one `readline` per prompt the script thread sends.
fn editor_thread(
    names: Arc<Mutex<Names>>,
    prompts: Receiver<String>,
    inputs: Sender<Input>,
) -> Result<std::thread::JoinHandle<()>, CliError> {
    let config = rustyline::Config::builder()
        .auto_add_history(true)
        .max_history_size(10_000)
        .map_err(|e| CliError::input(format!("line editor: {e}")))?
        .build();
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

pub fn run(a: ReplArgs) -> Result<(), CliError> {
    if a.run.tui {
        return Err(CliError::input(
            "emns repl --tui: the live view and the prompt do not share a terminal yet — run `emns view` on the recording (--record) in a second terminal",
        ));
    }
    let reference = Generated::new().map_err(CliError::input)?;
    let index = reference.index();
    let (abort, hard) = (
        Arc::new(AtomicBool::new(false)),
        Arc::new(AtomicBool::new(false)),
    );
    let mut opts = run_options(&a.run, None, Some((abort.clone(), hard)))?;
    opts.echo = !a.run.quiet;
    let setup_line = a
        .run
        .setup
        .as_deref()
        .map(|s| format!("// setup: {s}\n"))
        .unwrap_or_default();
    let name = Path::new("repl");
    let mut run = match OpenRun::open(name, &setup_line, &opts).map_err(CliError::input)? {
        Ok(r) => r,
        Err(ended) => return summarize(ended, "emns repl", &a.run),
    };
    run.start_clock(&opts).map_err(CliError::input)?;
    let setup = run.session.setup().clone();
    let realtime = run.session.is_realtime();
    let console = Console::new(run, &setup.name, realtime);
    let names = Arc::new(Mutex::new(Names {
        methods: reference
            .host
            .iter()
            .filter(|e| e.this_type.is_some())
            .map(|e| e.name.clone())
            .collect(),
        agents: setup.agents.iter().map(|x| x.name.clone()).collect(),
        modules: reference.stdlib.iter().map(|m| m.name.clone()).collect(),
        module_functions: reference
            .stdlib
            .iter()
            .flat_map(|m| m.functions.iter().map(|f| f.name.clone()))
            .collect(),
        keys: [
            "paradigm",
            "allocation",
            "saturation",
            "field_t",
            "q",
            "r",
            "max_current_a",
            "amplitude",
            "freq_hz",
            "phase",
            "direction",
            "center_alpha",
            "center_beta",
            "from_alpha",
            "from_beta",
            "to_alpha",
            "to_beta",
            "at_s",
            "duration_s",
            "amp_alpha",
            "amp_beta",
            "freq_alpha_hz",
            "freq_beta_hz",
            "integrator_s",
            "settle_s",
            "tol",
            "min_s",
            "alpha",
            "beta",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        ..Names::default()
    }));
    refresh(&names, &console);
    let terminal = Terminal::save();
    let (prompt_tx, prompt_rx) = channel::<String>();
    let (input_tx, input_rx) = channel::<Input>();
    let evaluating = Arc::new(AtomicBool::new(false));
    {
        let (evaluating, cancel, tx) = (
            evaluating.clone(),
            console.session().cancel_flag(),
            input_tx.clone(),
        );
        let _ = ctrlc::set_handler(move || {
            // during a command the first signal cancels it; any other ends the session
            if !evaluating.load(Ordering::SeqCst) || cancel.swap(true, Ordering::SeqCst) {
                let _ = tx.send(Input::Signal);
            }
        });
    }
    let editor = editor_thread(names.clone(), prompt_rx, input_tx)?;
    say!(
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
    );
    let (console, ended) = repl_loop(console, &index, &names, &prompt_tx, &input_rx, &evaluating);
    drop(prompt_tx);
    terminal.restore();
    let out = console.close(ended);
    // the editor's thread ends with the prompt channel (or with the process, if a signal
    // came while it was reading)
    if editor.is_finished() {
        let _ = editor.join();
    }
    summarize(out, "emns repl", &a.run)
}

/// Prompt, read, evaluate until the session ends; returns the console and how it ended.
fn repl_loop(
    mut console: Console,
    index: &BTreeMap<String, String>,
    names: &Arc<Mutex<Names>>,
    prompts: &Sender<String>,
    inputs: &Receiver<Input>,
    evaluating: &AtomicBool,
) -> (Console, Ended) {
    loop {
        if let Some(why) = console.session().snapshot().stopped() {
            return (console, Ended::Stopped(why));
        }
        let t = console.session().time_s().unwrap_or(0.0);
        if prompts.send(format!("emns {t:.2} s> ")).is_err() {
            return (console, Ended::Asked);
        }
        let line = match inputs.recv() {
            Ok(Input::Line(l)) => l,
            Ok(Input::Cleared) => {
                say!("(Ctrl-C clears the line; Ctrl-D or :quit ends the session)");
                continue;
            }
            Ok(Input::End) | Err(_) => return (console, Ended::Asked),
            Ok(Input::Signal) => return (console, Ended::Signal),
        };
        let cmd = line.trim();
        if cmd.is_empty() {
            continue;
        }
        if let Some(rest) = cmd.strip_prefix(':') {
            let (word, arg) = rest.split_once(' ').unwrap_or((rest, ""));
            match word {
                "quit" | "q" | "exit" => return (console, Ended::Asked),
                "help" | "h" => say!("{}", help(index, arg)),
                "save" => {
                    let path = arg.trim();
                    if path.is_empty() {
                        say!(":save FILE — the file to write the script to");
                    } else {
                        match std::fs::write(path, console.script()) {
                            Ok(()) => say!("saved the session's commands to {path} (run it with `emns script {path}`)"),
                            Err(e) => say!("{path}: {e}"),
                        }
                    }
                }
                other => say!("unknown console command `:{other}` — :help lists them"),
            }
            continue;
        }
        evaluating.store(true, Ordering::SeqCst);
        let r = console.eval(&line);
        evaluating.store(false, Ordering::SeqCst);
        // a signal that came in while the command was cancelled ends the session now
        if let Ok(Input::Signal) = inputs.try_recv() {
            return (console, Ended::Signal);
        }
        match r {
            Evaluated::Value(Some(v)) => say!("= {v}"),
            Evaluated::Value(None) => {}
            Evaluated::Error(e) => say!("error: {e}"),
            Evaluated::Cancelled => say!("cancelled (Ctrl-C) — the run goes on"),
            Evaluated::Stopped(why) => {
                say!("the run stopped: {why}");
                return (console, Ended::Stopped(why));
            }
        }
        refresh(names, &console);
    }
}
