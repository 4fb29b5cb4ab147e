//! Split recordings read as one run. `--record-split-mb/-s` writes `STEM_000.mcap`,
//! `STEM_001.mcap`, … each with an `emns.split` metadata record (run id, part number); the
//! log commands take the parts (all of them, in any order on the command line, or the
//! recording's given name when only its parts exist) and read them as one [`Log`]: the
//! first part's metadata and attachments, the last part's `emns.end`, counts summed, one
//! time span, and passes that run through the parts in order.
//!
//! Invariants: the parts of one run have the same run id, consecutive part numbers from 0
//! and the same channels (ids, topics, schemas); anything else is an error naming the file.

use super::reader::{Log, ReadError};
use std::path::{Path, PathBuf};

/// The metadata record that marks a part of a split recording.
pub const SPLIT_META: &str = "emns.split";

/// The file of part `k` of a split recording given as `base` (`long.mcap` → `long_003.mcap`).
pub fn part_path(base: &Path, k: usize) -> PathBuf {
    let stem = base
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "recording".into());
    base.with_file_name(format!("{stem}_{k:03}.mcap"))
}

/// The files a command was given: one recording, or the parts of a split one. A single
/// path that does not exist while `STEM_000.mcap` does stands for all the parts.
pub fn resolve(paths: &[PathBuf]) -> Vec<PathBuf> {
    if let [one] = paths {
        if !one.exists() && part_path(one, 0).exists() {
            return (0..)
                .map(|k| part_path(one, k))
                .take_while(|p| p.exists())
                .collect();
        }
    }
    paths.to_vec()
}

/// (run id, part) of a part, if it is one.
fn part_of(log: &Log) -> Option<(String, usize)> {
    let m = log.meta(SPLIT_META)?;
    Some((m.get("run_id")?.clone(), m.get("part")?.parse().ok()?))
}

/// Read the recordings `paths` (after [`resolve`]) as one run, within a window.
pub fn read_set(paths: &[PathBuf], window_ns: Option<(u64, u64)>) -> Result<Log, ReadError> {
    let paths = resolve(paths);
    let mut logs = Vec::with_capacity(paths.len());
    for p in &paths {
        logs.push(Log::read_emns(p, window_ns)?);
    }
    if logs.len() == 1 {
        return logs.pop().ok_or_else(|| unreachable_empty(&paths));
    }
    let not_part = |p: &Path, why: &str| {
        ReadError::Content {
        path: p.to_path_buf(),
        msg: format!("{why} — pass the parts of one split recording (STEM_000.mcap, STEM_001.mcap, …) or one recording"),
    }
    };
    let mut keyed = Vec::with_capacity(logs.len());
    for l in logs {
        let Some(k) = part_of(&l) else {
            return Err(not_part(
                &l.path,
                "not a part of a split recording (no emns.split metadata)",
            ));
        };
        keyed.push((k, l));
    }
    keyed.sort_by_key(|((_, k), _)| *k);
    let run = keyed[0].0 .0.clone();
    for (i, ((id, k), l)) in keyed.iter().enumerate() {
        if *id != run {
            return Err(not_part(
                &l.path,
                &format!("part of run {id}, not of run {run}"),
            ));
        }
        if *k != i {
            return Err(not_part(
                &l.path,
                &format!("part {k} where part {i} was expected (a part is missing or given twice)"),
            ));
        }
        if l.channels != keyed[0].1.channels {
            return Err(not_part(
                &l.path,
                "its channels differ from the first part's",
            ));
        }
    }
    let mut parts = keyed.into_iter().map(|(_, l)| l);
    let Some(mut first) = parts.next() else {
        return Err(unreachable_empty(&paths));
    };
    for l in parts {
        for (id, n) in &l.message_counts {
            *first.message_counts.entry(*id).or_insert(0) += n;
        }
        first.message_total += l.message_total;
        first.log_time_ns = match (first.log_time_ns, l.log_time_ns) {
            (Some((a, b)), Some((c, d))) => Some((a.min(c), b.max(d))),
            (a, b) => a.or(b),
        };
        if first.damage.is_none() {
            if let Some(d) = &l.damage {
                first.damage = Some(format!("{}: {d}", l.path.display()));
            }
        }
        first.complete &= l.complete;
        if let Some(end) = l.meta("emns.end") {
            first.metadata.retain(|(n, _)| n != "emns.end");
            first.metadata.push(("emns.end".to_string(), end.clone()));
        }
        first.parts.push(l);
    }
    Ok(first)
}

fn unreachable_empty(paths: &[PathBuf]) -> ReadError {
    ReadError::Io {
        path: paths.first().cloned().unwrap_or_default(),
        msg: "no recording given".into(),
    }
}
