//! Where emns finds its files, in one documented precedence (highest first):
//!
//! 1. a command-line flag (`--calibrations DIR`, `--stdlib DIR`, `--state-dir DIR`),
//! 2. an environment variable (`EMNS_CALIBRATIONS`, `EMNS_STDLIB`, `EMNS_EXPERIMENTS`,
//!    `EMNS_STATE_DIR`),
//! 3. a checkout's folder: the nearest `calibrations/` (holding `systems/`), `stdlib/`
//!    (holding `release.rhai`) or `experiments/` at or above the working directory,
//! 4. the files bundled in the binary (`bundled:/…`, see [`crate::bundled`]).
//!
//! Calibrations, stdlib modules and experiments are looked up file by file down that list,
//! so a lab folder holding one extra setup still finds every bundled system. The stores
//! (warm starts, gravity offsets) are written, so they have one folder, never a bundled
//! one and never, unasked, a checkout: flag, `EMNS_STATE_DIR`, else the user's data folder
//! (`$XDG_DATA_HOME/emns/state`, default `~/.local/share/emns/state`; on macOS
//! `~/Library/Application Support/emns/state`; on Windows `%APPDATA%\emns\state`).
//! `emns paths` prints the list this process resolved.

use std::path::{Path, PathBuf};
use std::sync::RwLock;

/// What kind of files a search list is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Systems, agents, setups and MSRL calibrations (`calibrations/`).
    Calibrations,
    /// The experiment library imported as `emns/<name>` (`stdlib/`).
    Stdlib,
    /// The shipped experiments `emns reproduce` runs (`experiments/`).
    Experiments,
}

impl Kind {
    fn folder(self) -> &'static str {
        match self {
            Kind::Calibrations => "calibrations",
            Kind::Stdlib => "stdlib",
            Kind::Experiments => "experiments",
        }
    }
    fn env(self) -> &'static str {
        match self {
            Kind::Calibrations => "EMNS_CALIBRATIONS",
            Kind::Stdlib => "EMNS_STDLIB",
            Kind::Experiments => "EMNS_EXPERIMENTS",
        }
    }
    fn flag(self) -> Option<&'static str> {
        match self {
            Kind::Calibrations => Some("--calibrations"),
            Kind::Stdlib => Some("--stdlib"),
            Kind::Experiments => None,
        }
    }
    /// A checkout's folder of this kind is recognised by this entry inside it.
    fn marker(self) -> &'static str {
        match self {
            Kind::Calibrations => "systems",
            Kind::Stdlib => "release.rhai",
            Kind::Experiments => "octomag_single_torque.rhai",
        }
    }
}

/// Where one entry of a search list came from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Origin {
    /// A command-line flag (its name).
    Flag(&'static str),
    /// An environment variable (its name).
    Env(&'static str),
    /// The nearest checkout folder above the working directory.
    Checkout,
    /// The user's data folder (stores only).
    UserData,
    /// Bundled in the binary.
    Bundled,
}

impl std::fmt::Display for Origin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Origin::Flag(n) => write!(f, "flag {n}"),
            Origin::Env(n) => write!(f, "environment {n}"),
            Origin::Checkout => {
                f.write_str("checkout (nearest folder above the working directory)")
            }
            Origin::UserData => f.write_str("user data folder"),
            Origin::Bundled => f.write_str("bundled in the binary"),
        }
    }
}

/// One folder of a search list.
#[derive(Clone, Debug)]
pub struct Source {
    /// The folder (a virtual `bundled:/…` path for the bundled files).
    pub dir: PathBuf,
    /// Why it is in the list.
    pub origin: Origin,
}

#[derive(Default)]
struct Flags {
    calibrations: Option<PathBuf>,
    stdlib: Option<PathBuf>,
    state_dir: Option<PathBuf>,
}

static FLAGS: RwLock<Flags> = RwLock::new(Flags {
    calibrations: None,
    stdlib: None,
    state_dir: None,
});

/// Set the command line's folder flags (the CLI calls this once, before anything loads).
pub fn set_flags(
    calibrations: Option<PathBuf>,
    stdlib: Option<PathBuf>,
    state_dir: Option<PathBuf>,
) {
    if let Ok(mut f) = FLAGS.write() {
        *f = Flags {
            calibrations,
            stdlib,
            state_dir,
        };
    }
}

fn flag_of(kind: Kind) -> Option<PathBuf> {
    let f = FLAGS.read().ok()?;
    match kind {
        Kind::Calibrations => f.calibrations.clone(),
        Kind::Stdlib => f.stdlib.clone(),
        Kind::Experiments => None,
    }
}

fn env_dir(name: &str) -> Option<PathBuf> {
    std::env::var_os(name)
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
}

/// The nearest folder `folder/` holding `marker` at or above the working directory.
fn checkout_dir(folder: &str, marker: &str) -> Option<PathBuf> {
    let cwd = std::env::current_dir().ok()?;
    cwd.ancestors()
        .map(|a| a.join(folder))
        .find(|d| d.join(marker).exists())
}

/// The search list for `kind`, highest precedence first; the bundled folder is always last.
pub fn search(kind: Kind) -> Vec<Source> {
    let mut v = Vec::new();
    if let (Some(d), Some(name)) = (flag_of(kind), kind.flag()) {
        v.push(Source {
            dir: d,
            origin: Origin::Flag(name),
        });
    }
    if let Some(d) = env_dir(kind.env()) {
        v.push(Source {
            dir: d,
            origin: Origin::Env(kind.env()),
        });
    }
    if let Some(d) = checkout_dir(kind.folder(), kind.marker()) {
        v.push(Source {
            dir: d,
            origin: Origin::Checkout,
        });
    }
    v.push(Source {
        dir: crate::bundled::path(kind.folder()),
        origin: Origin::Bundled,
    });
    v
}

/// The folders of [`search`] only.
pub fn dirs(kind: Kind) -> Vec<PathBuf> {
    search(kind).into_iter().map(|s| s.dir).collect()
}

/// The first file `rel` (e.g. `systems/octomag.toml`) down the search list of `kind`.
pub fn find(kind: Kind, rel: &str) -> Option<PathBuf> {
    dirs(kind)
        .into_iter()
        .map(|d| d.join(rel))
        .find(|p| crate::bundled::is_file(p))
}

/// File stems with extension `ext` in sub-folder `sub` of every folder of `kind`'s list,
/// sorted and without repeats (the names a user can pass, e.g. `--setup NAME`).
pub fn names(kind: Kind, sub: &str, ext: &str) -> Vec<String> {
    let mut v: Vec<String> = dirs(kind)
        .into_iter()
        .flat_map(|d| crate::bundled::read_dir_names(&d.join(sub)))
        .filter_map(|n| n.strip_suffix(&format!(".{ext}")).map(str::to_string))
        .collect();
    v.sort();
    v.dedup();
    v
}

/// The user's data folder for emns, by the platform's convention (`None` without a home).
pub fn user_data_dir() -> Option<PathBuf> {
    if cfg!(windows) {
        return env_dir("APPDATA").map(|d| d.join("emns"));
    }
    let home = env_dir("HOME");
    if cfg!(target_os = "macos") {
        return home.map(|h| h.join("Library/Application Support/emns"));
    }
    env_dir("XDG_DATA_HOME")
        .filter(|d| d.is_absolute())
        .or_else(|| home.map(|h| h.join(".local/share")))
        .map(|d| d.join("emns"))
}

/// The folder of the stores (warm starts, gravity offsets) and why.
pub fn state_dir() -> Source {
    if let Some(d) = FLAGS.read().ok().and_then(|f| f.state_dir.clone()) {
        return Source {
            dir: d,
            origin: Origin::Flag("--state-dir"),
        };
    }
    if let Some(d) = env_dir("EMNS_STATE_DIR") {
        return Source {
            dir: d,
            origin: Origin::Env("EMNS_STATE_DIR"),
        };
    }
    Source {
        dir: user_data_dir()
            .map(|d| d.join("state"))
            .unwrap_or_else(|| PathBuf::from(".emns-state")),
        origin: Origin::UserData,
    }
}

/// A path as a recording or a message names it: relative to the working directory when it
/// lies below it, as given when it is relative or bundled, else its file name — never an
/// absolute path of the machine that wrote it.
pub fn portable(p: &Path) -> String {
    if !p.is_absolute() {
        return p.display().to_string();
    }
    if let Ok(cwd) = std::env::current_dir() {
        if let Ok(rel) = p.strip_prefix(&cwd) {
            return rel.display().to_string();
        }
    }
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// The resolved lists as `emns paths` prints them.
pub fn report() -> String {
    let mut out = String::new();
    out.push_str(&format!(
        "emns {} (commit {}{})\n",
        env!("CARGO_PKG_VERSION"),
        crate::bundled::GIT_COMMIT,
        if crate::bundled::GIT_DIRTY {
            ", dirty"
        } else {
            ""
        }
    ));
    out.push_str("precedence: flag > environment > checkout > bundled (file by file)\n");
    for (title, kind) in [
        ("calibrations", Kind::Calibrations),
        ("stdlib", Kind::Stdlib),
        ("experiments", Kind::Experiments),
    ] {
        out.push_str(&format!("{title}:\n"));
        for s in search(kind) {
            out.push_str(&format!("  {}  [{}]\n", s.dir.display(), s.origin));
        }
    }
    let st = state_dir();
    out.push_str(&format!(
        "stores (warm starts, gravity offsets):\n  {}  [{}]\n",
        st.dir.display(),
        st.origin
    ));
    out.push_str(&format!(
        "bundled: {} files ({} bytes)\n",
        crate::bundled::files().len(),
        crate::bundled::files()
            .iter()
            .map(|(_, b)| b.len())
            .sum::<usize>()
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bundled_folder_is_last_and_found_files_exist() {
        for k in [Kind::Calibrations, Kind::Stdlib, Kind::Experiments] {
            let s = search(k);
            assert_eq!(s.last().map(|s| s.origin.clone()), Some(Origin::Bundled));
        }
        let sys = find(Kind::Calibrations, "systems/octomag.toml").expect("octomag ships");
        assert!(crate::bundled::is_file(&sys));
        assert!(names(Kind::Calibrations, "setups", "toml").contains(&"octomag-2x3d".to_string()));
        assert!(find(Kind::Stdlib, "nonexistent.rhai").is_none());
    }

    #[test]
    fn portable_paths_name_no_machine() {
        assert_eq!(portable(Path::new("runs/a.mcap")), "runs/a.mcap");
        assert_eq!(
            portable(Path::new("bundled:/calibrations/systems/octomag.toml")),
            "bundled:/calibrations/systems/octomag.toml"
        );
        assert_eq!(portable(Path::new("/some/where/else/cal.yaml")), "cal.yaml");
        let cwd = std::env::current_dir().expect("cwd");
        assert_eq!(
            portable(&cwd.join("calibrations/x.toml")),
            "calibrations/x.toml"
        );
    }
}
