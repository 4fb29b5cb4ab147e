//! Build script: (1) the bundled defaults — `stdlib/`, the shipped calibrations (systems,
//! agents, setups, MSRL files with their licences) and `experiments/` — become a table of
//! `include_bytes!` in `$OUT_DIR/bundled_files.rs`, so an installed binary works in any
//! directory; (2) build provenance: the git commit and dirty flag of the source tree, when it
//! is a git checkout, as `EMNS_BUILD_COMMIT` / `EMNS_BUILD_DIRTY` (" (dirty)" or empty). No path of the build machine reaches the
//! binary's behaviour: the table's keys are repository-relative.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The folders embedded, repository-relative, and the file extensions kept from each.
const BUNDLED: &[(&str, &[&str])] = &[
    ("stdlib", &["rhai"]),
    ("calibrations/systems", &["toml"]),
    ("calibrations/agents", &["toml"]),
    ("calibrations/setups", &["toml"]),
    ("calibrations/msrl", &["yaml", "txt", "md"]),
    ("experiments", &["rhai", "json", "toml"]),
];

fn main() {
    let root = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets it"));
    let mut table = String::from(
        "/// Every bundled file: (repository-relative path, contents), sorted by path.\n\
         pub static FILES: &[(&str, &[u8])] = &[\n",
    );
    let mut files: Vec<(String, PathBuf)> = Vec::new();
    for (dir, exts) in BUNDLED {
        let abs = root.join(dir);
        println!("cargo:rerun-if-changed={}", abs.display());
        let Ok(rd) = std::fs::read_dir(&abs) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            let keep = p.is_file()
                && p.extension()
                    .and_then(|x| x.to_str())
                    .is_some_and(|x| exts.contains(&x));
            if keep {
                let name = p.file_name().and_then(|n| n.to_str()).expect("utf-8 name");
                files.push((format!("{dir}/{name}"), p));
            }
        }
    }
    files.sort();
    for (rel, abs) in &files {
        writeln!(
            table,
            "    ({rel:?}, include_bytes!({:?})),",
            abs.display().to_string()
        )
        .expect("string");
    }
    table.push_str("];\n");
    std::fs::write(out.join("bundled_files.rs"), table).expect("write bundled_files.rs");

    let (commit, dirty) = git_state(&root);
    println!("cargo:rustc-env=EMNS_BUILD_COMMIT={commit}");
    println!(
        "cargo:rustc-env=EMNS_BUILD_DIRTY={}",
        if dirty { " (dirty)" } else { "" }
    );
    for p in ["src", "Cargo.toml", "build.rs"] {
        println!("cargo:rerun-if-changed={}", root.join(p).display());
    }
    let git = root.join(".git");
    for p in ["HEAD", "index", "refs"] {
        if git.join(p).exists() {
            println!("cargo:rerun-if-changed={}", git.join(p).display());
        }
    }
}

/// (commit, dirty) of the checkout at `root`, or ("unknown", false).
fn git_state(root: &Path) -> (String, bool) {
    if !root.join(".git").exists() {
        return ("unknown".into(), false);
    }
    let run = |args: &[&str]| {
        Command::new("git")
            .arg("-C")
            .arg(root)
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    match run(&["rev-parse", "HEAD"]) {
        Some(commit) if !commit.is_empty() => {
            let dirty = run(&["status", "--porcelain", "--untracked-files=no"])
                .is_some_and(|s| !s.is_empty());
            (commit, dirty)
        }
        _ => ("unknown".into(), false),
    }
}
