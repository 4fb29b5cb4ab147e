//! The script side of a run (ARCHITECTURE §4): the run log, marks, expectations, declared
//! parameters with their `--set` overrides, and reports — what the script thread writes and
//! the summary, the study table and the recording's end metadata read.
//!
//! Invariant: the ledger lives in the script's handle and is only ever touched on the script
//! thread (or after the run); the runtime thread never sees it. What of it belongs in the
//! recording (log lines, marks, parameters, expectations) reaches the runtime as an event
//! request ([`super::request::Request::Emit`]), stamped with the runtime's clock there.

use std::collections::BTreeMap;

/// One expectation's outcome.
#[derive(Clone, Debug, PartialEq)]
pub struct Expectation {
    /// Held.
    pub passed: bool,
    /// What was expected (with the values).
    pub message: String,
    /// Where (file:line).
    pub at: String,
}

/// The script side of a run.
#[derive(Debug, Default)]
pub struct Ledger {
    /// Run log lines (`[t] level file:line: message`).
    pub log: Vec<String>,
    /// Marks (run time s, label).
    pub marks: Vec<(f64, String)>,
    /// Expectations in order.
    pub expects: Vec<Expectation>,
    /// Declared parameters and their values, in name order.
    pub params: BTreeMap<String, String>,
    /// What the script reported with `report(#{ name: value })` (numbers, booleans,
    /// strings; a later report of a name replaces it), in name order.
    pub reports: BTreeMap<String, serde_json::Value>,
    /// Echo the log to stdout.
    pub echo: bool,
    overrides: BTreeMap<String, String>,
}

impl Ledger {
    /// An empty ledger with the run's `--set name=value` overrides.
    pub fn new(overrides: BTreeMap<String, String>) -> Ledger {
        Ledger {
            overrides,
            ..Ledger::default()
        }
    }

    /// A declared parameter's value: the `--set` override or the default (kept for the
    /// summary and the recording).
    pub fn param(&mut self, name: &str, default: &str) -> String {
        let v = self
            .overrides
            .get(name)
            .cloned()
            .unwrap_or_else(|| default.to_string());
        self.params.insert(name.to_string(), v.clone());
        v
    }

    /// Append a line to the run log at run time `t_s` (and echo it when asked).
    pub fn log_line(&mut self, t_s: f64, level: &str, at: &str, msg: &str) {
        let line = format!("[{t_s:8.3} s] {level:<5} {at}: {msg}");
        if self.echo {
            println!("{line}");
        }
        self.log.push(line);
    }

    /// Record an expectation at run time `t_s` (and log it as pass/FAIL).
    pub fn expectation(&mut self, t_s: f64, passed: bool, at: String, message: String) {
        self.log_line(t_s, if passed { "pass" } else { "FAIL" }, &at, &message);
        self.expects.push(Expectation {
            passed,
            message,
            at,
        });
    }

    /// A report of `name` from the script at `at` (replaces an earlier one; logged).
    pub fn report(&mut self, t_s: f64, at: &str, name: &str, value: serde_json::Value) {
        self.log_line(t_s, "info", at, &format!("report: {name} = {value}"));
        self.reports.insert(name.to_string(), value);
    }

    /// Expectations that held.
    pub fn passed(&self) -> usize {
        self.expects.iter().filter(|e| e.passed).count()
    }

    /// The expectations that failed.
    pub fn failures(&self) -> impl Iterator<Item = &Expectation> {
        self.expects.iter().filter(|e| !e.passed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_override_wins_over_the_default_and_both_are_kept() {
        let mut l = Ledger::new([("amp".to_string(), "5".to_string())].into());
        assert_eq!(l.param("amp", "3"), "5");
        assert_eq!(l.param("freq", "0.2"), "0.2");
        assert_eq!(l.params.len(), 2);
    }

    #[test]
    fn expectations_are_counted_and_logged() {
        let mut l = Ledger::new(BTreeMap::new());
        l.expectation(1.0, true, "a.rhai:3".into(), "upright".into());
        l.expectation(2.0, false, "a.rhai:4".into(), "fast".into());
        assert_eq!(l.passed(), 1);
        assert_eq!(l.failures().count(), 1);
        assert!(l.log[1].contains("FAIL  a.rhai:4: fast"), "{}", l.log[1]);
        assert!(l.log[0].starts_with("[   1.000 s] pass "), "{}", l.log[0]);
    }
}
