//! The Rhai engine of emns: explicit limits, strict variables, a module resolver confined to
//! the stdlib (imported as `emns/<name>`: found down `config::paths`'s list — flag,
//! environment, checkout, bundled — module by module) and the script's own folder, `print`/`debug` into
//! the run log with file:line, abort through `on_progress`, and error rendering with a
//! source excerpt and the call chain (innermost location first).

use super::api::{self, Shared};
use rhai::{
    Dynamic, Engine, EvalAltResult, Module, ModuleResolver, Position, Scope, Shared as RhaiShared,
};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Script limits (set explicitly; rhai's debug default call depth is only 8).
pub const MAX_OPERATIONS: u64 = 50_000_000;
/// Call depth.
pub const MAX_CALL_LEVELS: usize = 64;
/// String length.
pub const MAX_STRING: usize = 1 << 20;
/// Array and map sizes.
pub const MAX_COLLECTION: usize = 100_000;
/// Modules per script.
pub const MAX_MODULES: usize = 32;

/// The file of stdlib module `name` (`release` → `…/stdlib/release.rhai`), the first down the
/// stdlib search list (a checkout's `stdlib/` before the bundled one).
pub fn stdlib_file(name: &str) -> Option<PathBuf> {
    crate::config::paths::find(crate::config::paths::Kind::Stdlib, &format!("{name}.rhai"))
}

/// Modules compiled from `.rhai` files in a list of folders (first hit wins), read through
/// [`crate::bundled`] so bundled and on-disk modules load alike; each module is compiled
/// once per engine. The module's source name is the import path as written (as rhai's
/// own file resolver does), so messages read `stdlib/release.rhai:12`.
struct FolderResolver {
    dirs: Vec<PathBuf>,
    cache: Mutex<HashMap<String, RhaiShared<Module>>>,
}

impl FolderResolver {
    fn new(dirs: Vec<PathBuf>) -> FolderResolver {
        FolderResolver {
            dirs,
            cache: Mutex::new(HashMap::new()),
        }
    }

    fn resolve(
        &self,
        engine: &Engine,
        path: &str,
        pos: Position,
    ) -> Result<RhaiShared<Module>, Box<EvalAltResult>> {
        if let Some(m) = self.cache.lock().ok().and_then(|c| c.get(path).cloned()) {
            return Ok(m);
        }
        let file = format!("{path}.rhai");
        let src = self
            .dirs
            .iter()
            .find_map(|d| crate::bundled::read_to_string(&d.join(&file)).ok())
            .ok_or_else(|| EvalAltResult::ErrorModuleNotFound(path.to_string(), pos))?;
        let in_module = |e: Box<EvalAltResult>| {
            Box::new(EvalAltResult::ErrorInModule(path.to_string(), e, pos))
        };
        let mut ast = engine
            .compile(&src)
            .map_err(|e| in_module(Box::new(e.into())))?;
        ast.set_source(path);
        let module: RhaiShared<Module> = Module::eval_ast_as_new(Scope::new(), &ast, engine)
            .map_err(in_module)?
            .into();
        if let Ok(mut c) = self.cache.lock() {
            c.insert(path.to_string(), module.clone());
        }
        Ok(module)
    }
}

struct SandboxResolver {
    stdlib: FolderResolver,
    local: FolderResolver,
}

impl ModuleResolver for SandboxResolver {
    fn resolve(
        &self,
        engine: &Engine,
        _source: Option<&str>,
        path: &str,
        pos: Position,
    ) -> Result<RhaiShared<Module>, Box<EvalAltResult>> {
        if path.starts_with('/')
            || path.starts_with('\\')
            || path.contains("..")
            || path.contains(':')
        {
            return Err(EvalAltResult::ErrorRuntime(format!("import `{path}` refused: imports of absolute paths or `..` are refused — import \"emns/<name>\" from stdlib/ or a module beside the script").into(), pos).into());
        }
        match path.strip_prefix("emns/") {
            Some(rest) => self.stdlib.resolve(engine, rest, pos),
            None => self.local.resolve(engine, path, pos),
        }
    }
}

/// Build the engine for a session; `script_dir` is the folder local imports come from.
pub fn build(session: &Shared, script_dir: &Path) -> Engine {
    let mut e = Engine::new();
    e.set_max_operations(MAX_OPERATIONS);
    e.set_max_call_levels(MAX_CALL_LEVELS);
    e.set_max_string_size(MAX_STRING);
    e.set_max_array_size(MAX_COLLECTION);
    e.set_max_map_size(MAX_COLLECTION);
    e.set_max_modules(MAX_MODULES);
    e.set_max_expr_depths(128, 64);
    e.set_strict_variables(true);
    e.set_module_resolver(SandboxResolver {
        stdlib: FolderResolver::new(crate::config::paths::dirs(
            crate::config::paths::Kind::Stdlib,
        )),
        local: FolderResolver::new(vec![script_dir.to_path_buf()]),
    });
    // `print(x)` is resolved as a function call whose result goes to `on_print`; the host
    // `print` natives below take precedence over the standard package (they are in the
    // global namespace), log with file:line, and leave nothing for `on_print`.
    e.on_print(|_| {});
    api::util::register_print(&mut e, session);
    let s = session.clone();
    e.on_debug(move |msg, src, pos| {
        let at = match pos.line() {
            Some(l) => format!("{}:{l}", src.unwrap_or("script")),
            None => src.unwrap_or("script").to_string(),
        };
        let _ = s.log("debug", &at, msg);
    });
    let abort = session.clone();
    e.on_progress(move |_ops| {
        if abort.aborted() {
            Some(Dynamic::from("aborted (Ctrl-C)"))
        } else if abort.cancelled() {
            Some(Dynamic::from(super::session::CANCELLED))
        } else {
            None
        }
    });
    api::register(&mut e, session);
    e
}

/// A source file known to the renderer.
pub struct Sources {
    /// The main script (display name, text).
    pub main: (String, String),
    /// The script's folder (local modules).
    pub dir: PathBuf,
    /// Function names the script can call (host API and its own), for "did you mean".
    pub functions: std::collections::BTreeSet<String>,
}

impl Sources {
    fn text_of(&self, name: &str) -> Option<String> {
        if name == self.main.0 || name.is_empty() || name == "script" {
            return Some(self.main.1.clone());
        }
        let stdlib = stdlib_file(name.strip_prefix("emns/").unwrap_or(name));
        let cands = [
            Some(PathBuf::from(name)),
            stdlib,
            Some(self.dir.join(format!("{name}.rhai"))),
        ];
        cands
            .iter()
            .flatten()
            .find_map(|p| crate::bundled::read_to_string(p).ok())
    }
}

/// A module name as a file path for messages (`util` → `stdlib/util.rhai`).
fn display(name: &str) -> String {
    let n = name.strip_prefix("emns/").unwrap_or(name);
    if !n.ends_with(".rhai") && stdlib_file(n).is_some() {
        return format!("stdlib/{n}.rhai");
    }
    name.to_string()
}

fn excerpt(src: &str, name: &str, pos: Position) -> String {
    match (pos.line(), pos.position()) {
        (Some(l), col) => {
            let text = src.lines().nth(l - 1).unwrap_or("");
            let c = col.unwrap_or(1).max(1);
            format!(
                "  --> {name}:{l}:{c}\n   |\n{l:>3}| {text}\n   | {}^",
                " ".repeat(c - 1)
            )
        }
        _ => format!("  --> {name}"),
    }
}

/// Render a runtime error: message at the innermost location with an excerpt, then the
/// call chain outwards.
pub fn render_eval(err: &EvalAltResult, sources: &Sources) -> String {
    let mut chain = Vec::new();
    let mut cur = err;
    let mut src_name = sources.main.0.clone();
    loop {
        match cur {
            EvalAltResult::ErrorInFunctionCall(f, src, inner, pos) => {
                chain.push(format!(
                    "in call to `{f}` at {}:{}",
                    display(&src_name),
                    pos.line().unwrap_or(0)
                ));
                if !src.is_empty() {
                    src_name = src.clone();
                }
                cur = inner;
            }
            EvalAltResult::ErrorInModule(m, inner, pos) => {
                chain.push(format!(
                    "in module `{m}` imported at {}:{}",
                    display(&src_name),
                    pos.line().unwrap_or(0)
                ));
                src_name = m.clone();
                cur = inner;
            }
            _ => break,
        }
    }
    let msg = match cur {
        EvalAltResult::ErrorRuntime(d, _) => d.to_string(),
        EvalAltResult::ErrorTooManyOperations(_) => format!("the script exceeded {MAX_OPERATIONS} operations (an endless loop?) — it was stopped; break out of long loops or wait() inside them"),
        EvalAltResult::ErrorTerminated(d, _) => format!("terminated: {d}"),
        EvalAltResult::ErrorFunctionNotFound(sig, _) => {
            // `relase (Agent)` → `relase`; a known name means the argument types are wrong
            let name = sig.split([' ', '(']).next().unwrap_or(sig).trim();
            if sources.functions.contains(name) {
                format!("wrong argument types for `{name}`: {sig} — check the arguments (see docs/script-api.md, or `emns doc`)")
            } else {
                let hint = super::check::did_you_mean(name, sources.functions.iter())
                    .map(|k| format!(" — did you mean `{k}`?"))
                    .unwrap_or_else(|| " — check the name (see docs/script-api.md, or `emns doc`)".into());
                format!("unknown function `{name}` ({sig}){hint}")
            }
        }
        EvalAltResult::ErrorVariableNotFound(v, _) => format!("undefined variable `{v}` — declare it with `let {v} = …;` before use"),
        other => {
            let s = other.to_string();
            s.lines().next().unwrap_or(&s).to_string()
        }
    };
    let pos = cur.position();
    let text = sources.text_of(&src_name).unwrap_or_default();
    let mut out = format!("{msg}\n{}", excerpt(&text, &display(&src_name), pos));
    for c in chain.iter().rev() {
        out.push_str(&format!("\n   = {c}"));
    }
    out
}

/// Render a parse error with an excerpt.
pub fn render_parse(err: &rhai::ParseError, sources: &Sources) -> String {
    let msg = err.err_type().to_string();
    let hint = match err.err_type() {
        rhai::ParseErrorType::VariableUndefined(v) => {
            format!(" — declare it with `let {v} = …;` (strict variables are on)")
        }
        _ => String::new(),
    };
    format!(
        "{msg}{hint}\n{}",
        excerpt(&sources.main.1, &sources.main.0, err.position())
    )
}
