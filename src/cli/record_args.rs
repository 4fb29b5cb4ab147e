//! The recording flags next to `--record` (`emns script` and `emns simulate`):
//! `--record-split-mb N` / `--record-split-s S` split a long recording into files of a size
//! or a duration, `--record-encoding json|protobuf` chooses the message encoding; and the
//! one-line report of what a recording wrote.

use super::CliError;
use crate::record::encode::Encoding;
use crate::record::writer::{Split, WriteSummary};

/// The split and encoding flags next to `--record`.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct SplitArgs {
    /// With --record: start a new file every N MB (files STEM_000.mcap, STEM_001.mcap, …;
    /// the log commands read them as one run).
    #[arg(long, value_name = "N")]
    pub record_split_mb: Option<f64>,
    /// With --record: start a new file every S seconds of run time.
    #[arg(long, value_name = "S")]
    pub record_split_s: Option<f64>,
    /// With --record: the message encoding. json (default) is readable by any MCAP tool and
    /// by eye; protobuf is about 23 % smaller on disk and 2.4× cheaper to write (README,
    /// "Recording encodings"); Foxglove reads both, Python with mcap-protobuf-support.
    #[arg(long, value_name = "ENC", value_enum)]
    pub record_encoding: Option<Encoding>,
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

impl SplitArgs {
    /// The encoding (JSON unless given), or the error for an encoding without a recording.
    pub fn encoding(&self, recording: bool) -> Result<Encoding, CliError> {
        match self.record_encoding {
            Some(_) if !recording => Err(CliError::input(
                "--record-encoding chooses how a recording is written — add --record OUT.mcap",
            )),
            e => Ok(e.unwrap_or_default()),
        }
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
