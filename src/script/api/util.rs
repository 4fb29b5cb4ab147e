//! Free functions: `wait`, `wait_until`, `mark`, `param`, `expect`, `expect_lt`, `report`,
//! `deg`, `rad`, `ms`, `log`.
//!
//! ```rhai
//! let amp = param("amplitude_deg", 3.0);   // --set amplitude_deg=5 overrides it
//! wait(2.0);                               // 2 s of simulated ticks
//! mark("phase II");
//! expect(rig().time() > 1.9, "time advanced");
//! expect_lt(rig().agent("a").stats(1.0).phi_max, deg(2.0), "pendulum upright");
//! log("info", `amplitude ${amp}°`);
//! report(#{ phi_max_deg: a.stats(2.0).phi_max * 57.3, upright: true });  // emns sweep's table
//! ```

use super::{at, doc, num, Shared};
use rhai::{Dynamic, Engine, EvalAltResult, FnPtr, NativeCallContext};

/// The prefix of the error `skip(reason)` raises; `emns test` reports such a test as
/// skipped (with the reason), never as passed.
pub const SKIP_PREFIX: &str = "SKIPPED: ";

/// The reference data folder, if present: `$EMNS_REFERENCE` when set, else the nearest
/// `reference/` (with `mpem/`) at or above the working directory — a checkout of emns.
pub fn reference_dir() -> Option<std::path::PathBuf> {
    if let Some(d) = std::env::var_os("EMNS_REFERENCE") {
        let d = std::path::PathBuf::from(d);
        return d.join("mpem").is_dir().then_some(d);
    }
    let cwd = std::env::current_dir().ok()?;
    cwd.ancestors()
        .map(|a| a.join("reference"))
        .find(|d| d.join("mpem").is_dir())
}

pub fn register(engine: &mut Engine, session: &Shared) {
    // skip("why"): end this test as skipped (emns test counts it apart)
    doc(
        "skip",
        &["reason: String", "()"],
        r#"
            End this scripted test as skipped, with the reason (`emns test` counts it apart, never as
            passed).

            ```rhai
            if !reference_available() { skip("needs the reference data"); }
            ```
        "#,
    )
    .register_into_engine(engine, |reason: &str| -> Result<(), Box<EvalAltResult>> {
        Err(format!("{SKIP_PREFIX}{reason}").into())
    });
    doc(
        "reference_available",
        &["bool"],
        r#"
            Whether the reference data (`reference/mpem/`, or `$EMNS_REFERENCE`) is at hand — scripted
            tests against golden data skip without it.

            ```rhai
            print(reference_available());
            ```
        "#,
    )
    .register_into_engine(engine, || reference_dir().is_some());
    // the model hash of a reference calibration (reference/mpem/NAME); skips the
    // test when the reference data is absent
    doc(
        "reference_calibration_hash",
        &["file: String", "String"],
        r#"
            The model hash of the reference calibration `reference/mpem/FILE`; skips the test when the
            reference data is absent.

            Errors: `reference_calibration_hash("../x"): give a file name in mpem/`; the calibration
            loader's own error, naming the file, line and key.

            ```rhai
            if reference_available() {
                print(reference_calibration_hash("OctoMag_Calibration.yaml"));
            }
            ```
        "#,
    )
    .register_into_engine(engine, |name: &str| -> Result<String, Box<EvalAltResult>> {
            let Some(d) = reference_dir() else {
                return Err(format!(
                    "{SKIP_PREFIX}reference data reference/ is not here (run from a checkout of emns, or set EMNS_REFERENCE)"
                )
                .into());
            };
            if name.contains('/') || name.contains("..") {
                return Err(format!("reference_calibration_hash({name:?}): give a file name in mpem/").into());
            }
            let m = crate::magnetics::yaml::load_mpem_yaml(&d.join("mpem").join(name))
                .map_err(|e| -> Box<EvalAltResult> { e.to_string().into() })?;
            Ok(crate::magnetics::field_model::model_hash(&m))
        },
    );
    let s = session.clone();
    doc(
        "wait",
        &["seconds: float", "()"],
        r#"
            Let `seconds` of the run pass: in lockstep the simulated ticks are run now (deterministic),
            in real time and on hardware the script sleeps while the runtime ticks.

            Units: s.

            Errors: `wait(-1): the duration must be a non-negative number of seconds`; `wait(1e9): the
            run would pass its maximum duration of 600 s (at t = 0.000 s; raise it with --max-duration
            S)`.

            ```rhai
            let t0 = rig().time();
            wait(0.25);
            expect(rig().time() - t0 >= 0.245, "0.25 s later");
            ```
        "#,
    )
    .register_into_engine(engine, move |ctx: NativeCallContext, d: Dynamic| -> Result<(), Box<EvalAltResult>> {
            let secs = num(&d, "wait(seconds)")?;
            let here = super::at(&ctx);
            if !(secs.is_finite() && secs >= 0.0) {
                return Err(format!(
                    "wait({secs}): the duration must be a non-negative number of seconds"
                )
                .into());
            }
            let (now, _, max) = s.clock(Some(here))?;
            if now + secs > max {
                let shown = if secs < 1e6 {
                    format!("{secs}")
                } else {
                    format!("{secs:e}")
                };
                return Err(format!(
                    "wait({shown}): the run would pass its maximum duration of {max} s (at t = {now:.3} s; raise it with --max-duration S)"
                )
                .into());
            }
            crate::script::handle::wait_for(&s, secs).map_err(|e| e.into())
        },
    );
    let s = session.clone();
    doc(
        "wait_until",
        &["condition: FnPtr", "timeout_s: float", "bool"],
        r#"
            Wait until `condition()` is true (checked every tick) or `timeout_s` has passed; returns
            whether it came true.

            Units: s.

            Errors: `wait_until(…, -1): the timeout must be ≥ 0 and end within the run's maximum
            duration of 600 s (raise it with --max-duration S)`; `wait_until: the condition failed: …`.

            ```rhai
            let ok = wait_until(|| rig().time() >= 0.1, 1.0);
            expect(ok, "reached 0.1 s");
            ```
        "#,
    )
    .register_into_engine(engine, move |ctx: NativeCallContext,
              f: FnPtr,
              timeout: Dynamic|
              -> Result<bool, Box<EvalAltResult>> {
            let t = num(&timeout, "wait_until(condition, timeout_s)")?;
            let here = super::at(&ctx);
            let (t0, dt, max) = s.clock(Some(here))?;
            if t < 0.0 || t0 + t > max {
                return Err(format!(
                    "wait_until(…, {t}): the timeout must be ≥ 0 and end within the run's maximum duration of {max} s (raise it with --max-duration S)"
                )
                .into());
            }
            loop {
                let ok: bool =
                    f.call_within_context(&ctx, ())
                        .map_err(|e| -> Box<EvalAltResult> {
                            format!("wait_until: the condition failed: {e}").into()
                        })?;
                if ok {
                    return Ok(true);
                }
                if s.time_s()? - t0 >= t - 0.5 * dt {
                    return Ok(false);
                }
                crate::script::handle::wait_for(&s, dt)
                    .map_err(|e| -> Box<EvalAltResult> { e.into() })?;
            }
        },
    );
    let s = session.clone();
    doc(
        "mark",
        &["label: String", "()"],
        r#"
            Mark this moment in the run log and the recording (a phase boundary in `emns view` and the
            plots).

            ```rhai
            mark("phase II");
            ```
        "#,
    )
    .register_into_engine(engine, move |label: &str| -> Result<(), Box<EvalAltResult>> { Ok(s.mark(label.to_string())?) },
    );
    let s = session.clone();
    doc(
        "param",
        &["name: String", "default: ?", "?"],
        r#"
            A named parameter of the experiment: `default` unless the command line says
            `--set name=value`; the value takes the default's type (number, bool, string). Every
            parameter is logged and recorded.

            Errors: `` --set amp=x: `amp` is a number parameter (default 1.0) ``; `` --set async=yes: `async`
            is true or false ``.

            ```rhai
            let amp = deg(param("amplitude_deg", 1.0));
            let fast = param("fast", false);
            ```
        "#,
    )
    .register_into_engine(engine, move |name: &str, default: Dynamic| -> Result<Dynamic, Box<EvalAltResult>> {
            let def = default.to_string();
            let v = s.param(name, &def)?;
            if default.is_float() || default.is_int() {
                v.trim()
                    .parse::<f64>()
                    .map(Dynamic::from_float)
                    .map_err(|_| {
                        format!("--set {name}={v}: `{name}` is a number parameter (default {def})")
                            .into()
                    })
            } else if default.is_bool() {
                v.trim()
                    .parse::<bool>()
                    .map(Dynamic::from_bool)
                    .map_err(|_| format!("--set {name}={v}: `{name}` is true or false").into())
            } else {
                Ok(Dynamic::from(v))
            }
        },
    );
    let s = session.clone();
    doc(
        "expect",
        &["condition: bool", "message: String", "bool"],
        r#"
            An expectation of the experiment: pass or fail, logged with file:line and counted in the
            summary; a failed one makes the run exit with 1 (it does not stop the script). Returns the
            condition.

            ```rhai
            expect(rig().agents().len() == 2, "two agents");
            ```
        "#,
    )
    .register_into_engine(engine, move |ctx: NativeCallContext, cond: bool, msg: &str| -> Result<bool, Box<EvalAltResult>> {
            let (at, msg) = (at(&ctx), msg.to_string());
            s.expect(cond, at, msg)?;
            Ok(cond)
        },
    );
    let s = session.clone();
    // report(#{ name: value, … }): a run's own numbers for the study table (`emns sweep`)
    doc(
        "report",
        &["values: Map", "()"],
        r#"
            The run's own numbers for the study table (`emns sweep`, `emns report`): `#{ name: value }`
            with finite numbers, booleans or strings.

            Errors: `report(#{ "phi max": … }): name a value with letters, digits and _ (at most 64),
            e.g. phi_rms_deg`; `report(#{ x: NaN }): the value is not a finite number`.

            ```rhai
            report(#{ phi_max_deg: 0.12, upright: true });
            ```
        "#,
    )
    .register_into_engine(engine, move |ctx: NativeCallContext, m: rhai::Map| -> Result<(), Box<EvalAltResult>> {
            let here = at(&ctx);
            let mut values = Vec::with_capacity(m.len());
            for (k, v) in m {
                values.push((k.to_string(), report_value(&k, &v)?));
            }
            for (k, v) in values {
                s.report(&here, &k, v)?;
            }
            Ok(())
        },
    );
    let s = session.clone();
    doc(
        "expect_lt",
        &["value: float", "bound: float", "label: String", "bool"],
        r#"
            `expect(value < bound)` with both numbers in the message (`upright: 0.002313 < 0.034907`).

            ```rhai
            let l = rig().agent("left");
            l.release();
            wait(0.5);
            expect_lt(l.stats(0.5).phi_max, deg(2.0), "upright");
            ```
        "#,
    )
    .register_into_engine(engine, move |ctx: NativeCallContext,
              value: Dynamic,
              bound: Dynamic,
              label: &str|
              -> Result<bool, Box<EvalAltResult>> {
            let v = num(&value, "expect_lt(value, …)")?;
            let b = num(&bound, "expect_lt(…, bound, …)")?;
            let ok = v < b;
            let msg = format!("{label}: {v:.6} < {b:.6}");
            let at = at(&ctx);
            s.expect(ok, at, msg)?;
            Ok(ok)
        },
    );
    let s = session.clone();
    doc(
        "expect_error",
        &["call: FnPtr", "needle: String", "bool"],
        r#"
            Expect `call()` to raise an error whose message contains `needle` (for tests of refusals).

            ```rhai
            expect_error(|| rig().agent("nobody"), "unknown agent");
            ```
        "#,
    )
    .register_into_engine(engine, move |ctx: NativeCallContext, f: FnPtr, needle: &str| -> Result<bool, Box<EvalAltResult>> {
            let r: Result<Dynamic, _> = f.call_within_context(&ctx, ());
            let (ok, msg) = match r {
                Ok(_) => (
                    false,
                    format!("expected an error containing {needle:?}, but the call succeeded"),
                ),
                Err(e) => {
                    let text = e.to_string();
                    (
                        text.contains(needle),
                        format!(
                            "error contains {needle:?}: {}",
                            text.lines().next().unwrap_or("")
                        ),
                    )
                }
            };
            let at = at(&ctx);
            s.expect(ok, at, msg)?;
            Ok(ok)
        },
    );
    doc(
        "deg",
        &["degrees: float", "float"],
        r#"
            Degrees to radians (every angle the API takes is in rad: `deg(1.0)`).

            ```rhai
            expect(abs(deg(180.0) - 3.141592653589793) < 1e-12, "π rad");
            ```
        "#,
    )
    .register_into_engine(engine, |d: Dynamic| -> Result<f64, Box<EvalAltResult>> {
        Ok(num(&d, "deg(x)")?.to_radians())
    });
    doc(
        "rad",
        &["radians: float", "float"],
        r#"
            Radians as they are (says the unit where it matters: `rad(0.01)`).

            ```rhai
            expect(rad(0.01) == 0.01, "identity");
            ```
        "#,
    )
    .register_into_engine(engine, |d: Dynamic| -> Result<f64, Box<EvalAltResult>> {
        num(&d, "rad(x)")
    });
    doc(
        "to_deg",
        &["radians: float", "float"],
        r#"
            Radians to degrees (for printing).

            ```rhai
            print(`${to_deg(0.01)}°`);
            ```
        "#,
    )
    .register_into_engine(engine, |d: Dynamic| -> Result<f64, Box<EvalAltResult>> {
        Ok(num(&d, "to_deg(x)")?.to_degrees())
    });
    doc(
        "ms",
        &["milliseconds: float", "float"],
        r#"
            Milliseconds to seconds (`wait(ms(50))`).

            ```rhai
            wait(ms(50));
            ```
        "#,
    )
    .register_into_engine(engine, |d: Dynamic| -> Result<f64, Box<EvalAltResult>> {
        Ok(num(&d, "ms(x)")? * 1e-3)
    });
    let s = session.clone();
    doc(
        "log",
        &["level: String", "message: ?", "()"],
        r#"
            A run-log line at `level` (debug, info, warn, error) with this file:line; recorded under
            `/script/log`.

            Errors: `log("loud", …): the level is one of debug, info, warn, error`.

            ```rhai
            log("info", `amplitude ${param("amplitude_deg", 1.0)}°`);
            ```
        "#,
    )
    .register_into_engine(
        engine,
        move |ctx: NativeCallContext,
              level: &str,
              msg: Dynamic|
              -> Result<(), Box<EvalAltResult>> {
            if !["debug", "info", "warn", "error"].contains(&level) {
                return Err(format!(
                    "log(\"{level}\", …): the level is one of debug, info, warn, error"
                )
                .into());
            }
            let (level, at, msg) = (level.to_string(), at(&ctx), msg.to_string());
            s.log(&level, &at, &msg)?;
            Ok(())
        },
    );
}

/// The reference text of every `print` overload.
const PRINT_DOC: &str = r#"
A run-log line with this file:line (`[  1.250 s] print experiment.rhai:12: …`), recorded
under `/script/log`; strings, numbers, booleans, arrays, maps and host values (agents,
trajectories) alike.

```rhai
print(`t = ${rig().time()} s`);
print(#{ a: 1 });
```
"#;

/// `print(x)` for every printable type: a run-log line with the caller's file:line.
pub fn register_print(engine: &mut Engine, session: &Shared) {
    // the engine hands the returned text to `on_print` (a no-op): return the empty string
    fn log(
        s: &Shared,
        ctx: &NativeCallContext,
        text: String,
    ) -> Result<rhai::ImmutableString, Box<EvalAltResult>> {
        let at = at(ctx);
        s.log("print", &at, &text)?;
        Ok(rhai::ImmutableString::new())
    }
    let s = session.clone();
    doc("print", &["value: String", "()"], PRINT_DOC).register_into_engine(
        engine,
        move |ctx: NativeCallContext, x: rhai::ImmutableString| log(&s, &ctx, x.to_string()),
    );
    let s = session.clone();
    doc("print", &["value: int", "()"], PRINT_DOC)
        .register_into_engine(engine, move |ctx: NativeCallContext, x: rhai::INT| {
            log(&s, &ctx, x.to_string())
        });
    let s = session.clone();
    doc("print", &["value: float", "()"], PRINT_DOC)
        .register_into_engine(engine, move |ctx: NativeCallContext, x: rhai::FLOAT| {
            log(&s, &ctx, x.to_string())
        });
    let s = session.clone();
    doc("print", &["value: bool", "()"], PRINT_DOC)
        .register_into_engine(engine, move |ctx: NativeCallContext, x: bool| {
            log(&s, &ctx, x.to_string())
        });
    let s = session.clone();
    doc("print", &["value: Array", "()"], PRINT_DOC).register_into_engine(
        engine,
        move |ctx: NativeCallContext, x: rhai::Array| {
            log(&s, &ctx, Dynamic::from_array(x).to_string())
        },
    );
    let s = session.clone();
    doc("print", &["value: Map", "()"], PRINT_DOC)
        .register_into_engine(engine, move |ctx: NativeCallContext, x: rhai::Map| {
            log(&s, &ctx, Dynamic::from_map(x).to_string())
        });
    let s = session.clone();
    doc("print", &["value: ?", "()"], PRINT_DOC).register_into_engine(
        engine,
        move |ctx: NativeCallContext, x: Dynamic| {
            // host types (agents, trajectories) print through their `to_string`
            let text = ctx
                .call_native_fn::<String>("to_string", (x.clone(),))
                .unwrap_or_else(|_| x.to_string());
            log(&s, &ctx, text)
        },
    );
}

/// A `report` value: a finite number, a boolean or a string, under a name a table column
/// can carry (letters, digits, `_`).
fn report_value(name: &str, v: &Dynamic) -> Result<serde_json::Value, Box<EvalAltResult>> {
    if name.is_empty()
        || name.len() > 64
        || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
    {
        return Err(format!(
            "report(#{{ {name:?}: … }}): name a value with letters, digits and _ (at most 64), e.g. phi_rms_deg"
        )
        .into());
    }
    if let Some(b) = v.clone().try_cast::<bool>() {
        return Ok(serde_json::Value::Bool(b));
    }
    if let Some(t) = v.clone().try_cast::<rhai::ImmutableString>() {
        return Ok(serde_json::Value::String(t.to_string()));
    }
    let x = num(v, "report(#{ name: value })")?;
    serde_json::Number::from_f64(x)
        .map(serde_json::Value::Number)
        .ok_or_else(|| {
            format!("report(#{{ {name}: {x} }}): the value is not a finite number").into()
        })
}
