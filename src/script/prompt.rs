//! The language's side of the console's prompt (`emns repl`): the completion rules
//! ([`Names`], [`complete`]) and the `:help` lookup ([`help`]). A front end (the line editor
//! in the plain terminal, the console pane of the live view, `tui::console_pane`) only edits
//! text; what it offers comes from here, so both behave alike.
//!
//! Invariants: completion candidates come from the engine's registrations, the generated
//! reference, the setup and the API's key lists (`api::rig::CONTROL_KEYS`, …) — nothing
//! here lists a name by hand.

use super::console::Console;
use super::reference::Generated;
use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

/// What completion offers; the session-dependent parts are refreshed before each prompt.
#[derive(Clone, Debug, Default)]
pub struct Names {
    /// Host and script functions callable at the top level.
    pub functions: BTreeSet<String>,
    /// Methods and properties (after a `.`).
    pub methods: BTreeSet<String>,
    /// The setup's agents (inside `agent("`).
    pub agents: Vec<String>,
    /// Stdlib modules (inside `import "`, offered as `emns/<name>`).
    pub modules: Vec<String>,
    /// Map keys the API and the stdlib accept (after `#{` or a `,` inside one).
    pub keys: BTreeSet<String>,
    /// The session's variables.
    pub variables: Vec<String>,
    /// Stdlib functions (`release::single`).
    pub module_functions: BTreeSet<String>,
}

impl Names {
    /// The fixed part: methods, modules and their functions from the reference, agents from
    /// the setup, map keys from the API's lists and the stdlib's option reads.
    pub fn new(reference: &Generated, agents: &[String]) -> Names {
        use super::api::{rig, traj};
        let api_keys = [
            rig::CONTROL_KEYS,
            rig::LIMIT_KEYS,
            traj::STEP_KEYS,
            traj::RAMP_KEYS,
            traj::CIRCLE_KEYS,
            traj::LISSAJOUS_KEYS,
        ];
        Names {
            methods: reference
                .host
                .iter()
                .filter(|e| e.this_type.is_some())
                .map(|e| e.name.clone())
                .collect(),
            agents: agents.to_vec(),
            modules: reference.stdlib.iter().map(|m| m.name.clone()).collect(),
            module_functions: reference
                .stdlib
                .iter()
                .flat_map(|m| m.functions.iter().map(|f| f.name.clone()))
                .collect(),
            keys: api_keys
                .iter()
                .flat_map(|ks| ks.iter().map(|k| k.to_string()))
                .chain(reference.stdlib.iter().flat_map(|m| m.option_keys.clone()))
                .collect(),
            ..Names::default()
        }
    }

    /// Take the session's present functions and variables.
    pub fn refresh(&mut self, console: &Console) {
        self.functions = console.callable();
        self.variables = console.variables();
    }
}

/// Completion at byte `pos` of `line`: the byte where the completed word starts and the
/// candidates (sorted, distinct) that extend it.
pub fn complete(names: &Names, line: &str, pos: usize) -> (usize, Vec<String>) {
    let pos = pos.min(line.len());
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
    let mut out: Vec<String> = pool.into_iter().filter(|n| n.starts_with(word)).collect();
    out.sort();
    out.dedup();
    (start, out)
}

/// The console commands, for `:help`.
pub const CONSOLE_HELP: &str = "console commands:
  :help            this text and the reference's sections
  :help NAME       the reference entry: a function (setpoint), a method (agent.setpoint),
                   a stdlib function (release::sequential) or module (emns/release)
  :save FILE       the accepted commands as a runnable script (with its // setup: line)
  :quit            end the session (as Ctrl-D): coils ramped to zero, recording finalized
keys: Tab completes; Ctrl-C cancels the running command (the run goes on) or clears the
line; Ctrl-D ends the session; an open bracket continues the input on the next line";

/// With `--tui`: the keys of the view beside the prompt.
pub const VIEW_KEYS_HELP: &str = "with --tui: Esc gives the keys to the view (q abort, z zero, space pause, \
r confirm a release, Tab focus, ? help) and Esc again back to the prompt; PageUp/PageDown scroll \
this pane; while a command runs, what you enter is queued for the next prompts, and Enter on an empty line confirms an open release prompt";

/// `:help ARG`: the console's help and the reference's sections, or one entry (with a
/// did-you-mean when there is none of that name).
pub fn help(index: &BTreeMap<String, String>, arg: &str) -> String {
    let name = arg.trim().trim_end_matches("()");
    if name.is_empty() {
        let mut groups: Vec<&str> = index
            .keys()
            .filter(|k| k.starts_with("emns/"))
            .map(String::as_str)
            .collect();
        groups.dedup();
        return format!(
            "{CONSOLE_HELP}\n{VIEW_KEYS_HELP}\nthe reference (docs/script-api.md): rig(), rig.agent(name), agent.*, \
             agent.integrator.*, rig.sim().*, traj_*, wait, param, expect*, store_*; stdlib: {}",
            groups.join(", ")
        );
    }
    if let Some(t) = index.get(name) {
        return t.clone();
    }
    let keys: Vec<String> = index.keys().cloned().collect();
    match super::check::did_you_mean(name, keys.iter()) {
        Some(k) => format!("no reference entry `{name}` — did you mean `{k}`? (:help {k})"),
        None => format!("no reference entry `{name}` — :help lists the sections"),
    }
}

/// The line editor's settings (history size); the pane reads and writes the same file.
pub fn history_config() -> Result<rustyline::Config, String> {
    Ok(rustyline::Config::builder()
        .auto_add_history(true)
        .max_history_size(10_000)
        .map_err(|e| format!("line editor: {e}"))?
        .build())
}

/// The history file's entries, oldest first (none when there is no file yet).
pub fn load_history(config: &rustyline::Config) -> Vec<String> {
    use rustyline::history::History;
    let mut h = rustyline::history::FileHistory::with_config(config);
    let _ = h.load(&history_file());
    h.iter().cloned().collect()
}

/// Write `entries` (oldest first) as the history file.
pub fn save_history(config: &rustyline::Config, entries: &[String]) {
    use rustyline::history::History;
    let mut h = rustyline::history::FileHistory::with_config(config);
    for e in entries {
        let _ = h.add(e);
    }
    let path = history_file();
    if let Some(d) = path.parent() {
        let _ = std::fs::create_dir_all(d);
    }
    let _ = h.save(&path);
}

/// `repl_history.txt` in the stores folder.
pub fn history_file() -> PathBuf {
    crate::config::paths::state_dir()
        .dir
        .join("repl_history.txt")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names() -> Names {
        Names {
            functions: ["rig", "wait", "warm_start"].map(String::from).into(),
            methods: ["setpoint", "set_gains", "release"]
                .map(String::from)
                .into(),
            agents: vec!["left".into(), "right".into()],
            modules: vec!["release".into(), "gravity".into()],
            keys: ["amplitude", "at_s", "freq_hz"].map(String::from).into(),
            variables: vec!["w".into()],
            module_functions: ["release::single", "release::sequential"]
                .map(String::from)
                .into(),
        }
    }

    #[test]
    fn completion_follows_the_context() {
        let n = names();
        assert_eq!(
            complete(&n, "wa", 2),
            (0, vec!["wait".into(), "warm_start".into()])
        );
        assert_eq!(complete(&n, "let a = rig().agent(\"l", 22).1, vec!["left"]);
        assert_eq!(
            complete(&n, "a.set", 5),
            (2, vec!["set_gains".into(), "setpoint".into()])
        );
        assert_eq!(complete(&n, "import \"emns/r", 14).1, vec!["emns/release"]);
        assert_eq!(
            complete(&n, "release::s", 10).1,
            vec!["release::sequential", "release::single"]
        );
        assert_eq!(
            complete(&n, "traj_circle(#{ amplitude: 0.1, f", 32).1,
            vec!["freq_hz"]
        );
        assert_eq!(complete(&n, "w", 1).1, vec!["w", "wait", "warm_start"]);
        assert!(complete(&n, "zzz", 3).1.is_empty());
    }

    #[test]
    fn the_fixed_names_come_from_the_engine_the_api_and_the_stdlib() {
        let reference = Generated::new().expect("reference");
        let n = Names::new(&reference, &["left".to_string()]);
        for k in [
            "paradigm",
            "max_current_a",
            "at_s",
            "freq_alpha_hz",
            "settle_s",
            "integrator_s",
        ] {
            assert!(n.keys.contains(k), "key {k} missing from {:?}", n.keys);
        }
        assert!(n.methods.contains("setpoint"));
        assert!(n.module_functions.contains("release::sequential"));
        assert!(n.modules.iter().any(|m| m == "release"));
    }

    #[test]
    fn help_finds_an_entry_or_suggests_one() {
        let mut index = BTreeMap::new();
        index.insert("setpoint".to_string(), "set the setpoint".to_string());
        index.insert("emns/release".to_string(), "module".to_string());
        assert_eq!(help(&index, "setpoint()"), "set the setpoint");
        assert!(help(&index, "setpont").contains("did you mean `setpoint`"));
        let all = help(&index, "");
        assert!(all.contains(":save FILE") && all.contains("emns/release"));
    }
}
