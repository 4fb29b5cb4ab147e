//! The module graph of `docs/ARCHITECTURE.md` §2 as a test, not a promise: an import scan of
//! the non-test code of `src/` finds no room importing one of its own floor or a higher one
//! (except the arrows named there, each one-way), and no folder with an import cycle between
//! its files.
//!
//! The scan reads `crate::room::…` and `super::…` paths (in `use` lines and inline) of each
//! file up to its first `#[cfg(test)]` (test modules may use anything).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Each room's floor (ARCHITECTURE §2).
const FLOORS: &[(&str, u32)] = &[
    ("bundled", 0),
    ("magnetics", 1),
    ("plant", 2),
    ("control", 3),
    ("allocation", 4),
    ("config", 5),
    ("sim", 6),
    ("runtime", 7),
    ("hw", 8),
    ("record", 8),
    ("tui", 8),
    ("script", 9),
    ("study", 10),
    ("figure", 10),
    ("cli", 11),
];

/// The named arrows between rooms of one floor (ARCHITECTURE §2).
const ARROWS: &[(&str, &str)] = &[("study", "figure"), ("tui", "record")];

fn floor(room: &str) -> Option<u32> {
    FLOORS.iter().find(|(r, _)| *r == room).map(|(_, f)| *f)
}

fn rs_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .expect("src is readable")
        .map(|e| e.expect("entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rs_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The non-test code of a file.
fn code_of(path: &Path) -> String {
    let text = std::fs::read_to_string(path).expect("readable");
    let code = match text.find("#[cfg(test)]") {
        Some(i) => &text[..i],
        None => &text[..],
    };
    // drop comments (doc links name other rooms without importing them)
    code.lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Identifiers following `prefix` in `code` (`crate::` → `hw`, `record`, …).
fn names_after(code: &str, prefix: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut rest = code;
    while let Some(i) = rest.find(prefix) {
        let before = rest[..i].chars().last();
        rest = &rest[i + prefix.len()..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue;
        }
        let name: String = rest
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        if !name.is_empty() {
            out.insert(name);
        }
    }
    out
}

/// The room of a file under `src/` (`None` for the crate root's own files).
fn room_of(src: &Path, file: &Path) -> Option<String> {
    let rel = file.strip_prefix(src).expect("under src");
    let first = rel
        .components()
        .next()?
        .as_os_str()
        .to_string_lossy()
        .to_string();
    let room = first.trim_end_matches(".rs").to_string();
    floor(&room).map(|_| room)
}

#[test]
fn no_room_imports_its_own_floor_or_a_higher_one_except_along_a_named_arrow() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rs_files(&src, &mut files);
    let mut wrong = Vec::new();
    let mut arrows_seen = BTreeSet::new();
    for f in &files {
        let Some(room) = room_of(&src, f) else {
            continue;
        };
        let mine = floor(&room).expect("room");
        for used in names_after(&code_of(f), "crate::") {
            let Some(theirs) = floor(&used) else {
                continue; // `crate::errors`, a macro path, …
            };
            if used == room || theirs < mine {
                continue;
            }
            if ARROWS.contains(&(room.as_str(), used.as_str())) {
                arrows_seen.insert((room.clone(), used.clone()));
                continue;
            }
            wrong.push(format!(
                "{} ({room}, floor {mine}) imports {used} (floor {theirs})",
                f.strip_prefix(&src).expect("under src").display()
            ));
        }
    }
    assert!(
        wrong.is_empty(),
        "imports against the floors:\n{}",
        wrong.join("\n")
    );
    // every named arrow is one-way: its head never imports its tail
    for (from, to) in &arrows_seen {
        assert!(
            !arrows_seen.contains(&(to.clone(), from.clone())),
            "the arrow {from} → {to} is used both ways"
        );
    }
}

/// The sibling modules of `dir` a file of it imports (`super::x` from a child file,
/// `crate::room::x` from anywhere in the room, `self::x`/`x::` from `mod.rs`).
fn sibling_imports(
    code: &str,
    room: &str,
    siblings: &BTreeSet<String>,
    is_mod: bool,
) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut take = |names: BTreeSet<String>| {
        out.extend(names.into_iter().filter(|n| siblings.contains(n)));
    };
    take(names_after(code, &format!("crate::{room}::")));
    if is_mod {
        take(names_after(code, "self::"));
    } else {
        take(names_after(code, "super::"));
    }
    out
}

#[test]
fn no_folder_has_an_import_cycle_between_its_files() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    for (room, _) in FLOORS {
        let dir = src.join(room);
        if !dir.is_dir() {
            continue;
        }
        let files: Vec<PathBuf> = std::fs::read_dir(&dir)
            .expect("readable")
            .map(|e| e.expect("entry").path())
            .filter(|p| p.extension().is_some_and(|e| e == "rs"))
            .collect();
        let stem = |p: &Path| p.file_stem().expect("stem").to_string_lossy().to_string();
        let siblings: BTreeSet<String> = files
            .iter()
            .map(|p| stem(p))
            .chain(
                std::fs::read_dir(&dir)
                    .expect("readable")
                    .map(|e| e.expect("entry").path())
                    .filter(|p| p.is_dir())
                    .map(|p| stem(&p)),
            )
            .filter(|s| s != "mod")
            .collect();
        let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for f in &files {
            let me = stem(f);
            if me == "mod" {
                continue;
            }
            let mut deps = sibling_imports(&code_of(f), room, &siblings, false);
            deps.remove(&me);
            graph.insert(me, deps);
        }
        // a depth-first search for a back edge
        fn visit(
            n: &str,
            g: &BTreeMap<String, BTreeSet<String>>,
            state: &mut BTreeMap<String, u8>,
            path: &mut Vec<String>,
        ) -> Option<Vec<String>> {
            match state.get(n) {
                Some(1) => {
                    let i = path.iter().position(|p| p == n).unwrap_or(0);
                    let mut cycle = path[i..].to_vec();
                    cycle.push(n.to_string());
                    return Some(cycle);
                }
                Some(_) => return None,
                None => {}
            }
            state.insert(n.to_string(), 1);
            path.push(n.to_string());
            for d in g.get(n).into_iter().flatten() {
                if let Some(c) = visit(d, g, state, path) {
                    return Some(c);
                }
            }
            path.pop();
            state.insert(n.to_string(), 2);
            None
        }
        let mut state = BTreeMap::new();
        for n in graph.keys() {
            if let Some(c) = visit(n, &graph, &mut state, &mut Vec::new()) {
                panic!("an import cycle in src/{room}/: {}", c.join(" → "));
            }
        }
    }
}
