//! Study plans (`PLAN.toml`, `emns sweep`): what to run and the axes to vary. The plan
//! expands to a Cartesian product of its axes' levels; run `i` decodes to one level per
//! axis (the last axis varies fastest), so a run's parameters depend only on the plan and
//! `i` — any order, any machine, any shard. A random axis has `draws` levels, each drawn
//! from its own ChaCha8 stream seeded by the plan's seed, the axis key and the level.
//!
//! ```toml
//! [study]
//! name = "latency_calibration_2x3d"
//! seed = 1
//!
//! [run]
//! kind = "simulate"          # or "script" (with script = "experiments/….rhai")
//! setup = "octomag-2x3d"
//! paradigm = "torque"
//! duration_s = 12.0
//!
//! [[axis]]
//! key = "rig.delay_ms"
//! values = [0, 10, 20, 30, 40]
//!
//! [[axis]]
//! key = "calibration.gain_error"
//! range = { from = 0.0, to = 0.2, steps = 5 }
//!
//! [[axis]]
//! key = "rig.noise_deg"
//! uniform = [0.0, 0.1]
//! draws = 3
//! ```
//!
//! Keys ([`KEYS`]): `seed`; `param.NAME` (a script's `param`); `rig.*` (the simulated rig);
//! `calibration.*` (the true field model); `control.*` (the delay compensation);
//! `setup.AGENT.*` (the placed agents).

use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The keys an axis may vary (besides `param.NAME` and `setup.AGENT.FIELD`), with units.
pub const KEYS: [(&str, &str); 15] = [
    (
        "seed",
        "the run's seed (noise, hand placement, perturbation draws)",
    ),
    ("rig.latency_ms", "motion-capture latency (ms)"),
    (
        "rig.driver_delay_ms",
        "coil-driver delay (ms, whole control periods)",
    ),
    (
        "rig.delay_ms",
        "total loop delay (ms): whole periods at the driver, the rest at the motion capture",
    ),
    ("rig.noise_deg", "motion-capture angle noise σ (°)"),
    ("rig.tilt_x_deg", "motion-capture frame tilt about x (°)"),
    ("rig.tilt_y_deg", "motion-capture frame tilt about y (°)"),
    ("rig.hand_jitter_deg", "σ of the hand's placement error (°)"),
    (
        "calibration.gain_error",
        "σ of the true model's per-coil gain error (fraction, e.g. 0.05)",
    ),
    (
        "calibration.shift_mm",
        "σ of the true model's per-coil rigid shift (mm)",
    ),
    (
        "calibration.scale",
        "every coil of the true model × this factor",
    ),
    (
        "calibration.true",
        "the true calibration: a bundled or given MPEM YAML (a string)",
    ),
    (
        "control.predictor",
        "delay compensation: 1 on (the default), 0 off (the paper's controller)",
    ),
    (
        "control.interaction",
        "cancel the agents' mutual dipole torques: 1 on (the default), 0 off",
    ),
    (
        "control.delay_error",
        "the predictor's delay estimate × (1 + this) (fraction, e.g. −0.25)",
    ),
];

/// The fields `setup.AGENT.FIELD` may vary.
pub const AGENT_FIELDS: [&str; 5] = [
    "lever_m",
    "moment_am2",
    "pivot_x_m",
    "pivot_y_m",
    "pivot_z_m",
];

/// A parsed plan.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plan {
    /// Name and seed.
    #[serde(default)]
    pub study: Study,
    /// What each run is.
    pub run: RunSpec,
    /// The axes (none: one run).
    #[serde(default, rename = "axis")]
    pub axes: Vec<Axis>,
    /// Where the plan was read from (not in the file).
    #[serde(skip)]
    pub path: PathBuf,
}

/// `[study]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Study {
    /// Shown in the results and the progress bar.
    #[serde(default)]
    pub name: String,
    /// Seed of the random axes.
    #[serde(default)]
    pub seed: u64,
}

/// `[run]`: a simulate configuration or an experiment script.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// `simulate` or `script`.
    pub kind: String,
    /// The setup (simulate; a script names its own with `// setup:`, this overrides it).
    #[serde(default)]
    pub setup: Option<String>,
    /// The script (kind = "script"), relative to the plan's folder or the working folder.
    #[serde(default)]
    pub script: Option<PathBuf>,
    /// Script parameters every run gets (axes `param.NAME` override them).
    #[serde(default)]
    pub params: BTreeMap<String, toml::Value>,
    /// `torque` or `field` (simulate).
    #[serde(default = "default_paradigm")]
    pub paradigm: String,
    /// Field magnitude of the field paradigm (mT).
    #[serde(default = "default_field_mt")]
    pub field_mt: f64,
    /// Allocation strategy (default: one_step for torque, field_alignment for field).
    #[serde(default)]
    pub allocation: Option<String>,
    /// Run length (s, simulate).
    #[serde(default = "default_duration")]
    pub duration_s: f64,
    /// Release of every agent (s, simulate).
    #[serde(default = "default_release")]
    pub release_s: f64,
    /// Start of the judging window (s; default release + 4.5 s).
    #[serde(default)]
    pub judge_from_s: Option<f64>,
    /// Integral action from the release on (simulate).
    #[serde(default = "default_true")]
    pub integrator: bool,
    /// Keep every run's MCAP recording in `OUT/recordings/`.
    #[serde(default)]
    pub record: bool,
}

fn default_paradigm() -> String {
    "torque".into()
}
fn default_field_mt() -> f64 {
    20.0
}
fn default_duration() -> f64 {
    20.0
}
fn default_release() -> f64 {
    0.5
}
fn default_true() -> bool {
    true
}

/// `[[axis]]`: a key and its levels (exactly one of `values`, `range`, `uniform`, `normal`).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// What it varies.
    pub key: String,
    /// Explicit levels (numbers or strings).
    #[serde(default)]
    pub values: Option<Vec<toml::Value>>,
    /// `steps` evenly spaced levels from `from` to `to` (both included).
    #[serde(default)]
    pub range: Option<Range>,
    /// `draws` levels drawn uniformly in `[lo, hi)`.
    #[serde(default)]
    pub uniform: Option<[f64; 2]>,
    /// `draws` levels drawn from N(mean, sd).
    #[serde(default)]
    pub normal: Option<[f64; 2]>,
    /// Number of random draws.
    #[serde(default)]
    pub draws: Option<usize>,
}

/// A linear range.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Range {
    pub from: f64,
    pub to: f64,
    pub steps: usize,
}

/// One level of an axis.
#[derive(Clone, Debug, PartialEq)]
pub enum Level {
    /// A number written as a float in the plan (or drawn, or of a range).
    Num(f64),
    /// A whole number written as an integer in the plan (seeds, integer delays): an integer
    /// column in the table.
    Int(i64),
    Text(String),
}

impl Level {
    /// The number (NaN for text).
    pub fn num(&self) -> f64 {
        match self {
            Level::Num(v) => *v,
            Level::Int(i) => *i as f64,
            Level::Text(_) => f64::NAN,
        }
    }
    /// As `--set` would write it.
    pub fn text(&self) -> String {
        match self {
            Level::Num(v) => format!("{v}"),
            Level::Int(i) => i.to_string(),
            Level::Text(s) => s.clone(),
        }
    }
}

/// Runs at most in one plan.
pub const MAX_RUNS: usize = 100_000_000;

impl Plan {
    /// Read and check a plan; errors name the file, the key and the fix.
    pub fn load(path: &Path) -> Result<Plan, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("{}: cannot read the plan: {e}", path.display()))?;
        let mut p: Plan = toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        p.path = path.to_path_buf();
        p.check().map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(p)
    }

    fn check(&self) -> Result<(), String> {
        match self.run.kind.as_str() {
            "simulate" => {
                if self.run.setup.is_none() {
                    return Err(
                        "[run] kind = \"simulate\" needs setup = \"…\" (e.g. octomag-2x3d)".into(),
                    );
                }
                if !matches!(self.run.paradigm.as_str(), "torque" | "field") {
                    return Err(format!(
                        "[run] paradigm = {:?}: write \"torque\" or \"field\"",
                        self.run.paradigm
                    ));
                }
                if !(self.run.duration_s > 0.0 && self.run.duration_s <= 3600.0) {
                    return Err("[run] duration_s: a positive number of seconds up to 3600".into());
                }
            }
            "script" => {
                if self.run.script.is_none() {
                    return Err(
                        "[run] kind = \"script\" needs script = \"experiments/….rhai\"".into(),
                    );
                }
            }
            k => {
                return Err(format!(
                    "[run] kind = {k:?}: write \"simulate\" or \"script\""
                ))
            }
        }
        let mut seen = std::collections::BTreeSet::new();
        for (n, a) in self.axes.iter().enumerate() {
            let at = format!("[[axis]] #{} (key = {:?})", n + 1, a.key);
            if !seen.insert(a.key.as_str()) {
                return Err(format!("{at}: the key is varied twice; merge the two axes"));
            }
            self.check_key(&a.key).map_err(|e| format!("{at}: {e}"))?;
            let kinds = [
                a.values.is_some(),
                a.range.is_some(),
                a.uniform.is_some(),
                a.normal.is_some(),
            ];
            if kinds.iter().filter(|b| **b).count() != 1 {
                return Err(format!(
                    "{at}: give exactly one of values = […], range = {{ from, to, steps }}, uniform = [lo, hi], normal = [mean, sd]"
                ));
            }
            if (a.uniform.is_some() || a.normal.is_some()) != a.draws.is_some() {
                return Err(format!(
                    "{at}: draws = N goes with uniform or normal (and only with them)"
                ));
            }
            let levels = self.levels(n);
            if levels.is_empty() {
                return Err(format!(
                    "{at}: no levels (empty values, steps = 0 or draws = 0)"
                ));
            }
            for l in &levels {
                match l {
                    Level::Num(v) if !v.is_finite() => {
                        return Err(format!("{at}: level {v} is not a finite number"))
                    }
                    Level::Text(_)
                        if a.key != "calibration.true" && !a.key.starts_with("param.") =>
                    {
                        return Err(format!("{at}: the levels must be numbers"))
                    }
                    _ => {}
                }
            }
        }
        let n = self
            .axes
            .iter()
            .enumerate()
            .try_fold(1usize, |acc, (k, _)| acc.checked_mul(self.levels(k).len()));
        if n.is_none_or(|n| n > MAX_RUNS) {
            return Err(format!(
                "the axes make more than {MAX_RUNS} runs; split the study into several plans"
            ));
        }
        Ok(())
    }

    fn check_key(&self, key: &str) -> Result<(), String> {
        let script_ok = key == "seed"
            || key.starts_with("param.")
            || matches!(
                key,
                "calibration.gain_error" | "calibration.shift_mm" | "calibration.true"
            );
        if self.run.kind == "script" && !script_ok {
            return Err(
                "a script sets up its own rig: declare a param in the script (e.g. `rig().sim().noise(param(\"noise_rad\", 0.0))`) and vary param.NAME"
                    .into(),
            );
        }
        if KEYS.iter().any(|(k, _)| *k == key) {
            return Ok(());
        }
        if let Some(name) = key.strip_prefix("param.") {
            if self.run.kind != "script" {
                return Err("param.NAME needs kind = \"script\"".into());
            }
            return if name.is_empty() {
                Err("write param.NAME with the script parameter's name".into())
            } else {
                Ok(())
            };
        }
        if let Some(rest) = key.strip_prefix("setup.") {
            if let Some((_, field)) = rest.rsplit_once('.') {
                if AGENT_FIELDS.contains(&field) {
                    return Ok(());
                }
            }
            return Err(format!(
                "write setup.AGENT.FIELD with FIELD one of {}",
                AGENT_FIELDS.join(", ")
            ));
        }
        Err(format!(
            "unknown key; one of {}, param.NAME, setup.AGENT.FIELD",
            KEYS.iter().map(|(k, _)| *k).collect::<Vec<_>>().join(", ")
        ))
    }

    /// The levels of axis `k`.
    pub fn levels(&self, k: usize) -> Vec<Level> {
        let a = &self.axes[k];
        if let Some(v) = &a.values {
            return v
                .iter()
                .map(|x| match x {
                    toml::Value::Integer(i) => Level::Int(*i),
                    toml::Value::Float(f) => Level::Num(*f),
                    toml::Value::String(s) => Level::Text(s.clone()),
                    other => Level::Text(other.to_string()),
                })
                .collect();
        }
        if let Some(r) = &a.range {
            let n = r.steps.min(MAX_RUNS);
            return (0..n)
                .map(|i| {
                    if n == 1 {
                        Level::Num(r.from)
                    } else {
                        Level::Num(r.from + (r.to - r.from) * i as f64 / (n - 1) as f64)
                    }
                })
                .collect();
        }
        let draws = a.draws.unwrap_or(0).min(MAX_RUNS);
        (0..draws)
            .map(|i| Level::Num(self.draw(&a.key, i, a.uniform, a.normal)))
            .collect()
    }

    fn draw(
        &self,
        key: &str,
        i: usize,
        uniform: Option<[f64; 2]>,
        normal: Option<[f64; 2]>,
    ) -> f64 {
        use rand::{Rng, SeedableRng};
        // FNV-1a of the key: each axis its own stream, stable across versions of std
        let h = key.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
            (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
        });
        let seed = self.study.seed ^ h ^ (i as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        if let Some([lo, hi]) = uniform {
            return lo + (hi - lo) * rng.gen::<f64>();
        }
        let [mean, sd] = normal.unwrap_or([0.0, 0.0]);
        let u1: f64 = rng.gen_range(f64::MIN_POSITIVE..1.0);
        let u2: f64 = rng.gen::<f64>();
        mean + sd * (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    /// Runs in the plan.
    pub fn n_runs(&self) -> usize {
        (0..self.axes.len()).map(|k| self.levels(k).len()).product()
    }

    /// The parameters of run `i` (axis key → level), in axis order.
    pub fn point(&self, i: usize) -> Vec<(String, Level)> {
        let mut rest = i;
        let mut out = Vec::with_capacity(self.axes.len());
        for k in (0..self.axes.len()).rev() {
            let lv = self.levels(k);
            out.push((self.axes[k].key.clone(), lv[rest % lv.len()].clone()));
            rest /= lv.len();
        }
        out.reverse();
        out
    }

    /// A hash of the plan's text that decides what the runs are (shards and merges of
    /// different plans are refused).
    pub fn fingerprint(&self) -> Result<String, String> {
        let text = std::fs::read(&self.path)
            .map_err(|e| format!("{}: cannot read the plan: {e}", self.path.display()))?;
        let h = text.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
            (h ^ *b as u64).wrapping_mul(0x100_0000_01b3)
        });
        Ok(format!("{h:016x}"))
    }

    /// The script's path: as written when it exists, else beside the plan.
    pub fn script_path(&self) -> Option<PathBuf> {
        let s = self.run.script.as_ref()?;
        if s.exists() || s.is_absolute() {
            return Some(s.clone());
        }
        let beside = self.path.parent().map(|d| d.join(s));
        Some(beside.filter(|p| p.exists()).unwrap_or_else(|| s.clone()))
    }
}

/// Which runs a shard does: `--shard i/N` or, under Slurm, the array task.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This shard (0-based).
    pub index: usize,
    /// Shards in all.
    pub count: usize,
}

impl Shard {
    /// Everything.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parse `i/N` (0 ≤ i < N).
    pub fn parse(s: &str) -> Result<Shard, String> {
        let bad = || format!("--shard {s}: write i/N with 0 ≤ i < N, e.g. 0/4");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            i.trim().parse::<usize>().map_err(|_| bad())?,
            n.trim().parse::<usize>().map_err(|_| bad())?,
        );
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// The shard of a Slurm array task (`SLURM_ARRAY_TASK_ID` − `SLURM_ARRAY_TASK_MIN` of
    /// `SLURM_ARRAY_TASK_COUNT`), if this process is one.
    pub fn from_slurm(env: impl Fn(&str) -> Option<String>) -> Result<Option<Shard>, String> {
        let Some(id) = env("SLURM_ARRAY_TASK_ID") else {
            return Ok(None);
        };
        let num = |k: &str, v: Option<String>| -> Result<usize, String> {
            v.ok_or_else(|| format!("{k} is not set beside SLURM_ARRAY_TASK_ID"))?
                .trim()
                .parse()
                .map_err(|_| format!("{k}: not a whole number"))
        };
        let id = num("SLURM_ARRAY_TASK_ID", Some(id))?;
        let min = num("SLURM_ARRAY_TASK_MIN", env("SLURM_ARRAY_TASK_MIN"))?;
        let count = num("SLURM_ARRAY_TASK_COUNT", env("SLURM_ARRAY_TASK_COUNT"))?;
        if id < min || id - min >= count {
            return Err(format!(
                "SLURM_ARRAY_TASK_ID {id} is outside MIN {min} + COUNT {count} (submit a contiguous array, e.g. --array=0-{})",
                count.saturating_sub(1)
            ));
        }
        Ok(Some(Shard {
            index: id - min,
            count,
        }))
    }

    /// Run `i` is this shard's.
    pub fn owns(&self, i: usize) -> bool {
        i % self.count == self.index
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(text: &str) -> Result<Plan, String> {
        let mut p: Plan = toml::from_str(text).map_err(|e| e.to_string())?;
        p.check()?;
        p.path = PathBuf::from("plan.toml");
        Ok(p)
    }

    const BASE: &str = "[study]\nseed = 3\n[run]\nkind = \"simulate\"\nsetup = \"octomag-1x3d\"\n";

    #[test]
    fn runs_decode_to_one_level_per_axis_last_axis_fastest() {
        let p = plan(&format!(
            "{BASE}[[axis]]\nkey = \"rig.latency_ms\"\nvalues = [0, 10]\n[[axis]]\nkey = \"calibration.gain_error\"\nrange = {{ from = 0.0, to = 0.2, steps = 3 }}\n"
        ))
        .expect("plan");
        assert_eq!(p.n_runs(), 6);
        let pt = p.point(4);
        assert_eq!(pt[0], ("rig.latency_ms".into(), Level::Int(10)));
        assert_eq!(pt[1].1, Level::Num(0.1));
        assert_eq!(p.point(5)[1].1, Level::Num(0.2));
    }

    #[test]
    fn random_levels_depend_only_on_the_seed_the_key_and_the_level() {
        let text = format!("{BASE}[[axis]]\nkey = \"rig.noise_deg\"\nuniform = [0.0, 0.1]\ndraws = 4\n[[axis]]\nkey = \"seed\"\nnormal = [100.0, 1.0]\ndraws = 2\n");
        let (a, b) = (plan(&text).expect("a"), plan(&text).expect("b"));
        assert_eq!(a.levels(0), b.levels(0));
        let v: Vec<f64> = a.levels(0).iter().map(Level::num).collect();
        assert!(v.iter().all(|x| (0.0..0.1).contains(x)));
        assert!(v.windows(2).all(|w| w[0] != w[1]));
        let other = plan(&text.replace("seed = 3", "seed = 4")).expect("c");
        assert_ne!(a.levels(0), other.levels(0));
    }

    #[test]
    fn bad_plans_name_the_axis_and_the_fix() {
        let e = plan(&format!(
            "{BASE}[[axis]]\nkey = \"rig.latncy_ms\"\nvalues = [1]\n"
        ))
        .unwrap_err();
        assert!(
            e.contains("#1") && e.contains("unknown key") && e.contains("rig.latency_ms"),
            "{e}"
        );
        let e = plan(&format!("{BASE}[[axis]]\nkey = \"seed\"\nvalues = [1]\nrange = {{ from = 0.0, to = 1.0, steps = 2 }}\n")).unwrap_err();
        assert!(e.contains("exactly one of"), "{e}");
        let e = plan(&format!(
            "{BASE}[[axis]]\nkey = \"param.x\"\nvalues = [1]\n"
        ))
        .unwrap_err();
        assert!(e.contains("kind = \"script\""), "{e}");
        let e = plan(&format!(
            "{BASE}[[axis]]\nkey = \"seed\"\nuniform = [0.0, 1.0]\n"
        ))
        .unwrap_err();
        assert!(e.contains("draws"), "{e}");
        let e = plan("[run]\nkind = \"simulate\"\n").unwrap_err();
        assert!(e.contains("setup"), "{e}");
    }

    #[test]
    fn shards_split_the_runs_and_slurm_arrays_map_to_shards() {
        let s = Shard::parse("1/3").expect("shard");
        let mine: Vec<usize> = (0..9).filter(|i| s.owns(*i)).collect();
        assert_eq!(mine, vec![1, 4, 7]);
        assert!(Shard::parse("3/3").is_err() && Shard::parse("x").is_err());
        let env = |k: &str| match k {
            "SLURM_ARRAY_TASK_ID" => Some("6".to_string()),
            "SLURM_ARRAY_TASK_MIN" => Some("5".to_string()),
            "SLURM_ARRAY_TASK_COUNT" => Some("4".to_string()),
            _ => None,
        };
        assert_eq!(
            Shard::from_slurm(env).expect("ok"),
            Some(Shard { index: 1, count: 4 })
        );
        assert_eq!(Shard::from_slurm(|_| None).expect("ok"), None);
    }
}
