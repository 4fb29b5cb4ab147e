//! Feasibility-margin maps (the paper's workspace figures) as a study: a map's resolved
//! definition ([`Map`]: field model, current limits, margin kind, its points), its margins,
//! its CSV rows and PNG, and the folder a sharded map is computed into — the library half of
//! `emns workspace` and of Python's `emns.workspace_map` (the command parses its flags into a
//! [`Map`] and prints).
//!
//! Sharding: shard i of N computes the i-th of N contiguous blocks of the map's points (grid
//! order: x fastest, then y, then z) into `DIR/parts/part_IIIII_of_NNNNN.csv`, written
//! atomically (a part already there is kept, so a re-run resumes); [`merge_parts`] checks
//! that every part of one N is there with its number of rows and gives the rows of the
//! whole map — byte for byte those of the unsharded map. `DIR/workspace.json` holds the
//! map's definition (the flags that define it and the field model's hash): a folder of
//! another map is refused rather than mixed.
//!
//! Units: positions in m, margins in A.

use crate::allocation::feasibility::{margin_map, MarginKind};
use crate::figure::draw as plot;
use crate::magnetics::FieldModel;
use crate::study::plan::Shard;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Points of one map (a 3D grid of millions shards across machines).
pub const MAX_POINTS: usize = 200_000_000;

/// The CSV header of a map.
pub const CSV_HEADER: &str = "px,py,pz,fm_a\n";

/// The definition file of a sharded map's folder.
pub const DEFINITION: &str = "workspace.json";

/// A map's definition, resolved: the field model, limits, margin kind and its points.
pub struct Map {
    /// The field model the margins are computed with.
    pub model: FieldModel,
    /// Per coil the current limit (A).
    pub limits: Vec<f64>,
    /// Where the model came from (for the figure's title).
    pub desc: String,
    /// FM_τ or FM_b and its parameters.
    pub kind: MarginKind,
    /// A second agent held fixed at this position (m), if any.
    pub second: Option<[f64; 3]>,
    /// The map's points.
    pub shape: Shape,
}

/// The points of a map.
pub enum Shape {
    /// `n` points from `p0` to `p1` inclusive.
    Line {
        p0: [f64; 3],
        p1: [f64; 3],
        n: usize,
    },
    /// The grid's axes; point k has x fastest, then y, then z.
    Grid(Vec<f64>, Vec<f64>, Vec<f64>),
}

/// The values `lo, lo + step, …` up to `hi` (inclusive, within 1e-9 steps).
pub fn grid_axis(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let n = ((hi - lo) / step + 1e-9).floor() as usize + 1;
    (0..n).map(|k| lo + step * k as f64).collect()
}

impl Shape {
    /// Number of points.
    pub fn len(&self) -> usize {
        match self {
            Shape::Line { n, .. } => *n,
            Shape::Grid(xs, ys, zs) => xs.len() * ys.len() * zs.len(),
        }
    }

    /// Whether there is no point.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Point `k` (m).
    pub fn point(&self, k: usize) -> [f64; 3] {
        match self {
            Shape::Line { p0, p1, n } => {
                let s = k as f64 / (n - 1) as f64;
                [
                    p0[0] + s * (p1[0] - p0[0]),
                    p0[1] + s * (p1[1] - p0[1]),
                    p0[2] + s * (p1[2] - p0[2]),
                ]
            }
            Shape::Grid(xs, ys, zs) => {
                let (nx, ny) = (xs.len(), ys.len());
                [xs[k % nx], ys[(k / nx) % ny], zs[k / (nx * ny)]]
            }
        }
    }

    /// Points `range` (m).
    pub fn points(&self, range: std::ops::Range<usize>) -> Vec<[f64; 3]> {
        range.map(|k| self.point(k)).collect()
    }
}

impl Map {
    /// The feasibility margins (A) at `points` under this map's model, limits and kind;
    /// `progress` gets the number of points done as they are.
    pub fn margins(&self, points: &[[f64; 3]], progress: &(dyn Fn(u64) + Sync)) -> Vec<f64> {
        margin_map(
            &self.model,
            self.kind,
            &self.limits,
            self.second,
            points,
            progress,
        )
    }

    /// The map as a PNG: a line plot, or the grid's heatmap slices with the coils.
    pub fn render_png(&self, out: &Path, points: &[[f64; 3]], fm: &[f64]) -> Result<(), String> {
        let desc = &self.desc;
        let title = format!(
            "{} · {} · ī = {:.0} A{}",
            match self.kind {
                MarginKind::Torque { tau_max_nm, .. } =>
                    format!("FM_τ torque, τ_max = {:.0} mN·m", 1e3 * tau_max_nm),
                MarginKind::Field { field_t } =>
                    format!("FM_b field alignment, |b| = {:.0} mT", 1e3 * field_t),
            },
            desc.rsplit('/').next().unwrap_or(desc),
            self.limits.iter().cloned().fold(0.0, f64::max),
            if self.second.is_some() {
                " · agent 2 fixed"
            } else {
                ""
            }
        );
        match &self.shape {
            Shape::Line { .. } => plot::line_png(out, points, fm, &title),
            Shape::Grid(xs, ys, zs) => plot::heatmap_png(
                out,
                xs,
                ys,
                zs,
                fm,
                self.second,
                &coil_centroids(&self.model),
                &title,
            ),
        }
        .map_err(|e| e.0)
    }
}

/// The CSV rows (no header) of `points` and their margins (shortest round-trip numbers).
pub fn csv_rows(points: &[[f64; 3]], fm: &[f64]) -> String {
    let mut s = String::with_capacity(points.len() * 48);
    for (p, v) in points.iter().zip(fm) {
        let _ = writeln!(s, "{},{},{},{}", p[0], p[1], p[2], v);
    }
    s
}

/// Claim `dir` for a map (or check it is this map's): `workspace.json` with `args` (the
/// flags that define the map), the model's hash and the number of points.
pub fn claim(dir: &Path, args: &[String], map: &Map) -> Result<(), String> {
    std::fs::create_dir_all(dir.join("parts"))
        .map_err(|e| format!("{}: cannot create: {e} — check --out", dir.display()))?;
    let def = serde_json::json!({
        "args": args,
        "model_hash": crate::magnetics::field_model::model_hash(&map.model),
        "points": map.shape.len(),
    });
    let meta = dir.join(DEFINITION);
    if let Ok(text) = std::fs::read_to_string(&meta) {
        let theirs: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
        let same = ["args", "model_hash", "points"]
            .iter()
            .all(|k| theirs[*k] == def[*k]);
        if !same {
            return Err(format!(
                "{}: holds the parts of another map ({}); give a new --out, or delete the folder",
                meta.display(),
                theirs["args"]
            ));
        }
        return Ok(());
    }
    let mut v = def;
    v["emns"] = env!("CARGO_PKG_VERSION").into();
    let tmp = dir.join(format!("{DEFINITION}.tmp{}", std::process::id()));
    std::fs::write(&tmp, v.to_string())
        .and_then(|_| std::fs::rename(&tmp, &meta))
        .map_err(|e| format!("{}: cannot write: {e}", meta.display()))
}

/// A sharded map's definition as its folder holds it: the defining flags and the whole
/// record (with the model's hash).
pub fn read_definition(dir: &Path) -> Result<(Vec<String>, serde_json::Value), String> {
    let meta = dir.join(DEFINITION);
    let text = std::fs::read_to_string(&meta).map_err(|e| {
        format!(
            "{}: cannot read: {e} — is {} a folder written by `emns workspace --shard`?",
            meta.display(),
            dir.display()
        )
    })?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{}: not JSON: {e}", meta.display()))?;
    let args: Vec<String> = v["args"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|x| x.as_str().map(str::to_string))
                .collect()
        })
        .ok_or_else(|| format!("{}: no \"args\" list", meta.display()))?;
    Ok((args, v))
}

/// The part file of `shard` in a map's folder.
pub fn part_path(dir: &Path, shard: Shard) -> PathBuf {
    dir.join("parts")
        .join(format!("part_{:05}_of_{:05}.csv", shard.index, shard.count))
}

/// Points `[lo, hi)` of shard `shard` of a map of `n` points (contiguous blocks).
pub fn block(n: usize, shard: Shard) -> (usize, usize) {
    let at = |i: usize| ((i as u128 * n as u128) / shard.count as u128) as usize;
    (at(shard.index), at(shard.index + 1))
}

/// What one shard did.
pub enum ShardDone {
    /// Its part was there already.
    Kept { part: PathBuf, lo: usize, hi: usize },
    /// Its part was computed now.
    Computed { part: PathBuf, lo: usize, hi: usize },
}

/// Compute shard `shard` of `map` into `dir` (claimed before) unless its part is there;
/// `margins` computes the margins of the shard's points (with the caller's progress).
pub fn run_shard(
    dir: &Path,
    map: &Map,
    shard: Shard,
    margins: impl FnOnce(&[[f64; 3]]) -> Vec<f64>,
) -> Result<ShardDone, String> {
    let (lo, hi) = block(map.shape.len(), shard);
    let part = part_path(dir, shard);
    if part.is_file() {
        return Ok(ShardDone::Kept { part, lo, hi });
    }
    let points = map.shape.points(lo..hi);
    let fm = margins(&points);
    let tmp = part.with_extension(format!("csv.tmp{}", std::process::id()));
    std::fs::write(&tmp, csv_rows(&points, &fm))
        .and_then(|_| std::fs::rename(&tmp, &part))
        .map_err(|e| format!("{}: cannot write: {e}", part.display()))?;
    Ok(ShardDone::Computed { part, lo, hi })
}

/// The rows (no header) of a sharded map whose parts are all in `dir`, and the number of
/// parts: every part of one shard count N must be there with its block's number of rows,
/// and the field model must be the one the shards used (`definition`'s hash).
pub fn merge_parts(
    dir: &Path,
    map: &Map,
    definition: &serde_json::Value,
) -> Result<(String, usize), String> {
    let hash = crate::magnetics::field_model::model_hash(&map.model);
    if definition["model_hash"].as_str() != Some(hash.as_str()) {
        return Err(format!(
            "{}: the field model changed since the shards ran (hash {} then, {hash} now) — re-run the shards",
            dir.join(DEFINITION).display(),
            definition["model_hash"]
        ));
    }
    // the parts: all of one count N, indices 0..N
    let parts_dir = dir.join("parts");
    let mut counts: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    let entries = std::fs::read_dir(&parts_dir)
        .map_err(|e| format!("{}: cannot read: {e}", parts_dir.display()))?;
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(rest) = name
            .strip_prefix("part_")
            .and_then(|r| r.strip_suffix(".csv"))
        else {
            continue;
        };
        if let Some((i, n)) = rest.split_once("_of_") {
            if let (Ok(i), Ok(n)) = (i.parse::<usize>(), n.parse::<usize>()) {
                counts.entry(n).or_default().push(i);
            }
        }
    }
    let (count, have) = match (counts.len(), counts.iter().next()) {
        (1, Some((&count, have))) => (count, have),
        _ => {
            return Err(format!(
                "{}: {} — every shard of one --shard i/N must be there (parts of several N: {:?})",
                parts_dir.display(),
                if counts.is_empty() {
                    "no parts yet"
                } else {
                    "parts of different shard counts"
                },
                counts.keys().collect::<Vec<_>>()
            ))
        }
    };
    let missing: Vec<usize> = (0..count).filter(|i| !have.contains(i)).collect();
    if let Some(first) = missing.first() {
        return Err(format!(
            "{}: {} of {count} shards missing ({}) — run them (e.g. --shard {first}/{count})",
            parts_dir.display(),
            missing.len(),
            missing
                .iter()
                .take(10)
                .map(|i| i.to_string())
                .collect::<Vec<_>>()
                .join(", "),
        ));
    }
    let n = map.shape.len();
    let mut rows = String::new();
    for index in 0..count {
        let shard = Shard { index, count };
        let part = part_path(dir, shard);
        let text = std::fs::read_to_string(&part)
            .map_err(|e| format!("{}: cannot read: {e}", part.display()))?;
        let (lo, hi) = block(n, shard);
        let lines = text.lines().count();
        if lines != hi - lo {
            return Err(format!(
                "{}: {lines} rows, shard {index}/{count} has {} points — delete it and run the shard again",
                part.display(),
                hi - lo
            ));
        }
        rows.push_str(&text);
    }
    Ok((rows, count))
}

/// The margins of a map's CSV rows (the last column), NaN where a row does not parse.
pub fn margins_of_rows(rows: &str) -> Vec<f64> {
    rows.lines()
        .map(|l| {
            l.rsplit(',')
                .next()
                .and_then(|v| v.parse::<f64>().ok())
                .unwrap_or(f64::NAN)
        })
        .collect()
}

/// Each coil's position for plotting: the |b₁|-weighted centroid of its sources within
/// 1 m of the origin (calibrations fit far-away sources for background fields).
fn coil_centroids(model: &FieldModel) -> Vec<[f64; 3]> {
    model
        .coils
        .iter()
        .map(|c| {
            let mut acc = [0.0; 3];
            let mut w = 0.0;
            for s in &c.sources {
                let r = (s.position_m.iter().map(|v| v * v).sum::<f64>()).sqrt();
                let wk = s.coefficients.first().map(|v| v.abs()).unwrap_or(0.0);
                if r < 1.0 && wk > 0.0 {
                    for k in 0..3 {
                        acc[k] += wk * s.position_m[k];
                    }
                    w += wk;
                }
            }
            if w > 0.0 {
                [acc[0] / w, acc[1] / w, acc[2] / w]
            } else {
                [f64::NAN; 3]
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_blocks_cover_the_map_once_in_order() {
        for n in [1usize, 7, 100, 1001] {
            for count in [1usize, 2, 3, 16] {
                let mut next = 0;
                for index in 0..count {
                    let (lo, hi) = block(n, Shard { index, count });
                    assert_eq!(lo, next, "n {n} count {count} index {index}");
                    assert!(hi >= lo);
                    next = hi;
                }
                assert_eq!(next, n);
            }
        }
    }

    #[test]
    fn grid_points_run_x_fastest() {
        let s = Shape::Grid(grid_axis(0.0, 0.02, 0.01), vec![0.0, 1.0], vec![5.0]);
        assert_eq!(s.len(), 6);
        assert_eq!(s.point(0), [0.0, 0.0, 5.0]);
        assert_eq!(s.point(2), [0.02, 0.0, 5.0]);
        assert_eq!(s.point(3), [0.0, 1.0, 5.0]);
        let fm = margins_of_rows("0,0,0,1.5\n1,1,1,x\n");
        assert_eq!(fm.len(), 2);
        assert_eq!(fm[0], 1.5);
        assert!(fm[1].is_nan());
    }
}
