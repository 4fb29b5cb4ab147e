//! `emns check`: static validation of a script without running it — syntax and strict
//! variables (the compiler), then API-level checks on the source: every called function
//! exists (host API, Rhai built-ins, the script's own and its modules' functions; "did you
//! mean …" otherwise), agent names exist in the setup, paradigms and allocation names are
//! known. Each finding names the line and the fix; [`Finding`] carries file, line, column,
//! severity, message and suggestion for `emns check --format json` (editors, CI annotations).

use crate::allocation::STRATEGY_NAMES;
use crate::config::setup::Setup;
use std::collections::BTreeSet;

const KEYWORDS: &[&str] = &[
    "if",
    "else",
    "while",
    "loop",
    "for",
    "in",
    "switch",
    "fn",
    "return",
    "throw",
    "try",
    "catch",
    "import",
    "export",
    "as",
    "let",
    "const",
    "do",
    "until",
    "break",
    "continue",
    "Fn",
    "call",
    "curry",
    "is_def_var",
    "is_def_fn",
    "type_of",
    "print",
    "debug",
    "eval",
    "this",
    "global",
    "private",
    "is_shared",
    "true",
    "false",
];

/// Edit distance with adjacent transpositions (optimal string alignment).
fn levenshtein(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut d = vec![vec![0usize; b.len() + 1]; a.len() + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for j in 0..=b.len() {
        d[0][j] = j;
    }
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            d[i][j] = (d[i - 1][j] + 1)
                .min(d[i][j - 1] + 1)
                .min(d[i - 1][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                d[i][j] = d[i][j].min(d[i - 2][j - 2] + 1);
            }
        }
    }
    d[a.len()][b.len()]
}

/// The closest known name, if it is close.
pub fn did_you_mean<'a>(name: &str, known: impl Iterator<Item = &'a String>) -> Option<String> {
    known
        .map(|k| (levenshtein(name, k), k))
        .filter(|(d, _)| *d <= 2.max(name.len() / 4))
        .min_by_key(|(d, _)| *d)
        .map(|(_, k)| k.clone())
}

/// Names of callable functions from signatures like `name(a: T) -> U`.
pub fn names_from_signatures(sigs: &[String]) -> BTreeSet<String> {
    sigs.iter()
        .filter_map(|s| s.split('(').next())
        .map(|n| n.trim().rsplit(' ').next().unwrap_or("").to_string())
        .filter(|n| !n.is_empty())
        .collect()
}

/// Every function a script can call: the engine's (host API, stdlib) and its own.
pub fn callable_names(engine: &rhai::Engine, src: &str) -> BTreeSet<String> {
    let mut known = names_from_signatures(&engine.gen_fn_signatures(true));
    known.extend(defined_functions(src));
    known
}

/// Script-defined function names (`fn name(`) in a source.
pub fn defined_functions(src: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for (i, _) in src.match_indices("fn ") {
        if i > 0
            && src[..i]
                .chars()
                .last()
                .is_some_and(|c| c.is_alphanumeric() || c == '_')
        {
            continue;
        }
        let rest = &src[i + 3..];
        let name: String = rest
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        if !name.is_empty() {
            out.insert(name);
        }
    }
    out
}

fn strip_comments_and_strings(line: &str) -> String {
    let mut out = String::new();
    let mut in_str: Option<char> = None;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match in_str {
            Some(q) => {
                if c == '\\' {
                    chars.next();
                } else if c == q {
                    in_str = None;
                }
                out.push(' ');
            }
            None => {
                if c == '/' && chars.peek() == Some(&'/') {
                    break;
                }
                if c == '"' || c == '`' {
                    in_str = Some(c);
                    out.push(' ');
                } else {
                    out.push(c);
                }
            }
        }
    }
    out
}

/// How bad a finding is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    /// The script cannot run as written.
    Error,
    /// It may run, but probably not as meant.
    Warning,
}

/// One diagnostic of `emns check`: where (1-based line and column; 0: the whole file), how
/// bad, what, and the fix.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Finding {
    /// The script as given on the command line.
    pub file: String,
    /// 1-based line (0: not tied to a line).
    pub line: usize,
    /// 1-based column in characters (0: the whole line).
    pub column: usize,
    /// Error or warning.
    pub severity: Severity,
    /// What is wrong (`unknown function `relase``).
    pub message: String,
    /// The fix, when one is known (`did you mean `release`?`).
    pub suggestion: Option<String>,
}

impl std::fmt::Display for Finding {
    /// `file:line: message — suggestion`, the form compilers print.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}: {}", self.file, self.line, self.message)?;
        if let Some(s) = &self.suggestion {
            write!(f, " — {s}")?;
        }
        Ok(())
    }
}

/// Check calls, agents, paradigms and allocation names; returns the findings in source order.
pub fn check_source(
    src: &str,
    file: &str,
    known: &BTreeSet<String>,
    setup: &Setup,
) -> Vec<Finding> {
    let mut findings = Vec::new();
    let agents: Vec<String> = setup.agents.iter().map(|a| a.name.clone()).collect();
    for (ln, raw) in src.lines().enumerate() {
        let line = strip_comments_and_strings(raw);
        let bytes: Vec<char> = line.chars().collect();
        let mut i = 0;
        while i < bytes.len() {
            if bytes[i].is_alphabetic() || bytes[i] == '_' {
                let start = i;
                while i < bytes.len() && (bytes[i].is_alphanumeric() || bytes[i] == '_') {
                    i += 1;
                }
                let name: String = bytes[start..i].iter().collect();
                let prev = if start > 0 { bytes[start - 1] } else { ' ' };
                let module_call = start >= 2 && bytes[start - 1] == ':' && bytes[start - 2] == ':';
                let is_def = line[..line.char_indices().nth(start).map(|(b, _)| b).unwrap_or(0)]
                    .trim_end()
                    .ends_with("fn");
                if i < bytes.len()
                    && bytes[i] == '('
                    && !module_call
                    && !is_def
                    && !KEYWORDS.contains(&name.as_str())
                    && !known.contains(&name)
                    && prev != '#'
                {
                    let hint = did_you_mean(&name, known.iter())
                        .map(|k| format!("did you mean `{k}`?"))
                        .unwrap_or_else(|| "see docs/script-api.md (or `emns doc`)".into());
                    findings.push(Finding {
                        file: file.to_string(),
                        line: ln + 1,
                        column: start + 1,
                        severity: Severity::Error,
                        message: format!("unknown function `{name}`"),
                        suggestion: Some(hint),
                    });
                }
            } else {
                i += 1;
            }
        }
        // literal arguments
        for (key, pat) in [
            ("agent", ".agent(\""),
            ("paradigm", "paradigm: \""),
            ("allocation", "allocation: \""),
        ] {
            let mut rest = raw;
            let mut offset = 0;
            while let Some(p) = rest.find(pat) {
                let after = &rest[p + pat.len()..];
                let val: String = after.chars().take_while(|c| *c != '"').collect();
                let ok = match key {
                    "agent" => agents.contains(&val),
                    "paradigm" => val == "torque" || val == "field",
                    _ => STRATEGY_NAMES.contains(&val.as_str()),
                };
                if !ok {
                    let choices = match key {
                        "agent" => agents
                            .iter()
                            .map(|a| format!("`{a}`"))
                            .collect::<Vec<_>>()
                            .join(", "),
                        "paradigm" => "\"torque\", \"field\"".into(),
                        _ => STRATEGY_NAMES.join(", "),
                    };
                    let known_vals: Vec<String> = match key {
                        "agent" => agents.clone(),
                        "paradigm" => vec!["torque".into(), "field".into()],
                        _ => STRATEGY_NAMES.iter().map(|s| s.to_string()).collect(),
                    };
                    let hint = did_you_mean(&val, known_vals.iter())
                        .map(|k| format!("did you mean \"{k}\"? "))
                        .unwrap_or_default();
                    let allowed = if key == "agent" {
                        format!("setup {} has", setup.name)
                    } else {
                        "allowed".to_string()
                    };
                    let col = raw[..offset + p + pat.len()].chars().count() + 1;
                    findings.push(Finding {
                        file: file.to_string(),
                        line: ln + 1,
                        column: col,
                        severity: Severity::Error,
                        message: format!("unknown {key} \"{val}\""),
                        suggestion: Some(format!("{hint}{allowed}: {choices}")),
                    });
                }
                let consumed = p + pat.len() + val.len().min(after.len());
                offset += consumed;
                rest = &after[val.len().min(after.len())..];
            }
        }
    }
    findings
}
