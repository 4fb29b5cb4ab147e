//! The script API reference, generated from the engine itself: every host function's
//! signature and text come from its registration ([`super::api::doc`]: rhai's metadata), every
//! stdlib function's from its `///` comments (rhai keeps them in the compiled module), so the
//! reference, the editor definitions and `:help` cannot drift from what a script can call.
//!
//! Invariants: the output is a pure function of the registrations and the stdlib sources
//! (sorted, no time or machine path in it), so a committed `docs/script-api.md` regenerates
//! byte-identically (a test); every host function has a text (a test: a registration without
//! one fails it); every example is a complete script for the simulated rig
//! ([`EXAMPLE_SETUP`] unless it names its own `// setup:`), run by a test.

use rhai::Engine;
use serde_json::Value;
use std::collections::BTreeMap;

/// The setup the examples run on unless they name their own.
pub const EXAMPLE_SETUP: &str = "octomag-2x3d";

/// One documented function of the host API or of a stdlib module.
#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    /// The reference's section: rig, agent, integrator, sim, schedules, expectations,
    /// stores, run, or `emns/<module>`.
    pub group: String,
    /// The name a script calls (`setpoint`, `release::sequential`).
    pub name: String,
    /// The receiver's type for a method or property (`Agent`), if any.
    pub this_type: Option<String>,
    /// Whether it is a property (`agent.integrator`).
    pub getter: bool,
    /// Parameters after the receiver: `name: type` (type `?`: any).
    pub params: Vec<String>,
    /// Return type (`()`: none).
    pub returns: String,
    /// The text: summary, units, errors, example (Markdown).
    pub text: String,
}

impl Entry {
    /// How a script writes it: `agent.setpoint(alpha_rad: float, beta_rad: float)`,
    /// `agent.integrator`, `release::single(agent, opts)`.
    pub fn signature(&self) -> String {
        let recv = self
            .this_type
            .as_deref()
            .map(|t| format!("{}.", t.to_lowercase()))
            .unwrap_or_default();
        if self.getter {
            return format!("{recv}{}", self.name);
        }
        format!("{recv}{}({})", self.name, self.params.join(", "))
    }

    /// The entry's ```` ```rhai ```` examples.
    pub fn examples(&self) -> Vec<String> {
        examples_in(&self.text)
    }
}

/// The ```` ```rhai ```` blocks of a Markdown text.
pub fn examples_in(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur: Option<String> = None;
    for l in text.lines() {
        match (&mut cur, l.trim()) {
            (None, "```rhai") => cur = Some(String::new()),
            (Some(c), "```") => {
                out.push(std::mem::take(c));
                cur = None;
            }
            (Some(c), _) => {
                c.push_str(l);
                c.push('\n');
            }
            _ => {}
        }
    }
    out
}

/// A doc comment block (`/// …` lines or `/** … */`) as plain Markdown.
fn uncomment(block: &str) -> String {
    let b = block.trim();
    if let Some(inner) = b.strip_prefix("/**").and_then(|s| s.strip_suffix("*/")) {
        return inner.trim_matches('\n').to_string();
    }
    b.lines()
        .map(|l| {
            let l = l.trim_start();
            let l = l.strip_prefix("///").unwrap_or(l);
            l.strip_prefix(' ').unwrap_or(l)
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The reference section of a host function.
fn host_group(name: &str, this_type: Option<&str>) -> &'static str {
    match this_type {
        Some("Rig") => "rig",
        Some("Agent") => "agent",
        Some("Integrator") => "integrator",
        Some("Sim") => "sim",
        Some("Trajectory") => "schedules",
        Some("Learner") => "learning",
        _ if name.starts_with("traj_") => "schedules",
        _ if name.starts_with("ilc_") => "learning",
        _ if name.starts_with("store_") => "stores",
        _ if name == "rig" => "rig",
        _ if name.starts_with("expect") || name == "skip" || name.starts_with("reference_") => {
            "expectations"
        }
        _ => "run",
    }
}

/// The host API's entries, from the engine's metadata (global namespace only: rhai's own
/// packages are documented by rhai). `print`'s overloads are one entry.
pub fn host_entries(engine: &Engine) -> Result<Vec<Entry>, String> {
    let json = engine
        .gen_fn_metadata_to_json(false)
        .map_err(|e| format!("the engine's metadata: {e}"))?;
    let v: Value =
        serde_json::from_str(&json).map_err(|e| format!("the engine's metadata: {e}"))?;
    let fns = v["functions"].as_array().cloned().unwrap_or_default();
    let mut out: Vec<Entry> = Vec::new();
    for f in fns {
        if f["namespace"].as_str() != Some("global") {
            continue;
        }
        let raw = f["name"].as_str().unwrap_or("").to_string();
        let (name, getter) = match raw.strip_prefix("get$") {
            Some(n) => (n.to_string(), true),
            None => (raw.clone(), false),
        };
        let params: Vec<String> = f["params"]
            .as_array()
            .map(|ps| {
                ps.iter()
                    .map(|p| {
                        let n = p["name"].as_str().unwrap_or("_");
                        let t = p["type"].as_str().unwrap_or("?");
                        format!("{n}: {t}")
                    })
                    .collect()
            })
            .unwrap_or_default();
        let this_type = f["thisType"].as_str().map(str::to_string).or_else(|| {
            // a method's receiver is its first parameter (`agent: Agent`)
            params.first().and_then(|p| {
                let t = p.split(": ").nth(1)?;
                ["Rig", "Agent", "Integrator", "Sim", "Trajectory"]
                    .contains(&t)
                    .then(|| t.to_string())
            })
        });
        let params = if this_type.is_some() {
            params[1..].to_vec()
        } else {
            params
        };
        let text = f["docComments"]
            .as_array()
            .map(|c| {
                c.iter()
                    .filter_map(|x| x.as_str())
                    .map(uncomment)
                    .collect::<Vec<_>>()
                    .join("\n\n")
            })
            .unwrap_or_default();
        let returns = f["returnType"].as_str().unwrap_or("()").to_string();
        let e = Entry {
            group: host_group(&name, this_type.as_deref()).to_string(),
            name,
            this_type,
            getter,
            params,
            returns,
            text,
        };
        if e.name == "print" {
            if let Some(p) = out.iter_mut().find(|x| x.name == "print") {
                if !p.params.is_empty() && p.params != e.params {
                    p.params = vec!["value: any printable".into()];
                }
                continue;
            }
        }
        out.push(e);
    }
    out.sort_by(|a, b| {
        (
            group_rank(&a.group),
            &a.group,
            &a.this_type,
            &a.name,
            a.params.len(),
        )
            .cmp(&(
                group_rank(&b.group),
                &b.group,
                &b.this_type,
                &b.name,
                b.params.len(),
            ))
    });
    Ok(out)
}

fn group_rank(g: &str) -> usize {
    [
        "rig",
        "agent",
        "integrator",
        "sim",
        "schedules",
        "learning",
        "run",
        "expectations",
        "stores",
    ]
    .iter()
    .position(|x| *x == g)
    .unwrap_or(100)
}

/// One stdlib module: its `//!` header and its public functions.
#[derive(Clone, Debug)]
pub struct StdlibModule {
    /// `release` (imported as `emns/release`).
    pub name: String,
    /// The module's `//!` header as Markdown.
    pub header: String,
    /// Its public functions (`private fn` are left out).
    pub functions: Vec<Entry>,
    /// The keys its functions read from their option maps (`util::get(opts, "settle_s", …)`),
    /// for completion.
    pub option_keys: Vec<String>,
}

/// The keys a stdlib source reads from option maps: `util::get(opts, "KEY"`.
fn option_keys(src: &str) -> Vec<String> {
    let mut keys: Vec<String> = src
        .split("util::get(opts, \"")
        .skip(1)
        .filter_map(|rest| rest.split_once('"').map(|(k, _)| k.to_string()))
        .collect();
    keys.sort();
    keys.dedup();
    keys
}

/// The stdlib's modules, each as the engine compiles it (the first file down the stdlib
/// search list, as `import` finds it).
pub fn stdlib_modules(engine: &Engine) -> Result<Vec<StdlibModule>, String> {
    let mut names: Vec<String> = crate::config::paths::dirs(crate::config::paths::Kind::Stdlib)
        .iter()
        .flat_map(|d| crate::bundled::read_dir_names(d))
        .filter_map(|n| n.strip_suffix(".rhai").map(str::to_string))
        .collect();
    names.sort();
    names.dedup();
    let mut out = Vec::new();
    for name in names {
        let Some(file) = super::engine::stdlib_file(&name) else {
            continue;
        };
        let src = crate::bundled::read_to_string(&file)
            .map_err(|e| format!("stdlib/{name}.rhai: {e}"))?;
        let ast = engine
            .compile(&src)
            .map_err(|e| format!("stdlib/{name}.rhai: {e}"))?;
        let header = src
            .lines()
            .take_while(|l| l.starts_with("//!"))
            .map(|l| {
                let l = l.strip_prefix("//!").unwrap_or(l);
                l.strip_prefix(' ').unwrap_or(l)
            })
            .collect::<Vec<_>>()
            .join("\n");
        let mut functions: Vec<Entry> = ast
            .iter_functions()
            .filter(|f| f.access != rhai::FnAccess::Private)
            .map(|f| Entry {
                group: format!("emns/{name}"),
                name: format!("{name}::{}", f.name),
                this_type: None,
                getter: false,
                params: f.params.iter().map(|p| p.to_string()).collect(),
                returns: "?".into(),
                text: f
                    .comments
                    .iter()
                    .map(|c| uncomment(c))
                    .collect::<Vec<_>>()
                    .join("\n\n"),
            })
            .collect();
        functions.sort_by(|a, b| {
            a.name
                .cmp(&b.name)
                .then(a.params.len().cmp(&b.params.len()))
        });
        out.push(StdlibModule {
            option_keys: option_keys(&src),
            name,
            header,
            functions,
        });
    }
    Ok(out)
}

const GROUP_TITLES: [(&str, &str); 9] = [
    ("rig", "The rig: `rig()` and its methods"),
    ("agent", "Agents: `rig.agent(name)`"),
    ("integrator", "Integrators: `agent.integrator`"),
    ("sim", "The simulated rig: `rig.sim()`"),
    ("schedules", "Schedules: trajectories for `agent.track`"),
    (
        "learning",
        "Learning control: learners and learned feed-forwards (`emns/ilc`)",
    ),
    ("run", "The run: time, parameters, the log, units"),
    ("expectations", "Expectations and scripted tests"),
    ("stores", "Stores: warm starts and gravity offsets"),
];

/// `docs/script-api.md`: the whole reference.
pub fn markdown(host: &[Entry], stdlib: &[StdlibModule]) -> String {
    let mut s = String::from(
        "# The emns script API\n\n\
         Generated by `emns doc` from the engine's own registrations and the stdlib's `///`\n\
         comments — do not edit; a test fails when this file and the engine differ. Angles are\n\
         in rad (`deg(…)` converts), times in s, currents in A, torques in N·m, fields in T\n\
         (DESIGN §2). Every number the API takes may be an integer or a float and must be\n\
         finite. Every example below is a complete script, run by the tests on the simulated\n",
    );
    s.push_str(&format!(
        "rig with the setup `{EXAMPLE_SETUP}` (agents `left`, `right`) unless it names its own.\n\n## Contents\n\n"
    ));
    for (g, title) in GROUP_TITLES {
        if host.iter().any(|e| e.group == g) {
            s.push_str(&format!("- [{title}](#{g})\n"));
        }
    }
    for m in stdlib {
        s.push_str(&format!(
            "- [`import \"emns/{}\"`](#emns{})\n",
            m.name, m.name
        ));
    }
    for (g, title) in GROUP_TITLES {
        let es: Vec<&Entry> = host.iter().filter(|e| e.group == g).collect();
        if es.is_empty() {
            continue;
        }
        s.push_str(&format!("\n<a id=\"{g}\"></a>\n## {title}\n"));
        for e in es {
            entry_md(&mut s, e);
        }
    }
    for m in stdlib {
        s.push_str(&format!(
            "\n<a id=\"emns{}\"></a>\n## `import \"emns/{}\" as {};`\n\n{}\n",
            m.name, m.name, m.name, m.header
        ));
        for e in &m.functions {
            entry_md(&mut s, e);
        }
    }
    s
}

fn entry_md(s: &mut String, e: &Entry) {
    let ret = if e.returns == "()" || e.returns.is_empty() || e.returns == "?" {
        String::new()
    } else {
        format!(" → {}", e.returns)
    };
    s.push_str(&format!("\n### `{}`{ret}\n\n", e.signature()));
    if e.text.trim().is_empty() {
        s.push_str("(undocumented)\n");
    } else {
        s.push_str(e.text.trim_end());
        s.push('\n');
    }
}

/// Rhai definition files (`.d.rhai`, what the Rhai language server and editor plugins read):
/// `__static__.d.rhai` for the host API (rhai's own writer: the same comments) and one
/// `emns/<module>.d.rhai` per stdlib module. Returns (relative path, text).
pub fn definitions(engine: &Engine, stdlib: &[StdlibModule]) -> Vec<(String, String)> {
    let mut files: Vec<(String, String)> = engine
        .definitions()
        .iter_files()
        .filter(|(n, _)| n == "__static__.d.rhai")
        .collect();
    for m in stdlib {
        // the language server's grammar: `module` then an identifier, `static` or a string
        // (a path, as `import` writes it)
        let mut t = format!("module \"emns/{}\";\n", m.name);
        if !m.header.is_empty() {
            t.push('\n');
            for l in m.header.lines() {
                t.push_str(format!("//! {l}").trim_end());
                t.push('\n');
            }
        }
        for f in &m.functions {
            t.push('\n');
            for l in f.text.lines() {
                t.push_str(format!("/// {l}").trim_end());
                t.push('\n');
            }
            let short = f.name.rsplit("::").next().unwrap_or(&f.name);
            let ps: Vec<String> = f.params.iter().map(|p| format!("{p}: ?")).collect();
            t.push_str(&format!("fn {short}({}) -> ?;\n", ps.join(", ")));
        }
        files.push((format!("emns/{}.d.rhai", m.name), t));
    }
    files
}

/// Every entry by the names `:help` and a lookup take: `setpoint`, `agent.setpoint`,
/// `release::single`, `emns/release` (the module).
pub fn index(host: &[Entry], stdlib: &[StdlibModule]) -> BTreeMap<String, String> {
    fn put(m: &mut BTreeMap<String, String>, k: String, e: &Entry) {
        let mut t = format!("{}\n\n{}", e.signature(), e.text.trim_end());
        if let Some(prev) = m.get(&k) {
            t = format!("{prev}\n\n{t}");
        }
        m.insert(k, t);
    }
    let mut m: BTreeMap<String, String> = BTreeMap::new();
    for e in host {
        put(&mut m, e.name.clone(), e);
        if e.this_type.is_some() {
            put(
                &mut m,
                e.signature().split('(').next().unwrap_or("").to_string(),
                e,
            );
        }
    }
    for md in stdlib {
        for e in &md.functions {
            put(&mut m, e.name.clone(), e);
        }
        m.insert(format!("emns/{}", md.name), md.header.clone());
    }
    m
}

/// The reference as generated: the host entries and the stdlib modules, read from an engine
/// built exactly as a script's (on a simulated session of [`EXAMPLE_SETUP`], shut down after).
pub struct Generated {
    /// Host API entries.
    pub host: Vec<Entry>,
    /// Stdlib modules.
    pub stdlib: Vec<StdlibModule>,
    /// Rhai definition files: (relative path, text).
    pub definitions: Vec<(String, String)>,
}

impl Generated {
    /// Build the engine and read it.
    pub fn new() -> Result<Generated, String> {
        let opts = super::runner::RunOptions::default();
        let src = format!("// setup: {EXAMPLE_SETUP}\n");
        let session =
            super::runner::new_session(&src, std::path::Path::new("reference.rhai"), &opts)?;
        let engine = super::engine::build(&session, std::path::Path::new("."));
        let r = (|| {
            let host = host_entries(&engine)?;
            let stdlib = stdlib_modules(&engine)?;
            let definitions = definitions(&engine, &stdlib);
            Ok(Generated {
                host,
                stdlib,
                definitions,
            })
        })();
        super::runner::shutdown(&session, crate::runtime::safety::StopReason::Completed);
        r
    }

    /// `docs/script-api.md`.
    pub fn markdown(&self) -> String {
        markdown(&self.host, &self.stdlib)
    }

    /// `:help` and lookups by name.
    pub fn index(&self) -> BTreeMap<String, String> {
        index(&self.host, &self.stdlib)
    }
}
