//! The interactive console's evaluator (`emns repl`): one open run ([`OpenRun`]) and the
//! commands typed into it, evaluated one by one on the script thread with everything a
//! script has — the same engine, host API, stdlib, preflights, limits and operator. The
//! terminal side (line editor, signals) is `cli::repl`'s; this module has no I/O but the
//! saved script.
//!
//! Invariants: variables persist in one scope; functions defined at the prompt persist (the
//! accepted definitions are merged into every later command's AST); `import`s persist (the
//! accepted import statements are prepended to every later command — modules are compiled
//! once per engine, so a re-import costs a cache lookup). Every accepted command and its
//! result go to the recording (`/script/log`, level `repl`); a command that fails or is
//! cancelled is logged too, but not accepted. [`Console::script`] is a runnable script of the
//! accepted commands, with the `// setup:` line, and — so that the saved script reproduces
//! the session — the run time each command let pass that no command accounts for: on a
//! real-time rig the time between commands, in lockstep what a cancelled or failed `wait`
//! had already run, written as `wait(…)`.

use super::api::Shared;
use super::engine::{render_eval, render_parse};
use super::runner::{classify, OpenRun, RunOutcome};
use crate::runtime::safety::StopReason;
use rhai::{Dynamic, Scope, AST};
use std::collections::BTreeSet;

/// What one command did.
#[derive(Clone, Debug, PartialEq)]
pub enum Evaluated {
    /// Accepted; its value as shown (`None`: no value, e.g. `()`).
    Value(Option<String>),
    /// Refused or failed: the rendered error (the run goes on).
    Error(String),
    /// Cancelled by Ctrl-C (the run goes on).
    Cancelled,
    /// The run has stopped (a safety stop, the operator, a lost link): the console ends.
    Stopped(String),
}

/// How a console session ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Ended {
    /// Ctrl-D or `:quit`.
    Asked,
    /// SIGTERM, SIGHUP or a second Ctrl-C.
    Signal,
    /// The operator aborted (or zeroed) the run from the live view.
    Aborted,
    /// The run stopped by itself (a safety stop, a lost link): why.
    Stopped(String),
}

/// One line of the saved script.
#[derive(Clone, Debug, PartialEq)]
enum Saved {
    /// An accepted command.
    Command(String),
    /// Run time no command accounts for (s).
    Wait(f64),
    /// A comment (a cancelled or failed command, for the reader).
    Note(String),
}

/// The console's state.
pub struct Console {
    run: OpenRun,
    scope: Scope<'static>,
    functions: AST,
    imports: Vec<String>,
    saved: Vec<Saved>,
    setup_name: String,
    count: usize,
    realtime: bool,
    /// Run time after the last command (s).
    last_end_s: f64,
}

/// Whether `src` is a complete input: every `(`, `[`, `{` and `#{` closed and no string or
/// block comment left open (otherwise the line editor asks for more lines).
pub fn is_complete(src: &str) -> bool {
    let mut depth: i64 = 0;
    let mut chars = src.chars().peekable();
    let mut in_str: Option<char> = None;
    let mut block = 0usize;
    while let Some(c) = chars.next() {
        if block > 0 {
            if c == '*' && chars.peek() == Some(&'/') {
                chars.next();
                block -= 1;
            } else if c == '/' && chars.peek() == Some(&'*') {
                chars.next();
                block += 1;
            }
            continue;
        }
        if let Some(q) = in_str {
            if c == '\\' {
                chars.next();
            } else if c == q {
                in_str = None;
            }
            continue;
        }
        match c {
            '"' | '`' => in_str = Some(c),
            '/' if chars.peek() == Some(&'/') => {
                // a line comment: skip to the end of the line
                for d in chars.by_ref() {
                    if d == '\n' {
                        break;
                    }
                }
            }
            '/' if chars.peek() == Some(&'*') => {
                chars.next();
                block += 1;
            }
            '(' | '[' | '{' => depth += 1,
            ')' | ']' | '}' => depth -= 1,
            _ => {}
        }
    }
    // a backtick string may span lines; a double-quoted one may not (the parser says so)
    depth <= 0 && block == 0 && in_str != Some('`')
}

/// Whether a statement is an `import` (kept for every later command).
fn is_import(stmt: &str) -> bool {
    let t = stmt.trim_start();
    t.starts_with("import ") && !t.contains('\n')
}

impl Console {
    /// A console on `run` (its clock started), for the setup `setup_name`.
    pub fn new(run: OpenRun, setup_name: &str, realtime: bool) -> Console {
        let last_end_s = run.session.time_s().unwrap_or(0.0);
        Console {
            run,
            scope: Scope::new(),
            functions: AST::empty(),
            imports: Vec::new(),
            saved: Vec::new(),
            setup_name: setup_name.to_string(),
            count: 0,
            realtime,
            last_end_s,
        }
    }

    /// The script's handle (the prompt shows the run time; the view reads the session).
    pub fn session(&self) -> &Shared {
        &self.run.session
    }

    /// The variables defined so far (for completion).
    pub fn variables(&self) -> Vec<String> {
        self.scope.iter().map(|(n, _, _)| n.to_string()).collect()
    }

    /// The functions a command can call (host API, rhai's, the ones defined here).
    pub fn callable(&self) -> BTreeSet<String> {
        let mut s = self.run.sources.functions.clone();
        s.extend(self.functions.iter_functions().map(|f| f.name.to_string()));
        s
    }

    fn time_s(&self) -> f64 {
        self.run.session.time_s().unwrap_or(self.last_end_s)
    }

    /// Evaluate one complete input.
    pub fn eval(&mut self, src: &str) -> Evaluated {
        self.count += 1;
        let at = format!("repl:{}", self.count);
        let s = self.run.session.clone();
        if let Some(why) = s.snapshot().stopped() {
            return Evaluated::Stopped(why);
        }
        let _ = s.record_log("repl", &at, &format!("> {}", src.trim_end()));
        let t_start = self.time_s();
        let gap_s = t_start - self.last_end_s;
        s.cancel_flag()
            .store(false, std::sync::atomic::Ordering::SeqCst);
        let text = format!("{}{src}", self.prelude());
        self.run.sources.main = (at.clone(), text.clone());
        self.run.sources.functions = self.callable();
        let outcome = match self.run.engine.compile_with_scope(&self.scope, &text) {
            Err(e) => Evaluated::Error(render_parse(&e, &self.run.sources)),
            Ok(mut ast) => {
                ast.set_source(at.clone());
                let merged = self.functions.merge(&ast);
                let engine = &self.run.engine;
                let scope = &mut self.scope;
                let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    engine.eval_ast_with_scope::<Dynamic>(scope, &merged)
                }));
                match r {
                    Ok(Ok(v)) => {
                        self.functions = self.functions.merge(&ast.clone_functions_only());
                        Evaluated::Value(show(&v))
                    }
                    Ok(Err(e)) => {
                        let rendered = render_eval(&e, &self.run.sources);
                        if let Some(why) = s.snapshot().stopped() {
                            Evaluated::Stopped(why)
                        } else if rendered.contains(super::session::CANCELLED) {
                            Evaluated::Cancelled
                        } else {
                            Evaluated::Error(rendered)
                        }
                    }
                    Err(p) => {
                        let (_, e, _) = classify(Err(p), &s, &self.run.sources);
                        Evaluated::Error(e.unwrap_or_else(|| "internal panic".into()))
                    }
                }
            }
        };
        let t_end = self.time_s();
        match &outcome {
            Evaluated::Value(v) => {
                if self.realtime && gap_s > 0.5 * self.period_s() {
                    self.saved.push(Saved::Wait(gap_s));
                }
                for stmt in split_imports(src) {
                    if !self.imports.contains(&stmt) {
                        self.imports.push(stmt);
                    }
                }
                self.saved.push(Saved::Command(src.trim_end().to_string()));
                let shown = v.clone().unwrap_or_else(|| "()".into());
                let _ = s.record_log("repl", &at, &format!("= {shown}"));
            }
            Evaluated::Error(e) | Evaluated::Stopped(e) => {
                self.note_unaccepted(src, "failed", t_start, t_end, gap_s);
                let _ = s.record_log("repl", &at, &format!("error: {}", first_line(e)));
            }
            Evaluated::Cancelled => {
                self.note_unaccepted(src, "cancelled", t_start, t_end, gap_s);
                let _ = s.record_log("repl", &at, "cancelled (Ctrl-C)");
            }
        }
        self.last_end_s = t_end;
        outcome
    }

    fn period_s(&self) -> f64 {
        self.run
            .session
            .clock(None)
            .map(|(_, dt, _)| dt)
            .unwrap_or(0.005)
    }

    /// A command that was not accepted: a comment in the saved script, and the run time it
    /// let pass (and, in real time, the time before it) as a `wait`.
    fn note_unaccepted(&mut self, src: &str, what: &str, t_start: f64, t_end: f64, gap_s: f64) {
        let dt = self.period_s();
        let passed = if self.realtime {
            t_end - t_start + gap_s
        } else {
            t_end - t_start
        };
        for l in src.trim_end().lines() {
            self.saved.push(Saved::Note(format!("{what}: {l}")));
        }
        if passed > 0.5 * dt {
            self.saved.push(Saved::Wait(passed));
        }
    }

    /// The accepted imports, one per line (prepended to every command).
    fn prelude(&self) -> String {
        self.imports.iter().map(|i| format!("{i}\n")).collect()
    }

    /// The session's accepted commands as a runnable script.
    pub fn script(&self) -> String {
        let dt = self.period_s();
        let mut out = format!(
            "// setup: {}\n// saved by `emns repl`: the accepted commands in order; `wait`s stand for the\n// run time no command accounts for (between commands on a real-time rig, or what a\n// cancelled or failed command let pass)\n",
            self.setup_name
        );
        for s in &self.saved {
            match s {
                Saved::Command(c) => {
                    out.push_str(c);
                    if !c.ends_with(';') && !c.ends_with('}') {
                        out.push(';');
                    }
                    out.push('\n');
                }
                Saved::Wait(t) => {
                    // whole periods: the lockstep run takes round(t / dt) ticks
                    let ticks = (t / dt).round();
                    out.push_str(&format!("wait({});\n", fmt_s(ticks * dt)));
                }
                Saved::Note(n) => out.push_str(&format!("// {n}\n")),
            }
        }
        out
    }

    /// End the session through the usual controlled stop (coils ramped to zero, recording
    /// finalized). Exit code 0 when it ended as asked (Ctrl-D, `:quit`) with no failed
    /// expectation; 1 when an expectation failed, a signal ended it, or the run had stopped
    /// itself (`stopped`: why), or the operator aborted it from the view.
    pub fn close(self, ended: Ended) -> RunOutcome {
        let session = self.run.session.clone();
        let failed = session.ledger().failures().next().is_some();
        let (code, error, reason) = match ended {
            Ended::Asked => (i32::from(failed), None, StopReason::Completed),
            Ended::Signal => (
                1,
                Some("the console was ended by a signal".to_string()),
                StopReason::Interrupt,
            ),
            Ended::Aborted => (
                1,
                Some("the operator aborted the run from the live view".to_string()),
                StopReason::Interrupt,
            ),
            Ended::Stopped(why) => (1, Some(why), StopReason::Completed),
        };
        self.run.close(code, error, reason)
    }
}

/// A seconds value as Rhai reads it back exactly enough (`2.5`, `0.005`).
fn fmt_s(t: f64) -> String {
    let s = format!("{t:.6}");
    let s = s.trim_end_matches('0');
    if s.ends_with('.') {
        format!("{s}0")
    } else {
        s.to_string()
    }
}

fn first_line(s: &str) -> &str {
    s.lines().next().unwrap_or("")
}

/// The `import` statements of an accepted input.
fn split_imports(src: &str) -> Vec<String> {
    src.split(';')
        .map(str::trim)
        .filter(|s| is_import(s))
        .map(|s| format!("{s};"))
        .collect()
}

/// A value as the console shows it (`None` for `()`).
fn show(v: &Dynamic) -> Option<String> {
    if v.is_unit() {
        return None;
    }
    if let Some(s) = v.clone().try_cast::<rhai::ImmutableString>() {
        return Some(format!("{s:?}"));
    }
    Some(v.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn open_brackets_strings_and_comments_ask_for_more() {
        assert!(is_complete("let x = 1;"));
        assert!(!is_complete("fn f(a) {"));
        assert!(is_complete("fn f(a) {\n a + 1\n}"));
        assert!(!is_complete("let m = #{ a: [1, 2"));
        assert!(is_complete("print(\"(\");"));
        assert!(is_complete("x // (unclosed in a comment"));
        assert!(!is_complete("/* a block"));
        assert!(!is_complete("let s = `multi"));
        assert!(is_complete(""));
    }

    #[test]
    fn imports_are_split_out_and_seconds_read_back() {
        assert_eq!(
            split_imports("import \"emns/release\" as release; release::single(a, #{})"),
            vec!["import \"emns/release\" as release;".to_string()]
        );
        assert!(split_imports("let x = 1;").is_empty());
        assert_eq!(fmt_s(2.5), "2.5");
        assert_eq!(fmt_s(3.0), "3.0");
        assert_eq!(fmt_s(0.005), "0.005");
    }
}
