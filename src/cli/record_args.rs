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
    /// The 3D scene channels (`/scene/transforms`, `/scene/entities`: Foxglove's
    /// FrameTransforms and SceneUpdate) at HZ messages per second (default 30; 0: none).
    #[arg(long, value_name = "HZ")]
    pub record_scene_hz: Option<f64>,
    /// Serve the run live to Foxglove (WebSocket, `foxglove.sdk.v1`): PORT on loopback, or
    /// ADDR:PORT (0.0.0.0:PORT serves other machines). Every channel of the recording and the
    /// 3D scene; with or without --record. Open Foxglove → Open connection → ws://HOST:PORT;
    /// the layout docs/foxglove/emns.json shows the scene, angles, currents and safety.
    #[arg(long, value_name = "[ADDR:]PORT")]
    pub foxglove: Option<String>,
    /// With --foxglove on `emns script`: offer the operator's actions as Foxglove services —
    /// /emns/pause, /emns/release_confirm, /emns/abort ({"confirm": true}), /emns/zero —
    /// guarded as the live view's keys are. Without it the server is read-only.
    #[arg(long, requires = "foxglove")]
    pub foxglove_control: bool,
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

impl SplitArgs {
    /// The scene rate (`None`: the default), or the error naming the flag.
    pub fn scene_hz(&self) -> Result<Option<f64>, CliError> {
        match self.record_scene_hz {
            Some(hz) if !(hz.is_finite() && (hz == 0.0 || (0.1..=1000.0).contains(&hz))) => {
                Err(CliError::input(format!(
                    "--record-scene-hz {hz}: give 0 (no scene channels) or 0.1–1000 (default 30)"
                )))
            }
            v => Ok(v),
        }
    }

    /// Start the live Foxglove server when `--foxglove` is given (before the run opens).
    pub fn start_foxglove(
        &self,
        name: &str,
        control: Option<crate::record::live_control::RunControls>,
    ) -> Result<Option<std::sync::Arc<crate::record::live::LiveServer>>, CliError> {
        let Some(addr) = &self.foxglove else {
            return Ok(None);
        };
        let with_control = control.is_some();
        let opts = crate::record::live::ServeOptions {
            playback: None,
            control,
        };
        let server = crate::record::live::LiveServer::start_with(addr, name, opts)
            .map_err(|e| CliError::input(e.to_string()))?;
        eprintln!(
            "foxglove: serving {} (Foxglove → Open connection → Foxglove WebSocket){}",
            server.url(),
            if with_control {
                "; the operator's services /emns/pause, /emns/release_confirm, /emns/abort, /emns/zero are on"
            } else {
                ""
            }
        );
        Ok(Some(server))
    }
}

/// Stop a live server and say what it did.
pub fn stop_foxglove(server: Option<std::sync::Arc<crate::record::live::LiveServer>>) {
    if let Some(s) = server {
        let st = s.stop();
        println!(
            "foxglove: {} — {} messages published, {} dropped (server behind the run), {} client(s) at the end",
            s.url(),
            st.published,
            st.dropped,
            st.clients
        );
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
