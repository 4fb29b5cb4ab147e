//! The console's session loop (`emns repl`), for either front end: prompt, read, evaluate,
//! answer — the console commands (`:help`, `:save`, `:quit`) included — until the session
//! ends, and how it ended. The front ends (`cli::repl`'s line editor, the live view's pane in
//! `tui::console_pane`) only edit text and show what they are sent ([`Front`]).
//!
//! Invariants: a signal or an abort that came in during a command ends the session right
//! after it; nothing here touches the terminal's modes (the front ends do).

use super::console::{Console, Ended, Evaluated};
use super::prompt::{help, Names};
use crate::tui::console_pane::{Input, ToFront};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, Sender};
use std::sync::{Arc, Mutex};

/// `println!` that never panics: the console must reach its controlled stop even when its
/// stdout went away (a closed pipe, a lost terminal).
fn print_line(text: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stdout(), "{text}");
}

/// Where the console's output and prompts go: the line editor's thread, or the view's pane.
pub enum Front {
    /// Prompts to the editor's thread; text straight to stdout.
    Editor(Sender<String>),
    /// Text and prompts to the pane.
    Pane(Sender<ToFront>),
}

impl Front {
    pub fn say(&self, text: &str) {
        match self {
            Front::Editor(_) => print_line(text),
            Front::Pane(tx) => {
                let _ = tx.send(ToFront::Say(text.to_string()));
            }
        }
    }

    /// The run log's lines from `from` on (prints, expectations, warnings) for the pane: the
    /// plain terminal has seen them echoed as they came; the console's own lines are left out.
    pub fn show_log(&self, console: &Console, from: usize) {
        if let Front::Pane(_) = self {
            let lines: Vec<String> = console.session().ledger().log[from..]
                .iter()
                .filter(|l| !l.contains("] repl "))
                .cloned()
                .collect();
            for l in lines {
                self.say(&l);
            }
        }
    }

    /// Ask for the next input; false when the front end has gone.
    pub fn prompt(&self, p: String) -> bool {
        match self {
            Front::Editor(tx) => tx.send(p).is_ok(),
            Front::Pane(tx) => tx.send(ToFront::Prompt(p)).is_ok(),
        }
    }
}

/// Take the session's present functions and variables for completion.
pub fn refresh(names: &Arc<Mutex<Names>>, console: &Console) {
    names
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .refresh(console);
}

/// Prompt, read, evaluate until the session ends; returns the console and how it ended.
pub fn drive(
    mut console: Console,
    index: &BTreeMap<String, String>,
    names: &Arc<Mutex<Names>>,
    front: &Front,
    inputs: &Receiver<Input>,
    evaluating: &AtomicBool,
) -> (Console, Ended) {
    loop {
        if let Some(why) = console.session().snapshot().stopped() {
            return (console, Ended::Stopped(why));
        }
        let t = console.session().time_s().unwrap_or(0.0);
        if !front.prompt(format!("emns {t:.2} s> ")) {
            return (console, Ended::Asked);
        }
        let line = match inputs.recv() {
            Ok(Input::Line(l)) => l,
            Ok(Input::Cleared) => {
                front.say("(Ctrl-C clears the line; Ctrl-D or :quit ends the session)");
                continue;
            }
            Ok(Input::End) | Err(_) => return (console, Ended::Asked),
            Ok(Input::Signal) => return (console, Ended::Signal),
            Ok(Input::Abort) => return (console, Ended::Aborted),
        };
        let cmd = line.trim();
        if cmd.is_empty() {
            continue;
        }
        if let Some(rest) = cmd.strip_prefix(':') {
            let (word, arg) = rest.split_once(' ').unwrap_or((rest, ""));
            match word {
                "quit" | "q" | "exit" => return (console, Ended::Asked),
                "help" | "h" => front.say(&help(index, arg)),
                "save" => front.say(&save(&console, arg.trim())),
                other => front.say(&format!(
                    "unknown console command `:{other}` — :help lists them"
                )),
            }
            continue;
        }
        let log_from = console.session().ledger().log.len();
        evaluating.store(true, Ordering::SeqCst);
        let r = console.eval(&line);
        evaluating.store(false, Ordering::SeqCst);
        front.show_log(&console, log_from);
        // a signal that came in while the command was cancelled ends the session now
        match inputs.try_recv() {
            Ok(Input::Signal) => return (console, Ended::Signal),
            Ok(Input::Abort) => return (console, Ended::Aborted),
            _ => {}
        }
        match r {
            Evaluated::Value(Some(v)) => front.say(&format!("= {v}")),
            Evaluated::Value(None) => {}
            Evaluated::Error(e) => front.say(&format!("error: {e}")),
            Evaluated::Cancelled => front.say("cancelled (Ctrl-C) — the run goes on"),
            Evaluated::Stopped(why) => {
                front.say(&format!("the run stopped: {why}"));
                return (console, Ended::Stopped(why));
            }
        }
        refresh(names, &console);
    }
}

/// `:save FILE`: write the session's script; what to tell the user.
fn save(console: &Console, path: &str) -> String {
    if path.is_empty() {
        return ":save FILE — the file to write the script to".into();
    }
    match std::fs::write(path, console.script()) {
        Ok(()) => {
            format!("saved the session's commands to {path} (run it with `emns script {path}`)")
        }
        Err(e) => format!("{path}: {e}"),
    }
}
