//! The Rhai host API (ARCHITECTURE §5), one file per script namespace. Natives take every number
//! as integer or float; errors name what was wrong and the fix; the runtime is reached
//! only through the script's [`Handle`]: typed requests ([`crate::script::request`]) served
//! directly in lockstep and over the bounded command channel in real time; names, the setup
//! and the run log are the handle's own (the script side, no round trip).

pub mod agent;
pub mod ilc;
pub mod rig;
pub mod sim;
pub mod store;
pub mod traj;
pub mod util;

pub use super::handle::Handle as Shared;
use rhai::{Dynamic, Engine, EvalAltResult, FuncRegistration, NativeCallContext, Position};

/// A documented host function: its `name`, its parameters as `name: type` with the unit in
/// the name (`alpha_rad: float`; the receiver of a method first, the return type last, `()`
/// for none), and its reference text — a summary, `Units:`, `Errors:` (the messages a user
/// sees) and one ```` ```rhai ```` example. The text goes into the engine's metadata, where
/// `emns doc` (the reference, the editor definitions) and `emns repl`'s `:help` read it: the
/// reference is the registration, it cannot drift from it.
pub fn doc(name: &str, params: &[&str], text: &str) -> FuncRegistration {
    FuncRegistration::new(name)
        .with_params_info(params)
        .with_comments([doc_comment(text)])
}

/// [`doc`] for a property getter (`agent.integrator`).
pub fn doc_get(name: &str, params: &[&str], text: &str) -> FuncRegistration {
    FuncRegistration::new_getter(name)
        .with_params_info(params)
        .with_comments([doc_comment(text)])
}

/// `text` as one block of `///` doc-comment lines (what rhai's metadata expects).
fn doc_comment(text: &str) -> String {
    let text = text.trim_start_matches('\n').trim_end();
    // the texts are indented with the code: drop the common indentation
    let indent = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.len() - l.trim_start().len())
        .min()
        .unwrap_or(0);
    let lines: Vec<String> = text
        .lines()
        .map(|l| {
            let l = l.get(indent..).unwrap_or("").trim_end();
            if l.is_empty() {
                "///".to_string()
            } else {
                format!("/// {l}")
            }
        })
        .collect();
    lines.join("\n")
}

/// A number from an integer or a float.
pub fn num(d: &Dynamic, what: &str) -> Result<f64, Box<EvalAltResult>> {
    if let Ok(f) = d.as_float() {
        // every number the host API takes is finite: a NaN or ±inf is an error here, at the
        // call, not later in the allocation
        if !f.is_finite() {
            return Err(format!("{what} = {f} is not a finite number").into());
        }
        return Ok(f);
    }
    if let Ok(i) = d.as_int() {
        return Ok(i as f64);
    }
    Err(format!(
        "{what} must be a number, found {} — write e.g. 1.0 or deg(3.0)",
        d.type_name()
    )
    .into())
}

/// Send one command to the runtime (ARCHITECTURE §3: the only way into a running loop);
/// `what` prefixes a refusal (`integrator.set_value: …`).
pub fn command(
    s: &Shared,
    what: &'static str,
    cmd: crate::runtime::command::Command,
) -> Result<(), Box<EvalAltResult>> {
    s.call(crate::script::request::Request::Apply(cmd))?
        .done()
        .map(|_| ())
        .map_err(|e| format!("{what}: {e}").into())
}

/// `file:line` of the calling script position.
pub fn at(ctx: &NativeCallContext) -> String {
    let pos: Position = ctx.call_position();
    let src = ctx.call_source().unwrap_or("script");
    match pos.line() {
        Some(l) => format!("{src}:{l}"),
        None => src.to_string(),
    }
}

/// Register every namespace.
pub fn register(engine: &mut Engine, session: &Shared) {
    util::register(engine, session);
    traj::register(engine);
    rig::register(engine, session);
    agent::register(engine);
    sim::register(engine);
    store::register(engine, session);
    ilc::register(engine, session);
}
