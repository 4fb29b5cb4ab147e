//! The provenance a recording carries (ARCHITECTURE §9): script source and hash, setup, system and
//! agent files, calibration paths, hashes and (as attachments) contents, seed, emns version,
//! the git commit and dirty flag captured when the binary was built, host, start time,
//! command line. Parameters and the outcome are known only at the end (`emns.end`).
//!
//! No absolute path of the machine reaches a recording: files are named relative to the
//! working directory, as bundled (`bundled:/…`), or by file name plus hash
//! (`config::paths::portable`).

use crate::config::setup::Setup;
use crate::magnetics::field_model::model_hash;
use std::collections::BTreeMap;
use std::path::Path;

/// Calibration files larger than this are recorded by path and hash only.
pub const MAX_ATTACHMENT_BYTES: u64 = 16 << 20;

/// FNV-1a 64-bit hash (hex) of bytes — the hash emns uses for provenance (simple to
/// recompute in any language).
pub fn fnv1a64(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// What the run was.
pub struct RunInfo<'a> {
    /// `script` or `simulate`.
    pub command: &'a str,
    /// Script path and source.
    pub script: Option<(&'a Path, &'a str)>,
    /// The setup.
    pub setup: &'a Setup,
    /// Controller calibration file (None = the system file's model).
    pub calibration: Option<&'a Path>,
    /// True calibration file of the simulated rig (None = the controller's).
    pub true_calibration: Option<&'a Path>,
    /// Hash of the controller's field model.
    pub controller_model_hash: String,
    /// Seed.
    pub seed: u64,
    /// `lockstep` or `realtime`.
    pub clock: &'a str,
}

type Meta = Vec<(String, BTreeMap<String, String>)>;
type Attachments = Vec<(String, String, Vec<u8>)>;

use crate::config::paths::portable;

/// The command line as recorded: the program by its name, path arguments made portable.
fn portable_args() -> Vec<String> {
    std::env::args()
        .enumerate()
        .map(|(k, a)| {
            let p = Path::new(&a);
            if k == 0 {
                p.file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or(a)
            } else if p.is_absolute() {
                portable(p)
            } else {
                a
            }
        })
        .collect()
}

fn host() -> String {
    std::fs::read_to_string("/etc/hostname")
        .map(|s| s.trim().to_string())
        .ok()
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown".into())
}

/// Metadata records and attachments for the start of a recording.
pub fn start_metadata(info: &RunInfo) -> (Meta, Attachments) {
    let mut meta = Meta::new();
    let mut att = Attachments::new();
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    let args = portable_args();
    let mut run = BTreeMap::new();
    run.insert("emns_version".into(), env!("CARGO_PKG_VERSION").to_string());
    run.insert(
        "git_revision".into(),
        crate::bundled::GIT_COMMIT.to_string(),
    );
    run.insert("git_dirty".into(), crate::bundled::GIT_DIRTY.to_string());
    run.insert("host".into(), host());
    run.insert("start_time_unix_ns".into(), now.to_string());
    run.insert(
        "cli_args".into(),
        serde_json::to_string(&args).unwrap_or_default(),
    );
    run.insert("command".into(), info.command.to_string());
    run.insert("seed".into(), info.seed.to_string());
    run.insert("setup".into(), info.setup.name.clone());
    run.insert("system".into(), info.setup.system.name.clone());
    run.insert("clock".into(), info.clock.to_string());
    run.insert(
        "control_rate_hz".into(),
        info.setup.system.control_rate_hz.to_string(),
    );
    run.insert(
        "agents".into(),
        serde_json::to_string(
            &info
                .setup
                .agents
                .iter()
                .map(|a| a.name.clone())
                .collect::<Vec<_>>(),
        )
        .unwrap_or_default(),
    );
    run.insert("coils".into(), info.setup.system.coils.len().to_string());
    run.insert(
        "max_current_a".into(),
        serde_json::to_string(&info.setup.system.max_currents_a()).unwrap_or_default(),
    );
    meta.push(("emns.run".into(), run));
    if let Some((path, src)) = info.script {
        let mut s = BTreeMap::new();
        s.insert("path".into(), portable(path));
        s.insert("source".into(), src.to_string());
        s.insert("source_fnv1a64".into(), fnv1a64(src.as_bytes()));
        meta.push(("emns.script".into(), s));
    }
    let mut files = BTreeMap::new();
    let mut add_file = |key: &str, p: &Path| {
        files.insert(format!("{key}_path"), portable(p));
        if let Ok(t) = crate::bundled::read_to_string(p) {
            files.insert(format!("{key}_toml"), t);
        }
    };
    add_file("setup", &info.setup.path);
    add_file("system", &info.setup.system.path);
    for a in &info.setup.agents {
        add_file(&format!("agent.{}", a.name), &a.agent.path);
    }
    meta.push(("emns.setup".into(), files));
    let mut cal = BTreeMap::new();
    cal.insert(
        "controller_model_fnv1a64".into(),
        info.controller_model_hash.clone(),
    );
    cal.insert(
        "system_model_fnv1a64".into(),
        model_hash(&info.setup.system.field),
    );
    for (role, p) in [
        ("controller", info.calibration),
        ("truth", info.true_calibration.or(info.calibration)),
    ] {
        match p {
            None => {
                cal.insert(
                    format!("{role}_source"),
                    format!("system file {}", portable(&info.setup.system.path)),
                );
            }
            Some(p) => {
                cal.insert(format!("{role}_source"), "file".into());
                cal.insert(format!("{role}_path"), portable(p));
                if let Ok(bytes) = crate::bundled::read(p) {
                    let size = bytes.len() as u64;
                    cal.insert(format!("{role}_file_fnv1a64"), fnv1a64(&bytes));
                    let name = format!(
                        "calibration/{role}/{}",
                        p.file_name()
                            .map(|n| n.to_string_lossy().into_owned())
                            .unwrap_or_default()
                    );
                    if size <= MAX_ATTACHMENT_BYTES {
                        // the same file for both roles is attached once
                        match att.iter().find(|(_, _, b)| *b == bytes) {
                            Some((existing, _, _)) => {
                                cal.insert(format!("{role}_attachment"), existing.clone());
                            }
                            None => {
                                cal.insert(format!("{role}_attachment"), name.clone());
                                att.push((name, "application/yaml".into(), bytes));
                            }
                        }
                    }
                }
            }
        }
    }
    meta.push(("emns.calibration".into(), cal));
    (meta, att)
}

/// The `emns.end` record every run writes (`script`, `simulate`): when it ended and why,
/// the real-time loop's timing and capture → command latency when measured, the backend and
/// its link report, whether the backend measured the coil currents (`currents_measured`;
/// false: `/coils/measured` repeats the commands). Commands add their own keys (a script's parameters and expectations).
pub fn end_record(
    rt: &mut crate::runtime::engine::Runtime,
    timing: &crate::runtime::driver::LoopTiming,
) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    m.insert("end_time_s".into(), rt.time_s().to_string());
    m.insert(
        "stop_reason".into(),
        rt.safety()
            .stop_reason()
            .map(|r| r.to_string())
            .unwrap_or_else(|| "none".into()),
    );
    if !timing.jitter_s.is_empty() {
        let (mean, p99, max) = timing.summary();
        m.insert("period_mean_s".into(), mean.to_string());
        m.insert("jitter_p99_s".into(), p99.to_string());
        m.insert("jitter_max_s".into(), max.to_string());
        m.insert("overruns".into(), timing.overruns.to_string());
    }
    if let Some((p50, p99)) = timing.latency_summary() {
        m.insert("latency_p50_s".into(), p50.to_string());
        m.insert("latency_p99_s".into(), p99.to_string());
    }
    if let Some((p50, p99)) = timing.frame_age_summary() {
        m.insert("frame_age_p50_s".into(), p50.to_string());
        m.insert("frame_age_p99_s".into(), p99.to_string());
    }
    if let Some(r) = &timing.rt_report {
        m.insert("realtime".into(), r.clone());
    }
    if let Some((locked, shift_s)) = timing.phase_lock {
        m.insert("phase_locked".into(), locked.to_string());
        m.insert("phase_shift_s".into(), shift_s.to_string());
    }
    if let Some(r) = rt.backend().link_report() {
        m.insert("link".into(), r);
    }
    m.insert("backend".into(), rt.backend().describe());
    // whether /coils/measured holds the drivers' currents or the commands standing in
    m.insert(
        "currents_measured".into(),
        rt.backend().currents_measured().to_string(),
    );
    m
}
