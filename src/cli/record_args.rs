//! `--record-split-mb N` / `--record-split-s S`: split a long recording into files of a
//! size or a duration (`emns script` and `emns simulate`), and the one-line report of what
//! a recording wrote.

use super::CliError;
use crate::record::writer::{Split, WriteSummary};

/// The split flags next to `--record`.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct SplitArgs {
    /// With --record: start a new file every N MB (files STEM_000.mcap, STEM_001.mcap, …;
    /// the log commands read them as one run).
    #[arg(long, value_name = "N")]
    pub record_split_mb: Option<f64>,
    /// With --record: start a new file every S seconds of run time.
    #[arg(long, value_name = "S")]
    pub record_split_s: Option<f64>,
}

impl SplitArgs {
    /// The split, or the error naming the flag.
    pub fn split(&self, recording: bool) -> Result<Split, CliError> {
        let positive = |flag: &str, v: Option<f64>, min: f64| match v {
            Some(x) if !x.is_finite() || x < min => Err(CliError::input(format!(
                "{flag} {x}: give a number ≥ {min} (e.g. {flag} 200)"
            ))),
            _ => Ok(v),
        };
        let mb = positive("--record-split-mb", self.record_split_mb, 1.0)?;
        let s = positive("--record-split-s", self.record_split_s, 1.0)?;
        if (mb.is_some() || s.is_some()) && !recording {
            return Err(CliError::input(
                "--record-split-mb/--record-split-s split a recording — add --record OUT.mcap",
            ));
        }
        Ok(Split {
            max_bytes: mb.map(|m| (m * 1e6) as u64),
            max_s: s,
        })
    }
}

/// `recording: FILE (… ticks, … messages, … samples dropped)`, naming every part of a split
/// recording.
pub fn report(r: &WriteSummary) -> String {
    let files = match r.parts.as_slice() {
        [] | [_] => r.path.display().to_string(),
        [first, .., last] => format!(
            "{} … {} ({} files)",
            first.display(),
            last.display(),
            r.parts.len()
        ),
    };
    format!(
        "recording: {files} ({} ticks, {} messages, {} samples dropped)",
        r.ticks, r.messages, r.dropped
    )
}
