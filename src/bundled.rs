//! The files bundled inside the binary — `stdlib/`, the shipped calibrations (systems, agents,
//! setups, the MSRL files with their licences) and `experiments/` — and the one way loaders
//! read a file, so a bundled file and a file on disk are read alike.
//!
//! A bundled file has a virtual path under [`ROOT`] (`bundled:/calibrations/systems/octomag.toml`):
//! it joins and displays like any path (a system file's `mpem_yaml = "../msrl/…"` resolves
//! next to it), names the file in error messages and recordings without naming a machine,
//! and is served from the table the build script wrote (`build.rs`). Which folders override
//! the bundled ones, and in which order, is `config::paths`'s job; this floor only reads.
//!
//! Invariants: the table is sorted by its repository-relative path; a virtual path is
//! normalised lexically (`.` and `..` removed) before lookup, so no virtual path reaches a
//! file outside the table.

use std::path::{Component, Path, PathBuf};

mod table {
    include!(concat!(env!("OUT_DIR"), "/bundled_files.rs"));
}

/// Git commit the binary was built from (`unknown` when it was built outside a checkout).
pub const GIT_COMMIT: &str = env!("EMNS_BUILD_COMMIT");
/// The checkout had uncommitted changes to tracked files when the binary was built.
pub const GIT_DIRTY: bool = !env!("EMNS_BUILD_DIRTY").is_empty();

/// The first component of every bundled file's virtual path.
pub const ROOT: &str = "bundled:";

/// The virtual path of a bundled folder or file (`rel` is repository-relative, e.g.
/// `calibrations/systems`).
pub fn path(rel: &str) -> PathBuf {
    Path::new(ROOT).join(rel)
}

/// The repository-relative name of a virtual path (`None` for a path on disk). `.` and `..`
/// are resolved lexically; a `..` above the root gives `None`.
pub fn relative(p: &Path) -> Option<String> {
    let mut comps = p.components();
    match comps.next() {
        Some(Component::Normal(c)) if c == ROOT => {}
        _ => return None,
    }
    let mut parts: Vec<&str> = Vec::new();
    for c in comps {
        match c {
            Component::Normal(s) => parts.push(s.to_str()?),
            Component::CurDir => {}
            Component::ParentDir => {
                parts.pop()?;
            }
            Component::RootDir | Component::Prefix(_) => return None,
        }
    }
    Some(parts.join("/"))
}

/// A bundled file's contents by its repository-relative path.
pub fn get(rel: &str) -> Option<&'static [u8]> {
    table::FILES
        .binary_search_by(|(k, _)| (*k).cmp(rel))
        .ok()
        .map(|i| table::FILES[i].1)
}

/// Every bundled file: (repository-relative path, contents), sorted by path.
pub fn files() -> &'static [(&'static str, &'static [u8])] {
    table::FILES
}

/// The file names (not paths) bundled directly in folder `rel`, sorted.
pub fn list(rel: &str) -> Vec<&'static str> {
    let prefix = format!("{}/", rel.trim_end_matches('/'));
    table::FILES
        .iter()
        .filter_map(|(k, _)| k.strip_prefix(prefix.as_str()))
        .filter(|n| !n.contains('/'))
        .collect()
}

/// Whether `p` names a file: a bundled one (virtual path) or one on disk.
pub fn is_file(p: &Path) -> bool {
    match relative(p) {
        Some(rel) => get(&rel).is_some(),
        None if p.starts_with(ROOT) => false,
        None => p.is_file(),
    }
}

/// Whether `p` names a folder: a bundled one (some bundled file lies in it) or one on disk.
pub fn is_dir(p: &Path) -> bool {
    match relative(p) {
        Some(rel) => {
            let prefix = format!("{}/", rel.trim_end_matches('/'));
            rel.is_empty() || table::FILES.iter().any(|(k, _)| k.starts_with(&prefix))
        }
        None if p.starts_with(ROOT) => false,
        None => p.is_dir(),
    }
}

/// The file names in folder `p` (bundled or on disk), sorted; empty when it is not a folder.
pub fn read_dir_names(p: &Path) -> Vec<String> {
    if let Some(rel) = relative(p) {
        return list(&rel).into_iter().map(str::to_string).collect();
    }
    let mut v: Vec<String> = std::fs::read_dir(p)
        .map(|rd| {
            rd.flatten()
                .filter(|e| e.path().is_file())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// Read a file's bytes, bundled or on disk.
pub fn read(p: &Path) -> std::io::Result<Vec<u8>> {
    match relative(p) {
        Some(rel) => get(&rel)
            .map(<[u8]>::to_vec)
            .ok_or_else(|| not_bundled(&rel)),
        None if p.starts_with(ROOT) => Err(not_bundled(&p.display().to_string())),
        None => std::fs::read(p),
    }
}

/// Read a file as UTF-8 text, bundled or on disk.
pub fn read_to_string(p: &Path) -> std::io::Result<String> {
    match relative(p) {
        Some(rel) => {
            let bytes = get(&rel).ok_or_else(|| not_bundled(&rel))?;
            String::from_utf8(bytes.to_vec())
                .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))
        }
        None if p.starts_with(ROOT) => Err(not_bundled(&p.display().to_string())),
        None => std::fs::read_to_string(p),
    }
}

fn not_bundled(rel: &str) -> std::io::Error {
    std::io::Error::new(
        std::io::ErrorKind::NotFound,
        format!("`{rel}` is not among the files bundled in this emns"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_bundled_and_sorted() {
        let keys: Vec<&str> = files().iter().map(|(k, _)| *k).collect();
        let mut sorted = keys.clone();
        sorted.sort();
        assert_eq!(keys, sorted);
        for rel in [
            "stdlib/release.rhai",
            "calibrations/systems/octomag.toml",
            "calibrations/setups/octomag-2x3d.toml",
            "calibrations/agents/octomag_pendulum.toml",
            "calibrations/msrl/OctoMag_Calibration.yaml",
            "calibrations/msrl/LICENSE-Apache-2.0.txt",
            "experiments/octomag_2x3d_circles.rhai",
        ] {
            assert!(get(rel).is_some_and(|b| !b.is_empty()), "{rel}");
        }
        // equal to the checkout's file, byte for byte
        let disk = std::fs::read("calibrations/msrl/OctoMag_Calibration.yaml").expect("checkout");
        assert_eq!(
            get("calibrations/msrl/OctoMag_Calibration.yaml"),
            Some(&disk[..])
        );
    }

    #[test]
    fn virtual_paths_join_and_normalise() {
        let sys = path("calibrations/systems/octomag.toml");
        assert_eq!(
            sys.display().to_string(),
            "bundled:/calibrations/systems/octomag.toml"
        );
        let yaml = sys
            .parent()
            .expect("folder")
            .join("../msrl/OctoMag_Calibration.yaml");
        assert_eq!(
            relative(&yaml).as_deref(),
            Some("calibrations/msrl/OctoMag_Calibration.yaml")
        );
        assert!(is_file(&yaml));
        assert!(read_to_string(&yaml).is_ok_and(|t| t.contains("OctoMag")));
        // no way above the root, and no disk lookup for a virtual path
        assert_eq!(relative(Path::new("bundled:/../etc/passwd")), None);
        assert!(!is_file(Path::new("bundled:/../etc/passwd")));
        assert!(read(Path::new("bundled:/stdlib/none.rhai")).is_err());
        assert!(is_dir(&path("calibrations/setups")));
        assert!(list("calibrations/setups").contains(&"octomag-2x3d.toml"));
        assert!(!is_file(Path::new("/definitely/not/here.toml")));
    }
}
