//! The only files a script can write or read: warm-start integrator values, gravity
//! offsets and learned feed-forwards (`emns/ilc`) in the stores folder (`--state-dir`, `$EMNS_STATE_DIR`, else the user's data
//! folder, `~/.local/share/emns/state` on Linux — see `config::paths`), with provenance
//! (date, setup, calibration hash). A warm start recorded on another setup or calibration
//! is refused unless forced.

pub use crate::magnetics::field_model::model_hash;
use std::path::PathBuf;

/// Folder of the stores.
pub fn state_dir() -> PathBuf {
    crate::config::paths::state_dir().dir
}

fn path_for(kind: &str, name: &str) -> Result<PathBuf, String> {
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
    {
        return Err(format!("store name `{name}`: use letters, digits, `-` and `_` only (it names a file in the stores folder, see `emns paths`)"));
    }
    Ok(state_dir().join(format!("{kind}-{name}.toml")))
}

/// A stored record: per agent name two values (α plane, β plane).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Record {
    /// What it holds (`warmstart` or `gravity`).
    pub kind: String,
    /// When it was written (seconds since the Unix epoch).
    pub written_unix_s: u64,
    /// The setup it was recorded on.
    pub setup: String,
    /// Hash of the calibration it was recorded with.
    pub calibration_hash: String,
    /// Values per agent: `[α plane, β plane]`.
    pub values: std::collections::BTreeMap<String, [f64; 2]>,
}

/// Write a record.
pub fn save(kind: &str, name: &str, rec: &Record) -> Result<PathBuf, String> {
    write_record(kind, name, rec)
}

/// Write any record as TOML into the store of `kind` (its folder made as needed).
fn write_record(kind: &str, name: &str, rec: &impl serde::Serialize) -> Result<PathBuf, String> {
    let p = path_for(kind, name)?;
    if let Some(d) = p.parent() {
        std::fs::create_dir_all(d).map_err(|e| format!("{}: cannot create: {e}", d.display()))?;
    }
    let text = toml::to_string(rec).map_err(|e| format!("cannot encode the {kind} record: {e}"))?;
    std::fs::write(&p, text).map_err(|e| format!("{}: cannot write: {e}", p.display()))?;
    Ok(p)
}

/// Read a record and check its provenance (unless `force`).
pub fn load(
    kind: &str,
    name: &str,
    setup: &str,
    calibration_hash: &str,
    force: bool,
) -> Result<Record, String> {
    read_record(
        kind,
        name,
        (setup, calibration_hash),
        force,
        |r: &Record| (r.setup.clone(), r.calibration_hash.clone()),
    )
}

/// Read any record of `kind` and check its provenance — `(setup, calibration hash)` as
/// `provenance` reads them from it — against `expected` (unless `force`).
fn read_record<T: serde::de::DeserializeOwned>(
    kind: &str,
    name: &str,
    expected: (&str, &str),
    force: bool,
    provenance: impl Fn(&T) -> (String, String),
) -> Result<T, String> {
    let (p, text) = read(kind, name)?;
    let article = if kind.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    };
    let rec: T = toml::from_str(&text).map_err(|e| {
        format!(
            "{}: not {article} {kind} record: {}",
            p.display(),
            e.message()
        )
    })?;
    let (setup, hash) = provenance(&rec);
    check_provenance(&p, (&setup, &hash), expected.0, expected.1, force)?;
    Ok(rec)
}

/// A learned feed-forward (`emns/ilc`): per agent and tick of the period, the values of
/// both planes, with the provenance of every store.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LearnedRecord {
    /// Always `ilc`.
    pub kind: String,
    /// When it was written (seconds since the Unix epoch).
    pub written_unix_s: u64,
    /// The setup it was learned on.
    pub setup: String,
    /// Hash of the calibration it was learned with.
    pub calibration_hash: String,
    /// The schedule's period (s).
    pub period_s: f64,
    /// The control rate it was learned at (Hz): a table is one value per tick.
    pub rate_hz: f64,
    /// Per agent: the α-plane and β-plane tables (units of the controller output).
    pub agents: std::collections::BTreeMap<String, LearnedTable>,
    /// Free-form: how it was learned (trials, RMS errors).
    pub notes: String,
}

/// One agent's learned feed-forward.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LearnedTable {
    /// α plane, one value per tick.
    pub alpha: Vec<f64>,
    /// β plane, one value per tick.
    pub beta: Vec<f64>,
}

/// Write a learned feed-forward.
pub fn save_learned(name: &str, rec: &LearnedRecord) -> Result<PathBuf, String> {
    write_record("ilc", name, rec)
}

/// Read a learned feed-forward and check its provenance (unless `force`).
pub fn load_learned(
    name: &str,
    setup: &str,
    calibration_hash: &str,
    force: bool,
) -> Result<LearnedRecord, String> {
    read_record(
        "ilc",
        name,
        (setup, calibration_hash),
        force,
        |r: &LearnedRecord| (r.setup.clone(), r.calibration_hash.clone()),
    )
}

fn read(kind: &str, name: &str) -> Result<(PathBuf, String), String> {
    let p = path_for(kind, name)?;
    let text = std::fs::read_to_string(&p).map_err(|e| {
        format!(
            "{}: no stored {kind} `{name}` ({e}) — record one first",
            p.display()
        )
    })?;
    Ok((p, text))
}

/// A record of another setup or calibration is refused unless forced.
fn check_provenance(
    p: &std::path::Path,
    (rec_setup, rec_hash): (&str, &str),
    setup: &str,
    calibration_hash: &str,
    force: bool,
) -> Result<(), String> {
    if !force && rec_setup != setup {
        return Err(format!(
            "{}: recorded on setup `{rec_setup}`, this run is `{setup}` — record a new one, or force it",
            p.display()
        ));
    }
    if !force && rec_hash != calibration_hash {
        return Err(format!("{}: recorded with another calibration (hash {rec_hash} ≠ {calibration_hash}) — record a new one, or force it", p.display()));
    }
    Ok(())
}
