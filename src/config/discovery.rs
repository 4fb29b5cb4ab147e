//! Systems and agents by name or path (setups: `super::setup::find_setup`, on top of this): a name is looked up file by file down the
//! calibration search list of [`super::paths`] (flag, environment, checkout, bundled), a
//! path (anything ending in `.toml`, or an existing file) is loaded as given. Every "not
//! found" names the flag and lists the names that would work.

use super::paths::{self, Kind};
use crate::magnetics::system::System;
use crate::magnetics::yaml::load_mpem_yaml;
use crate::magnetics::CalibrationError;
use crate::plant::agent::Agent;
use std::path::{Path, PathBuf};

/// A user's argument names a file (rather than a shipped name).
fn is_path(name_or_path: &str) -> bool {
    let p = Path::new(name_or_path);
    p.extension().is_some_and(|e| e == "toml") || crate::bundled::is_file(p)
}

/// One kind of named calibration file: its sub-folder, the flag or key that names it, and
/// what to suggest after the shipped names.
pub(super) struct Named {
    pub(super) sub: &'static str,
    pub(super) flag: &'static str,
    pub(super) also: &'static str,
}

/// `name_or_path` loaded as a path, or as `calibrations/<sub>/<name>.toml` down the search
/// list; otherwise an error that names the flag and lists the names that would work.
pub(super) fn find_named<T>(
    name_or_path: &str,
    what: Named,
    load: fn(&Path) -> Result<T, CalibrationError>,
) -> Result<T, CalibrationError> {
    if is_path(name_or_path) {
        return load(Path::new(name_or_path));
    }
    let rel = format!("{}/{name_or_path}.toml", what.sub);
    if let Some(f) = paths::find(Kind::Calibrations, &rel) {
        return load(&f);
    }
    Err(CalibrationError::invalid(
        Path::new(name_or_path),
        None,
        what.flag,
        format!(
            "no {} named `{name_or_path}` in calibrations/{}/",
            what.sub.trim_end_matches('s'),
            what.sub
        ),
        format!(
            "use one of: {}{}",
            paths::names(Kind::Calibrations, what.sub, "toml").join(", "),
            what.also
        ),
    ))
}

/// Resolve `--system NAME` (a shipped system) or a path to a system TOML.
pub fn find_system(name_or_path: &str) -> Result<System, CalibrationError> {
    let what = Named {
        sub: "systems",
        flag: "--system",
        also: "",
    };
    find_named(name_or_path, what, System::load)
}

/// Names of the shipped systems (`calibrations/systems/*.toml` down the search list).
pub fn shipped_system_names() -> Vec<String> {
    paths::names(Kind::Calibrations, "systems", "toml")
}

/// The system for a bare `--calibration FILE`: the shipped system whose `mpem_names` (or
/// name) matches the file's `System_Name`, with the calibration as its field model.
pub fn system_for_calibration(file: &Path) -> Result<System, CalibrationError> {
    let field = load_mpem_yaml(file)?;
    let want = field.name.to_lowercase();
    for name in shipped_system_names() {
        let Ok(sys) = find_system(&name) else {
            continue;
        };
        let hit = sys.mpem_names.iter().any(|n| n.to_lowercase() == want)
            || want.starts_with(&sys.name.to_lowercase());
        if hit && sys.coils.len() == field.n_coils() {
            return sys.with_calibration(file);
        }
    }
    Err(CalibrationError::invalid(
        file,
        None,
        "System_Name",
        format!(
            "`{}` matches no shipped system, so its coil limits are unknown",
            field.name
        ),
        "add --system NAME (limits from calibrations/systems/NAME.toml) or pass --i-max",
    ))
}

/// Resolve an agent name (`calibrations/agents/NAME.toml`) or a path.
pub fn find_agent(name_or_path: &str) -> Result<Agent, CalibrationError> {
    let what = Named {
        sub: "agents",
        flag: "agent",
        also: ", or give a path to an agent TOML",
    };
    find_named(name_or_path, what, Agent::load)
}

/// A system by name (with `calibration` replacing its field model), or the system a bare
/// calibration file belongs to — what `--system`/`--calibration` and the allocation
/// request's `system`/`calibration` keys select.
pub fn system_with(
    calibration: &Option<PathBuf>,
    system: &Option<String>,
) -> Result<System, String> {
    let e = |e: CalibrationError| e.to_string();
    match (calibration, system) {
        (Some(c), Some(s)) => find_system(s).map_err(e)?.with_calibration(c).map_err(e),
        (None, Some(s)) => find_system(s).map_err(e),
        (Some(c), None) => system_for_calibration(c).map_err(e),
        (None, None) => Err(
            "no system: give --system NAME (e.g. octomag, navion) and/or --calibration FILE".into(),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bundled_names_resolve_and_unknown_names_list_the_known_ones() {
        use crate::config::setup::find_setup;
        let s = find_setup("octomag-2x3d").expect("ships");
        assert_eq!(s.agents.len(), 2);
        assert_eq!(find_system("navion").expect("ships").coils.len(), 3);
        assert!(find_agent("octomag_pendulum").is_ok());
        let e = find_setup("octomag-9x9d").expect_err("unknown").to_string();
        assert!(e.contains("octomag-2x3d") && e.contains("--setup"), "{e}");
        let e = find_system("cmag-9").expect_err("unknown").to_string();
        assert!(e.contains("navion") && e.contains("octomag"), "{e}");
    }

    #[test]
    fn a_bundled_system_finds_its_calibration_beside_it() {
        let sys = System::load(&crate::bundled::path("calibrations/systems/octomag.toml"))
            .expect("bundled system loads");
        let disk = System::load(Path::new("calibrations/systems/octomag.toml")).expect("checkout");
        assert_eq!(
            crate::magnetics::field_model::model_hash(&sys.field),
            crate::magnetics::field_model::model_hash(&disk.field)
        );
    }
}
