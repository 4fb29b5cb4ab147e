//! Small parsers shared by the commands (vectors, CSV positions, model selection).

use super::CliError;
use crate::magnetics::system::System;
use crate::magnetics::yaml::load_mpem_yaml;
use crate::magnetics::FieldModel;
use std::path::{Path, PathBuf};

/// Parse `a,b,c` with exactly `n` finite numbers for flag `flag`.
pub fn floats(text: &str, n: usize, flag: &str) -> Result<Vec<f64>, CliError> {
    let v: Result<Vec<f64>, _> = text.split(',').map(|s| s.trim().parse::<f64>()).collect();
    match v {
        Ok(v) if v.len() == n && v.iter().all(|x| x.is_finite()) => Ok(v),
        Ok(v) if v.len() != n => Err(CliError::input(format!(
            "{flag} {text:?}: expected {n} comma-separated numbers, found {}",
            v.len()
        ))),
        _ => Err(CliError::input(format!(
            "{flag} {text:?}: not {n} finite comma-separated numbers — write e.g. {}",
            vec!["0.0"; n].join(",")
        ))),
    }
}

/// Parse `a,b,...` with any count of finite numbers.
pub fn float_list(text: &str, flag: &str) -> Result<Vec<f64>, CliError> {
    text.split(',')
        .map(|s| s.trim().parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect::<Option<Vec<f64>>>()
        .ok_or_else(|| {
            CliError::input(format!(
                "{flag} {text:?}: not a list of finite comma-separated numbers"
            ))
        })
}

/// Read a positions CSV (columns `px,py,pz`; other columns ignored).
pub fn read_positions(path: &Path) -> Result<Vec<[f64; 3]>, CliError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        CliError::input(format!(
            "{}: cannot read the positions file: {e} — check --positions",
            path.display()
        ))
    })?;
    let mut lines = text.lines().enumerate();
    let (_, header) = lines.next().ok_or_else(|| {
        CliError::input(format!(
            "{}: empty file — it needs a header line with px,py,pz",
            path.display()
        ))
    })?;
    let cols: Vec<&str> = header.split(',').map(|s| s.trim()).collect();
    let idx = |name: &str| {
        cols.iter().position(|c| *c == name).ok_or_else(|| CliError::input(format!("{}:1: header has no column `{name}` — the positions file needs columns px,py,pz (metres)", path.display())))
    };
    let (ix, iy, iz) = (idx("px")?, idx("py")?, idx("pz")?);
    let mut out = Vec::new();
    for (ln, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        let get = |i: usize, name: &str| -> Result<f64, CliError> {
            let s = f.get(i).map(|s| s.trim()).unwrap_or("");
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    CliError::input(format!(
                        "{}:{}: column `{name}`: {s:?} is not a finite number",
                        path.display(),
                        ln + 1
                    ))
                })
        };
        out.push([get(ix, "px")?, get(iy, "py")?, get(iz, "pz")?]);
    }
    Ok(out)
}

/// Field model from `--calibration` and/or `--system`.
pub fn field_model(
    calibration: &Option<PathBuf>,
    system: &Option<String>,
) -> Result<(FieldModel, String), CliError> {
    match (calibration, system) {
        (Some(c), None) => {
            let m = load_mpem_yaml(c).map_err(|e| CliError::input(e.to_string()))?;
            Ok((m, format!("calibration {}", c.display())))
        }
        (c, Some(_)) => {
            let s = system_with(c, system)?;
            let d = s.field_description();
            Ok((s.field, d))
        }
        (None, None) => Err(CliError::input("no field model: give --calibration FILE (an MSRL MPEM YAML) or --system NAME (e.g. octomag, navion)")),
    }
}

/// A system from `--system` (optionally with `--calibration`), or from a bare calibration.
pub fn system_with(
    calibration: &Option<PathBuf>,
    system: &Option<String>,
) -> Result<System, CliError> {
    crate::config::discovery::system_with(calibration, system).map_err(CliError::input)
}

/// Write text to `--out FILE` or stdout.
pub fn emit(out: &Option<PathBuf>, text: &str) -> Result<(), CliError> {
    match out {
        Some(p) => std::fs::write(p, text).map_err(|e| {
            CliError::input(format!("{}: cannot write: {e} — check --out", p.display()))
        }),
        None => {
            use std::io::Write;
            let mut so = std::io::stdout().lock();
            let _ = so.write_all(text.as_bytes());
            Ok(())
        }
    }
}
