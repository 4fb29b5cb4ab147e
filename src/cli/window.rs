//! `--from S --to S`: the run-time window of the log commands (inspect, plot, export,
//! replay). A recording's log time is the run time, so the window is in the seconds those
//! commands print; both ends are inclusive. Opening a recording with a window reads only the
//! chunks that overlap it when the file has its summary section.

use super::CliError;
use crate::record::reader::Log;
use crate::record::split::read_set;
use std::path::PathBuf;

/// The window flags every log command flattens in.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct WindowArgs {
    /// Read from this run time on (s, inclusive; default: the start).
    #[arg(long, value_name = "S")]
    pub from: Option<f64>,
    /// Read up to this run time (s, inclusive; default: the end).
    #[arg(long, value_name = "S")]
    pub to: Option<f64>,
}

/// Seconds of run time → log-time ns (the writer's rounding).
fn ns(t_s: f64) -> u64 {
    (t_s * 1e9).round().min(u64::MAX as f64) as u64
}

impl WindowArgs {
    /// The window in log-time ns (`None`: no flag given), or the error naming the flag.
    pub fn window_ns(&self) -> Result<Option<(u64, u64)>, CliError> {
        if self.from.is_none() && self.to.is_none() {
            return Ok(None);
        }
        let check = |flag: &str, v: Option<f64>| match v {
            Some(x) if !x.is_finite() || x < 0.0 => Err(CliError::input(format!(
                "{flag} {x}: a run time in seconds, finite and ≥ 0 (e.g. {flag} 12.5)"
            ))),
            _ => Ok(()),
        };
        check("--from", self.from)?;
        check("--to", self.to)?;
        let from = self.from.unwrap_or(0.0);
        if let Some(to) = self.to {
            if to < from {
                return Err(CliError::input(format!(
                    "--from {from} --to {to}: the window ends before it starts — give --to ≥ --from"
                )));
            }
        }
        Ok(Some((ns(from), self.to.map_or(u64::MAX, ns))))
    }

    /// A short description for output headers (`""` without a window).
    pub fn describe(&self) -> String {
        match (self.from, self.to) {
            (None, None) => String::new(),
            (f, t) => format!(
                "window {}–{} s",
                f.map_or("start".to_string(), |v| format!("{v:.3}")),
                t.map_or("end".to_string(), |v| format!("{v:.3}"))
            ),
        }
    }

    /// Open an emns recording (or the parts of a split one) within the window; a window
    /// that holds no message is an error that gives the recording's span.
    pub fn open(&self, paths: &[PathBuf]) -> Result<Log, CliError> {
        let e = |e: crate::record::reader::ReadError| CliError::input(e.to_string());
        let window = self.window_ns()?;
        let log = read_set(paths, window).map_err(e)?;
        let path = log.path.clone();
        if window.is_some() && log.message_total == 0 {
            let whole = read_set(paths, None).map_err(e)?;
            let (t0, t1) = whole.time_span_s();
            return Err(CliError::input(format!(
                "{}: no message in the {} — the recording spans {t0:.3}–{t1:.3} s",
                path.display(),
                self.describe()
            )));
        }
        Ok(log)
    }
}
