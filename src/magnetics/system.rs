//! emns system files (`calibrations/systems/*.toml`): an eMNS with its coils (limits,
//! resistance, thermal data for the safety layer), control rate, driver bandwidth, gravity,
//! workspace box, and field model — inline MPEM sources or a path to an MSRL MPEM YAML file.
//!
//! Invariants after loading: coil count equals the field model's column count; every limit,
//! rate and time constant is finite and positive; gravity is finite.

use super::error::{line_at, parse_toml, CalibrationError};
use super::field_model::{Coil, FieldModel};
use super::mpem::{Family, Source, MAX_COILS};
use super::yaml::load_mpem_yaml;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// One coil's electrical and thermal data.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CoilSpec {
    /// Coil name (free text, shown in tables and recordings).
    pub name: String,
    /// Operating current limit (A, > 0): allocation and the safety monitor respect it.
    pub max_current_a: f64,
    /// Hardware (driver) limit (A, ≥ `max_current_a`): the simulated driver clamps here.
    /// Defaults to `max_current_a`.
    #[serde(default)]
    pub hardware_limit_a: Option<f64>,
    /// Coil resistance (Ω, > 0), for power estimates.
    pub resistance_ohm: f64,
    /// Thermal time constant of the coil's I²t model (s, > 0).
    pub thermal_time_constant_s: f64,
    /// Current that, held indefinitely, brings the I²t model to 100 % (A, > 0).
    pub continuous_current_a: f64,
    /// The coil's temperature limit (°C) where the board reports temperatures (the ECB's
    /// `GetCoilTemp`, the UDP driver's status): the safety monitor warns
    /// [`TEMPERATURE_WARN_MARGIN_C`] below it and ramps down at it. Default
    /// [`DEFAULT_COIL_TEMPERATURE_LIMIT_C`].
    #[serde(default)]
    pub max_temperature_c: Option<f64>,
    /// The same for the coil's drive (amplifier; the ECB's `GetDriveTemp`). Default
    /// [`DEFAULT_DRIVE_TEMPERATURE_LIMIT_C`].
    #[serde(default)]
    pub max_drive_temperature_c: Option<f64>,
}

/// A coil's temperature limit when its system file names none (°C): well below the
/// 105–155 °C of the usual enamelled-wire insulation classes, above what a healthy run
/// reaches.
pub const DEFAULT_COIL_TEMPERATURE_LIMIT_C: f64 = 80.0;
/// A drive's temperature limit when the system file names none (°C).
pub const DEFAULT_DRIVE_TEMPERATURE_LIMIT_C: f64 = 70.0;
/// How far below a temperature limit the safety monitor warns (°C).
pub const TEMPERATURE_WARN_MARGIN_C: f64 = 10.0;

impl CoilSpec {
    /// The hardware limit (A), defaulting to the operating limit.
    pub fn hardware_limit(&self) -> f64 {
        self.hardware_limit_a.unwrap_or(self.max_current_a)
    }

    /// The coil's temperature limit (°C).
    pub fn temperature_limit_c(&self) -> f64 {
        self.max_temperature_c
            .unwrap_or(DEFAULT_COIL_TEMPERATURE_LIMIT_C)
    }

    /// Its drive's temperature limit (°C).
    pub fn drive_temperature_limit_c(&self) -> f64 {
        self.max_drive_temperature_c
            .unwrap_or(DEFAULT_DRIVE_TEMPERATURE_LIMIT_C)
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct WorkspaceSpec {
    min_m: [f64; 3],
    max_m: [f64; 3],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct InlineSource {
    coil: String,
    position_m: Vec<f64>,
    direction: Vec<f64>,
    #[serde(default)]
    b_coeff: Option<Vec<f64>>,
    #[serde(default)]
    a_coeff: Option<Vec<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FieldModelSpec {
    /// true when the model is a design value, not a calibration.
    #[serde(default)]
    nominal: bool,
    #[serde(default)]
    mpem_file: Option<toml::Spanned<String>>,
    #[serde(default)]
    sources: Vec<toml::Spanned<InlineSource>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SystemSpec {
    name: String,
    #[serde(default)]
    description: String,
    #[serde(default)]
    mpem_names: Vec<String>,
    control_rate_hz: f64,
    driver_bandwidth_hz: f64,
    #[serde(default = "default_gravity")]
    gravity_m_s2: [f64; 3],
    workspace: WorkspaceSpec,
    coils: toml::Spanned<Vec<CoilSpec>>,
    field_model: toml::Spanned<FieldModelSpec>,
    #[serde(default)]
    driver_channels: Option<toml::Spanned<Vec<usize>>>,
}

fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

/// Where the field model of a system came from.
#[derive(Clone, Debug, PartialEq)]
pub enum FieldSource {
    /// Inline sources in the system file; `nominal` = design values, not a calibration.
    Inline { nominal: bool },
    /// An MSRL MPEM YAML file (from the system file or `--calibration`).
    File(PathBuf),
}

/// A loaded eMNS.
#[derive(Clone, Debug)]
pub struct System {
    /// Short name (`octomag`, `navion`, …).
    pub name: String,
    /// Free-text description.
    pub description: String,
    /// `System_Name`s of MSRL calibrations this file describes (used to find limits for a
    /// bare `--calibration FILE`).
    pub mpem_names: Vec<String>,
    /// Coils in column order.
    pub coils: Vec<CoilSpec>,
    /// Control (current set-point) rate (Hz).
    pub control_rate_hz: f64,
    /// Closed-loop current bandwidth of the drivers (Hz, −3 dB).
    pub driver_bandwidth_hz: f64,
    /// Gravity in the calibration frame W (m/s²).
    pub gravity_m_s2: [f64; 3],
    /// Workspace box (m): `[min, max]` per axis.
    pub workspace_min_m: [f64; 3],
    /// Workspace box upper corner (m).
    pub workspace_max_m: [f64; 3],
    /// The field model.
    pub field: FieldModel,
    /// Where it came from.
    pub field_source: FieldSource,
    /// The system file.
    pub path: PathBuf,
    /// Per coil, the channel of the current driver it is wired to (default `0..n`; the
    /// OctoMag's 9-channel ECB: `[0,1,2,3,4,5,7,8]`, channel 6 unused).
    pub driver_channels: Vec<usize>,
}

impl System {
    /// Load a system file; a relative `mpem_file` is resolved against the file's folder.
    pub fn load(path: &Path) -> Result<System, CalibrationError> {
        let text = super::error::read_text(path)?;
        Self::parse(&text, path)
    }

    /// Parse system-file text; `path` names the file in messages and anchors relative paths.
    pub fn parse(text: &str, path: &Path) -> Result<System, CalibrationError> {
        let spec: SystemSpec = parse_toml(text, path)?;
        let err = |line: u64, key: &str, problem: String, fix: &str| {
            CalibrationError::invalid(path, Some(line), key, problem, fix)
        };
        let coils_line = line_at(text, spec.coils.span().start);
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !positive(spec.control_rate_hz) {
            return Err(err(
                1,
                "control_rate_hz",
                format!("{} is not a positive rate", spec.control_rate_hz),
                "give the control rate in Hz, e.g. 200.0",
            ));
        }
        if !positive(spec.driver_bandwidth_hz) {
            return Err(err(
                1,
                "driver_bandwidth_hz",
                format!("{} is not a positive bandwidth", spec.driver_bandwidth_hz),
                "give the −3 dB current bandwidth in Hz, e.g. 26.4",
            ));
        }
        if spec.gravity_m_s2.iter().any(|g| !g.is_finite()) {
            return Err(err(
                1,
                "gravity_m_s2",
                "gravity has a non-finite component".into(),
                "give three finite numbers in m/s²",
            ));
        }
        for k in 0..3 {
            let (lo, hi) = (spec.workspace.min_m[k], spec.workspace.max_m[k]);
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(err(
                    1,
                    "workspace",
                    format!("axis {k}: min {lo} is not below max {hi}"),
                    "give min_m < max_m on every axis, in metres",
                ));
            }
        }
        let coils = spec.coils.into_inner();
        if coils.is_empty() || coils.len() > MAX_COILS {
            return Err(err(
                coils_line,
                "coils",
                format!("{} coils; need 1..={MAX_COILS}", coils.len()),
                "list one [[coils]] table per coil",
            ));
        }
        for (k, c) in coils.iter().enumerate() {
            let key = |f: &str| format!("coils[{k}].{f}");
            for (field, v) in [
                ("max_current_a", c.max_current_a),
                ("resistance_ohm", c.resistance_ohm),
                ("thermal_time_constant_s", c.thermal_time_constant_s),
                ("continuous_current_a", c.continuous_current_a),
            ] {
                if !positive(v) {
                    return Err(err(
                        coils_line,
                        &key(field),
                        format!("{v} is not a positive finite number"),
                        "give a positive value in the unit the key names",
                    ));
                }
            }
            for (field, v) in [
                ("max_temperature_c", c.max_temperature_c),
                ("max_drive_temperature_c", c.max_drive_temperature_c),
            ] {
                if let Some(v) = v.filter(|v| !(v.is_finite() && *v > TEMPERATURE_WARN_MARGIN_C)) {
                    return Err(err(
                        coils_line,
                        &key(field),
                        format!("{v} is not a temperature limit"),
                        "give the limit in °C (e.g. 80.0), or leave it out for the default",
                    ));
                }
            }
            if c.hardware_limit() < c.max_current_a || !c.hardware_limit().is_finite() {
                return Err(err(
                    coils_line,
                    &key("hardware_limit_a"),
                    format!(
                        "{} is below max_current_a {}",
                        c.hardware_limit(),
                        c.max_current_a
                    ),
                    "the hardware limit must be ≥ the operating limit",
                ));
            }
        }
        let fm_line = line_at(text, spec.field_model.span().start);
        let fm = spec.field_model.into_inner();
        let (field, field_source) = match (&fm.mpem_file, fm.sources.is_empty()) {
            (Some(file), true) => {
                let rel = PathBuf::from(file.get_ref());
                let resolved = if rel.is_absolute() {
                    rel
                } else {
                    lexical_join(path.parent().unwrap_or(Path::new(".")), &rel)
                };
                // a calibration that cannot be read is this file's mistake (its path)
                let field = load_mpem_yaml(&resolved).map_err(|e| match e {
                    CalibrationError::Io { file, source } => CalibrationError::invalid(
                        path,
                        Some(fm_line),
                        "field_model.mpem_file",
                        format!("cannot read {}: {source}", file.display()),
                        "give the calibration's path, relative to this file or absolute",
                    ),
                    other => other,
                })?;
                (field, FieldSource::File(resolved))
            }
            (None, false) => (
                inline_model(&spec.name, &coils, &fm.sources, text, path)?,
                FieldSource::Inline {
                    nominal: fm.nominal,
                },
            ),
            (Some(_), false) => {
                return Err(err(
                    fm_line,
                    "field_model",
                    "both `mpem_file` and inline `sources` are given".into(),
                    "keep one of them",
                ))
            }
            (None, true) => {
                return Err(err(
                    fm_line,
                    "field_model",
                    "no field model: neither `mpem_file` nor `sources`".into(),
                    "add `mpem_file = \"path.yaml\"` or [[field_model.sources]] tables",
                ))
            }
        };
        let driver_channels = match &spec.driver_channels {
            None => (0..coils.len()).collect::<Vec<usize>>(),
            Some(ch) => {
                let v = ch.get_ref().clone();
                let mut sorted = v.clone();
                sorted.sort_unstable();
                sorted.dedup();
                if v.len() != coils.len() || sorted.len() != v.len() {
                    return Err(err(
                        line_at(text, ch.span().start),
                        "driver_channels",
                        format!("{v:?}: {} channels for {} coils", v.len(), coils.len()),
                        "give one distinct driver channel per coil, in coil order",
                    ));
                }
                v
            }
        };
        let system = System {
            driver_channels,
            name: spec.name,
            description: spec.description,
            mpem_names: spec.mpem_names,
            coils,
            control_rate_hz: spec.control_rate_hz,
            driver_bandwidth_hz: spec.driver_bandwidth_hz,
            gravity_m_s2: spec.gravity_m_s2,
            workspace_min_m: spec.workspace.min_m,
            workspace_max_m: spec.workspace.max_m,
            field,
            field_source,
            path: path.to_path_buf(),
        };
        if system.field.n_coils() != system.coils.len() {
            return Err(err(
                coils_line,
                "coils",
                format!(
                    "the system lists {} coils but its field model has {} ({})",
                    system.coils.len(),
                    system.field.n_coils(),
                    system.field_description()
                ),
                "make the [[coils]] tables match the calibration's Coil_List, one per coil in order",
            ));
        }
        Ok(system)
    }

    /// Replace the field model by an MSRL calibration (`--calibration FILE`); the coil
    /// count must match the system's coils.
    pub fn with_calibration(mut self, file: &Path) -> Result<System, CalibrationError> {
        let field = load_mpem_yaml(file)?;
        if field.n_coils() != self.coils.len() {
            return Err(CalibrationError::invalid(
                file,
                None,
                "Coil_List",
                format!(
                    "the calibration has {} coils but system `{}` ({}) has {}",
                    field.n_coils(),
                    self.name,
                    self.path.display(),
                    self.coils.len()
                ),
                "pass the calibration of this system, or choose the matching --system",
            ));
        }
        self.field = field;
        self.field_source = FieldSource::File(file.to_path_buf());
        Ok(self)
    }

    /// Operating current limits (A), one per coil.
    pub fn max_currents_a(&self) -> Vec<f64> {
        self.coils.iter().map(|c| c.max_current_a).collect()
    }

    /// A one-line statement of where the field model comes from.
    pub fn field_description(&self) -> String {
        match &self.field_source {
            FieldSource::Inline { nominal: true } => {
                format!("inline nominal model of {}, not a calibration", self.name)
            }
            FieldSource::Inline { nominal: false } => format!("inline model of {}", self.name),
            FieldSource::File(p) => format!("calibration {}", p.display()),
        }
    }
}

/// `base/rel` with `..` and `.` resolved lexically (`systems/../msrl/x` → `msrl/x`), so
/// printed and recorded calibration paths read plainly.
fn lexical_join(base: &Path, rel: &Path) -> PathBuf {
    use std::path::Component;
    let mut out = PathBuf::new();
    for c in base.join(rel).components() {
        match c {
            Component::ParentDir if out.file_name().is_some() => {
                out.pop();
            }
            Component::CurDir => {}
            other => out.push(other.as_os_str()),
        }
    }
    out
}

fn inline_model(
    name: &str,
    coils: &[CoilSpec],
    sources: &[toml::Spanned<InlineSource>],
    text: &str,
    path: &Path,
) -> Result<FieldModel, CalibrationError> {
    let mut out: Vec<Coil> = coils
        .iter()
        .map(|c| Coil {
            name: c.name.clone(),
            sources: Vec::new(),
        })
        .collect();
    let mut offset = Vec::new();
    for (k, s) in sources.iter().enumerate() {
        let line = Some(line_at(text, s.span().start));
        let s = s.get_ref();
        let key = |f: &str| format!("field_model.sources[{k}].{f}");
        let e = |f: &str, problem: String, fix: &str| {
            CalibrationError::invalid(path, line, key(f), problem, fix)
        };
        if s.position_m.len() != 3 {
            return Err(e(
                "position_m",
                format!("expected 3 numbers, found {}", s.position_m.len()),
                "give [x, y, z] in metres",
            ));
        }
        if s.direction.len() != 3 {
            return Err(e(
                "direction",
                format!("expected 3 numbers, found {}", s.direction.len()),
                "give [x, y, z]",
            ));
        }
        if s.position_m
            .iter()
            .chain(&s.direction)
            .any(|v| !v.is_finite())
        {
            return Err(e(
                "position_m",
                "non-finite number".into(),
                "use finite numbers",
            ));
        }
        let n = (s.direction.iter().map(|v| v * v).sum::<f64>()).sqrt();
        if n < 1e-12 {
            return Err(e(
                "direction",
                "zero direction vector".into(),
                "give a non-zero axis",
            ));
        }
        let (family, coefficients) = match (&s.b_coeff, &s.a_coeff) {
            (Some(b), None) => (Family::Exterior, b.clone()),
            (None, Some(a)) => (Family::Interior, a.clone()),
            _ => {
                return Err(e(
                    "b_coeff",
                    "need exactly one of b_coeff and a_coeff".into(),
                    "keep one of the two lists",
                ))
            }
        };
        if coefficients.is_empty() || coefficients.iter().any(|v| !v.is_finite()) {
            return Err(e(
                "b_coeff",
                "empty or non-finite coefficient list".into(),
                "give finite coefficients of orders 1, 2, …",
            ));
        }
        let src = Source {
            position_m: [s.position_m[0], s.position_m[1], s.position_m[2]],
            direction: [s.direction[0] / n, s.direction[1] / n, s.direction[2] / n],
            family,
            coefficients,
        };
        if s.coil.contains("Offset") {
            offset.push(src);
        } else if let Some(c) = out.iter_mut().find(|c| c.name == s.coil) {
            c.sources.push(src);
        } else {
            return Err(e(
                "coil",
                format!("no coil named `{}` in [[coils]]", s.coil),
                "use one of the coil names of the [[coils]] tables",
            ));
        }
    }
    if let Some(c) = out.iter().find(|c| c.sources.is_empty()) {
        return Err(CalibrationError::invalid(
            path,
            None,
            "field_model.sources",
            format!("coil `{}` has no sources", c.name),
            "give every coil at least one source",
        ));
    }
    Ok(FieldModel {
        name: name.to_string(),
        coils: out,
        offset,
        workspace_m: None,
    })
}
