//! `emns workspace`: feasibility-margin maps along a line or over a grid, as CSV
//! (`px,py,pz,fm_a`) or as a PNG like the paper's workspace figures.
//!
//! Maps too large for one machine shard: `--shard i/N --out DIR` (or a Slurm array task's
//! `SLURM_ARRAY_TASK_*`) computes the i-th of N contiguous blocks of the map's points (grid
//! order: x fastest, then y, then z) into `DIR/parts/part_IIIII_of_NNNNN.csv` (written
//! atomically; a part already there is skipped, so a re-run resumes); `merge DIR` checks
//! every part of one N is there and writes the CSV — byte for byte the unsharded one — or
//! the PNG; `slurm … --out DIR` writes the job array and its afterok merge job
//! ([`super::slurm_job`]). `DIR/workspace.json` holds the map's definition (its flags and
//! the field model's hash): a folder of another map is refused rather than mixed.

use super::parse::{emit, floats, system_with};
use super::CliError;
use crate::allocation::feasibility::{margin_map, MarginKind};
use crate::figure::draw as plot;
use crate::study::plan::Shard;
use indicatif::{ProgressBar, ProgressStyle};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// `emns workspace [MAP FLAGS]`, or `emns workspace merge|slurm …`.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct WorkspaceCmd {
    #[command(subcommand)]
    command: Option<WorkspaceSub>,
    #[command(flatten)]
    map: Box<WorkspaceArgs>,
}

#[derive(clap::Subcommand, Debug)]
enum WorkspaceSub {
    /// Merge the parts of a sharded map (a folder written with --shard) into one CSV or PNG.
    Merge(MergeArgs),
    /// Write a Slurm job array computing a map in shards, and a merge job that runs after it.
    Slurm(Box<SlurmArgs>),
}

#[derive(clap::Args, Debug)]
struct MergeArgs {
    /// The folder the shards wrote (`--out DIR` with `--shard`).
    dir: PathBuf,
    /// csv or png.
    #[arg(long, default_value = "csv", value_parser = ["csv", "png"])]
    format: String,
    /// Output file (default: DIR/map.csv or DIR/map.png).
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
struct SlurmArgs {
    #[command(flatten)]
    map: WorkspaceArgs,
    #[command(flatten)]
    job: super::slurm_job::JobArgs,
}

#[derive(clap::Args, Debug)]
pub struct WorkspaceArgs {
    /// MSRL MPEM calibration YAML.
    #[arg(long)]
    calibration: Option<PathBuf>,
    /// Shipped system name (octomag, navion) or system TOML path.
    #[arg(long)]
    system: Option<String>,
    /// torque (FM_τ) or field (FM_b); required (checked by emns: clap cannot require a
    /// flag only when no subcommand is given).
    #[arg(long, value_parser = ["torque", "field"])]
    paradigm: Option<String>,
    /// x0,y0,z0:x1,y1,z1:N — N points from p0 to p1 inclusive (m).
    #[arg(long, allow_hyphen_values = true)]
    line: Option<String>,
    /// xmin,xmax,ymin,ymax,zmin,zmax (m) with --step.
    #[arg(long, allow_hyphen_values = true)]
    grid: Option<String>,
    /// Grid step (m).
    #[arg(long)]
    step: Option<f64>,
    /// Dipole moment |m| (A·m²).
    #[arg(long, default_value_t = 1.8)]
    moment: f64,
    /// Pivot → magnet distance ℓ_m (m).
    #[arg(long, default_value_t = 0.033)]
    lever: f64,
    /// Torque bound τ̄ (N·m).
    #[arg(long, default_value_t = 0.01)]
    tau_max: f64,
    /// Field magnitude |b| for field alignment (T).
    #[arg(long, default_value_t = 0.025)]
    field_t: f64,
    /// Current limit ī (A); default: the system's operating limits.
    #[arg(long)]
    i_max: Option<f64>,
    /// Fix a second agent at x,y,z (m) (two-agent margins).
    #[arg(long, allow_hyphen_values = true)]
    second_agent: Option<String>,
    /// csv or png.
    #[arg(long, default_value = "csv", value_parser = ["csv", "png"])]
    format: String,
    /// Output file (required for png); with --shard, and for `slurm`, the map's folder.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Only shard i of N (contiguous blocks of points) into the folder --out; default from
    /// SLURM_ARRAY_TASK_ID/MIN/COUNT when under a Slurm job array.
    #[arg(long, value_name = "i/N")]
    shard: Option<String>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

fn grid_axis(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let n = ((hi - lo) / step + 1e-9).floor() as usize + 1;
    (0..n).map(|k| lo + step * k as f64).collect()
}

/// A map's definition, resolved: the field model, limits, margin kind and its points.
struct Map {
    model: crate::magnetics::FieldModel,
    limits: Vec<f64>,
    desc: String,
    kind: MarginKind,
    second: Option<[f64; 3]>,
    shape: Shape,
}

enum Shape {
    /// `n` points from `p0` to `p1` inclusive.
    Line {
        p0: [f64; 3],
        p1: [f64; 3],
        n: usize,
    },
    /// The grid's axes; point k has x fastest, then y, then z.
    Grid(Vec<f64>, Vec<f64>, Vec<f64>),
}

impl Shape {
    fn len(&self) -> usize {
        match self {
            Shape::Line { n, .. } => *n,
            Shape::Grid(xs, ys, zs) => xs.len() * ys.len() * zs.len(),
        }
    }

    fn point(&self, k: usize) -> [f64; 3] {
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

    fn points(&self, range: std::ops::Range<usize>) -> Vec<[f64; 3]> {
        range.map(|k| self.point(k)).collect()
    }
}

/// Resolve and check a map's flags.
fn prepare(a: &WorkspaceArgs) -> Result<Map, CliError> {
    // limits: --i-max, else the system's
    let (model, limits, desc) = match (a.i_max, &a.calibration, &a.system) {
        (Some(i), Some(c), None) => {
            let m = crate::magnetics::yaml::load_mpem_yaml(c)?;
            let n = m.n_coils();
            (m, vec![i; n], format!("calibration {}", c.display()))
        }
        _ => {
            let s = system_with(&a.calibration, &a.system)?;
            let n = s.coils.len();
            let lim = a
                .i_max
                .map(|i| vec![i; n])
                .unwrap_or_else(|| s.max_currents_a());
            let d = s.field_description();
            (s.field, lim, d)
        }
    };
    if limits.iter().any(|l| !(l.is_finite() && *l > 0.0)) {
        return Err(CliError::input("--i-max: must be a positive current in A"));
    }
    for (flag, v) in [
        ("--moment", a.moment),
        ("--tau-max", a.tau_max),
        ("--field-t", a.field_t),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(CliError::input(format!(
                "{flag} {v}: must be a positive finite number"
            )));
        }
    }
    if !(a.lever.is_finite() && a.lever >= 0.0) {
        return Err(CliError::input(format!(
            "--lever {}: must be a non-negative length in m",
            a.lever
        )));
    }
    let paradigm = a.paradigm.as_deref().ok_or_else(|| {
        CliError::input("emns workspace needs --paradigm torque (FM_τ) or --paradigm field (FM_b)")
    })?;
    let kind = match paradigm {
        "torque" => MarginKind::Torque {
            moment_am2: a.moment,
            lever_m: a.lever,
            tau_max_nm: a.tau_max,
        },
        _ => MarginKind::Field { field_t: a.field_t },
    };
    let second = match &a.second_agent {
        Some(s) => {
            let v = floats(s, 3, "--second-agent")?;
            Some([v[0], v[1], v[2]])
        }
        None => None,
    };
    let shape = match (&a.line, &a.grid) {
        (Some(l), None) => {
            let parts: Vec<&str> = l.split(':').collect();
            if parts.len() != 3 {
                return Err(CliError::input(format!("--line {l:?}: expected x0,y0,z0:x1,y1,z1:N")));
            }
            let p0 = floats(parts[0], 3, "--line start")?;
            let p1 = floats(parts[1], 3, "--line end")?;
            let n: usize = parts[2].trim().parse().ok().filter(|&n| n >= 2).ok_or_else(|| CliError::input(format!("--line: N = {:?} must be an integer ≥ 2", parts[2])))?;
            if n > MAX_POINTS {
                return Err(CliError::input(format!("--line: {n} points is too many (at most {MAX_POINTS})")));
            }
            Shape::Line { p0: [p0[0], p0[1], p0[2]], p1: [p1[0], p1[1], p1[2]], n }
        }
        (None, Some(g)) => {
            let v = floats(g, 6, "--grid")?;
            let step = a.step.filter(|s| s.is_finite() && *s > 0.0).ok_or_else(|| CliError::input("--grid needs --step S (m, > 0)"))?;
            for k in 0..3 {
                if v[2 * k] > v[2 * k + 1] {
                    return Err(CliError::input(format!("--grid: axis {k} min {} > max {}", v[2 * k], v[2 * k + 1])));
                }
            }
            // checked before the axes are built: a tiny step would otherwise allocate them
            let count = |k: usize| ((v[2 * k + 1] - v[2 * k]) / step + 1e-9).floor() + 1.0;
            let total = count(0) * count(1) * count(2);
            if total > MAX_POINTS as f64 {
                return Err(CliError::input(format!("--grid: {total:.0} points is too many (at most {MAX_POINTS}) — use a larger --step")));
            }
            Shape::Grid(grid_axis(v[0], v[1], step), grid_axis(v[2], v[3], step), grid_axis(v[4], v[5], step))
        }
        _ => return Err(CliError::input("emns workspace needs exactly one of --line x0,y0,z0:x1,y1,z1:N and --grid xmin,xmax,ymin,ymax,zmin,zmax --step S")),
    };
    Ok(Map {
        model,
        limits,
        desc,
        kind,
        second,
        shape,
    })
}

/// A workspace map as its flags define it, for the library's other faces (Python's
/// `emns.workspace_map` and `emns.feasibility_margin`): the same checks, points and
/// margins as `emns workspace`.
pub struct MapDef(Map);

impl MapDef {
    /// Resolve and check the map's flags (the command's errors).
    pub fn from_args(a: &WorkspaceArgs) -> Result<MapDef, CliError> {
        prepare(a).map(MapDef)
    }

    /// Points of the map.
    pub fn len(&self) -> usize {
        self.0.shape.len()
    }

    /// Whether the map has no point.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Points `range` of the map (grid order: x fastest, then y, then z), in m.
    pub fn points(&self, range: std::ops::Range<usize>) -> Vec<[f64; 3]> {
        self.0.shape.points(range)
    }

    /// The feasibility margins (A) at `points` under this map's model, limits and kind;
    /// `progress` gets the points done as they are.
    pub fn margins(&self, points: &[[f64; 3]], progress: &(dyn Fn(u64) + Sync)) -> Vec<f64> {
        margin_map(
            &self.0.model,
            self.0.kind,
            &self.0.limits,
            self.0.second,
            points,
            progress,
        )
    }
}

/// Points of one map (a 3D grid of millions shards across machines).
const MAX_POINTS: usize = 200_000_000;

/// The margins at `points`, with a progress bar unless `quiet`.
fn margins(map: &Map, points: &[[f64; 3]], quiet: bool) -> Vec<f64> {
    let pb = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(points.len() as u64)
    };
    pb.set_style(
        ProgressStyle::with_template(
            "{spinner} FM {pos}/{len} points [{elapsed_precise}] {per_sec}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let fm = margin_map(
        &map.model,
        map.kind,
        &map.limits,
        map.second,
        points,
        &|d| pb.inc(d),
    );
    pb.finish_and_clear();
    fm
}

const CSV_HEADER: &str = "px,py,pz,fm_a\n";

/// The CSV rows (no header) of `points` and their margins.
fn csv_rows(points: &[[f64; 3]], fm: &[f64]) -> String {
    let mut s = String::with_capacity(points.len() * 48);
    for (p, v) in points.iter().zip(fm) {
        let _ = writeln!(s, "{},{},{},{}", p[0], p[1], p[2], v);
    }
    s
}

fn render_png(out: &Path, map: &Map, points: &[[f64; 3]], fm: &[f64]) -> Result<(), CliError> {
    let desc = &map.desc;
    let title = format!(
        "{} · {} · ī = {:.0} A{}",
        match map.kind {
            MarginKind::Torque { tau_max_nm, .. } =>
                format!("FM_τ torque, τ_max = {:.0} mN·m", 1e3 * tau_max_nm),
            MarginKind::Field { field_t } =>
                format!("FM_b field alignment, |b| = {:.0} mT", 1e3 * field_t),
        },
        desc.rsplit('/').next().unwrap_or(desc),
        map.limits.iter().cloned().fold(0.0, f64::max),
        if map.second.is_some() {
            " · agent 2 fixed"
        } else {
            ""
        }
    );
    match &map.shape {
        Shape::Line { .. } => plot::line_png(out, points, fm, &title)?,
        Shape::Grid(xs, ys, zs) => plot::heatmap_png(
            out,
            xs,
            ys,
            zs,
            fm,
            map.second,
            &coil_centroids(&map.model),
            &title,
        )?,
    }
    Ok(())
}

pub fn run(a: WorkspaceCmd) -> Result<(), CliError> {
    match a.command {
        None => map_cmd(*a.map),
        Some(WorkspaceSub::Merge(m)) => merge_cmd(m),
        Some(WorkspaceSub::Slurm(s)) => slurm_cmd(*s),
    }
}

fn map_cmd(a: WorkspaceArgs) -> Result<(), CliError> {
    let shard = match &a.shard {
        Some(s) => Some(Shard::parse(s).map_err(CliError::input)?),
        None => Shard::from_slurm(|k| std::env::var(k).ok()).map_err(CliError::input)?,
    };
    let map = prepare(&a)?;
    if let Some(shard) = shard {
        return shard_cmd(&a, &map, shard);
    }
    let points = map.shape.points(0..map.shape.len());
    let fm = margins(&map, &points, a.quiet);
    match a.format.as_str() {
        "png" => {
            let out = a
                .out
                .as_ref()
                .ok_or_else(|| CliError::input("--format png needs --out FILE.png"))?;
            render_png(out, &map, &points, &fm)
        }
        _ => emit(&a.out, &format!("{CSV_HEADER}{}", csv_rows(&points, &fm))),
    }
}

/// The flags that define a map (not where or how it is written), paths made absolute: what
/// `workspace.json` records and what the Slurm tasks are given.
fn definition_args(a: &WorkspaceArgs) -> Vec<String> {
    let mut v = vec![
        "--paradigm".to_string(),
        a.paradigm.clone().unwrap_or_default(),
    ];
    let mut push = |flag: &str, value: String| {
        v.push(flag.to_string());
        v.push(value);
    };
    if let Some(c) = &a.calibration {
        push("--calibration", absolute(c).display().to_string());
    }
    if let Some(s) = &a.system {
        let p = Path::new(s);
        let s = if p.is_file() {
            absolute(p).display().to_string()
        } else {
            s.clone()
        };
        push("--system", s);
    }
    if let Some(l) = &a.line {
        push("--line", l.clone());
    }
    if let Some(g) = &a.grid {
        push("--grid", g.clone());
    }
    if let Some(st) = a.step {
        push("--step", st.to_string());
    }
    push("--moment", a.moment.to_string());
    push("--lever", a.lever.to_string());
    push("--tau-max", a.tau_max.to_string());
    push("--field-t", a.field_t.to_string());
    if let Some(i) = a.i_max {
        push("--i-max", i.to_string());
    }
    if let Some(s) = &a.second_agent {
        push("--second-agent", s.clone());
    }
    v
}

fn absolute(p: &Path) -> PathBuf {
    super::slurm_job::absolute(p)
}

const DEFINITION: &str = "workspace.json";

/// Claim `dir` for the map (or check it is its own): `workspace.json` with the definition.
fn claim(dir: &Path, a: &WorkspaceArgs, map: &Map) -> Result<(), CliError> {
    std::fs::create_dir_all(dir.join("parts")).map_err(|e| {
        CliError::input(format!(
            "{}: cannot create: {e} — check --out",
            dir.display()
        ))
    })?;
    let def = serde_json::json!({
        "args": definition_args(a),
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
            return Err(CliError::input(format!(
                "{}: holds the parts of another map ({}); give a new --out, or delete the folder",
                meta.display(),
                theirs["args"]
            )));
        }
        return Ok(());
    }
    let mut v = def;
    v["emns"] = env!("CARGO_PKG_VERSION").into();
    let tmp = dir.join(format!("{DEFINITION}.tmp{}", std::process::id()));
    std::fs::write(&tmp, v.to_string())
        .and_then(|_| std::fs::rename(&tmp, &meta))
        .map_err(|e| CliError::input(format!("{}: cannot write: {e}", meta.display())))
}

fn part_path(dir: &Path, shard: Shard) -> PathBuf {
    dir.join("parts")
        .join(format!("part_{:05}_of_{:05}.csv", shard.index, shard.count))
}

/// Points `[lo, hi)` of shard `shard` of a map of `n` points (contiguous blocks).
fn block(n: usize, shard: Shard) -> (usize, usize) {
    let at = |i: usize| ((i as u128 * n as u128) / shard.count as u128) as usize;
    (at(shard.index), at(shard.index + 1))
}

fn shard_cmd(a: &WorkspaceArgs, map: &Map, shard: Shard) -> Result<(), CliError> {
    let dir = a.out.as_ref().ok_or_else(|| {
        CliError::input("--shard (or a Slurm array task) needs --out DIR, the map's folder")
    })?;
    claim(dir, a, map)?;
    let n = map.shape.len();
    let (lo, hi) = block(n, shard);
    let part = part_path(dir, shard);
    let label = format!("shard {}/{}", shard.index, shard.count);
    if part.is_file() {
        println!(
            "{label}: points {lo}..{hi} of {n} are already in {}",
            part.display()
        );
        return Ok(());
    }
    let t0 = std::time::Instant::now();
    let points = map.shape.points(lo..hi);
    let fm = margins(map, &points, a.quiet);
    let tmp = part.with_extension(format!("csv.tmp{}", std::process::id()));
    std::fs::write(&tmp, csv_rows(&points, &fm))
        .and_then(|_| std::fs::rename(&tmp, &part))
        .map_err(|e| CliError::input(format!("{}: cannot write: {e}", part.display())))?;
    println!(
        "{label}: points {lo}..{hi} of {n} in {:.1} s → {}",
        t0.elapsed().as_secs_f64(),
        part.display()
    );
    Ok(())
}

/// Re-read a map's definition from its folder.
fn load_definition(dir: &Path) -> Result<(WorkspaceArgs, serde_json::Value), CliError> {
    #[derive(clap::Parser)]
    struct Reparse {
        #[command(flatten)]
        map: WorkspaceArgs,
    }
    let meta = dir.join(DEFINITION);
    let text = std::fs::read_to_string(&meta).map_err(|e| {
        CliError::input(format!(
            "{}: cannot read: {e} — is {} a folder written by `emns workspace --shard`?",
            meta.display(),
            dir.display()
        ))
    })?;
    let v: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| CliError::input(format!("{}: not JSON: {e}", meta.display())))?;
    let args: Vec<String> = v["args"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|x| x.as_str().map(str::to_string))
                .collect()
        })
        .ok_or_else(|| CliError::input(format!("{}: no \"args\" list", meta.display())))?;
    use clap::Parser as _;
    let parsed = Reparse::try_parse_from(std::iter::once("emns-workspace".to_string()).chain(args))
        .map_err(|e| CliError::input(format!("{}: args: {e}", meta.display())))?;
    Ok((parsed.map, v))
}

fn merge_cmd(m: MergeArgs) -> Result<(), CliError> {
    let (a, def) = load_definition(&m.dir)?;
    let map = prepare(&a)?;
    let hash = crate::magnetics::field_model::model_hash(&map.model);
    if def["model_hash"].as_str() != Some(hash.as_str()) {
        return Err(CliError::input(format!(
            "{}: the field model changed since the shards ran (hash {} then, {hash} now) — re-run the shards",
            m.dir.join(DEFINITION).display(),
            def["model_hash"]
        )));
    }
    // the parts: all of one count N, indices 0..N
    let parts_dir = m.dir.join("parts");
    let mut counts: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    let entries = std::fs::read_dir(&parts_dir)
        .map_err(|e| CliError::input(format!("{}: cannot read: {e}", parts_dir.display())))?;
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
    if counts.len() != 1 {
        return Err(CliError::input(format!(
            "{}: {} — every shard of one --shard i/N must be there (parts of several N: {:?})",
            parts_dir.display(),
            if counts.is_empty() {
                "no parts yet"
            } else {
                "parts of different shard counts"
            },
            counts.keys().collect::<Vec<_>>()
        )));
    }
    let (&count, have) = counts.iter().next().expect("one count");
    let missing: Vec<usize> = (0..count).filter(|i| !have.contains(i)).collect();
    if !missing.is_empty() {
        return Err(CliError::input(format!(
            "{}: {} of {count} shards missing ({}) — run them (e.g. --shard {}/{count})",
            parts_dir.display(),
            missing.len(),
            missing
                .iter()
                .take(10)
                .map(|i| i.to_string())
                .collect::<Vec<_>>()
                .join(", "),
            missing[0]
        )));
    }
    let n = map.shape.len();
    let mut rows = String::new();
    for index in 0..count {
        let shard = Shard { index, count };
        let part = part_path(&m.dir, shard);
        let text = std::fs::read_to_string(&part)
            .map_err(|e| CliError::input(format!("{}: cannot read: {e}", part.display())))?;
        let (lo, hi) = block(n, shard);
        let lines = text.lines().count();
        if lines != hi - lo {
            return Err(CliError::input(format!(
                "{}: {lines} rows, shard {index}/{count} has {} points — delete it and run the shard again",
                part.display(),
                hi - lo
            )));
        }
        rows.push_str(&text);
    }
    let default_out = m.dir.join(format!("map.{}", m.format));
    let out = m.out.unwrap_or(default_out);
    match m.format.as_str() {
        "png" => {
            let fm: Vec<f64> = rows
                .lines()
                .map(|l| {
                    l.rsplit(',')
                        .next()
                        .and_then(|v| v.parse::<f64>().ok())
                        .unwrap_or(f64::NAN)
                })
                .collect();
            let points = map.shape.points(0..n);
            render_png(&out, &map, &points, &fm)?;
        }
        _ => emit(&Some(out.clone()), &format!("{CSV_HEADER}{rows}"))?,
    }
    println!("merged {n} points from {count} parts → {}", out.display());
    Ok(())
}

fn slurm_cmd(s: SlurmArgs) -> Result<(), CliError> {
    use super::slurm_job::{sh, write_scripts, JobSpec};
    let a = &s.map;
    let dir = a
        .out
        .as_ref()
        .ok_or_else(|| CliError::input("emns workspace slurm needs --out DIR, the map's folder"))?;
    if a.shard.is_some() {
        return Err(CliError::input(
            "emns workspace slurm: --shard is given to each array task by Slurm — leave it out",
        ));
    }
    let map = prepare(a)?;
    let n = map.shape.len();
    let tasks = s.job.tasks_for(n)?;
    claim(dir, a, &map)?;
    let emns = s.job.emns_word()?;
    let out = sh(&absolute(dir).display().to_string());
    let args: Vec<String> = definition_args(a).iter().map(|x| sh(x)).collect();
    let spec = JobSpec {
        name: "emns-workspace".into(),
        what: format!("a map of {n} points"),
        array_file: "workspace.sbatch",
        task_cmd: format!("{emns} workspace {} --out {out} --quiet", args.join(" ")),
        merge_cmd: format!("{emns} workspace merge {out} --format {}", a.format),
    };
    write_scripts(dir, &s.job, &spec, tasks)?;
    let d = absolute(dir);
    println!(
        "{n} points in {tasks} array tasks: {}/workspace.sbatch, merge job {}/merge.sbatch (→ map.{})",
        d.display(),
        d.display(),
        a.format
    );
    println!("submit both with: {}/submit.sh", d.display());
    Ok(())
}

/// Each coil's position for plotting: the |b₁|-weighted centroid of its sources within
/// 1 m of the origin (calibrations fit far-away sources for background fields).
fn coil_centroids(model: &crate::magnetics::FieldModel) -> Vec<[f64; 3]> {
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
