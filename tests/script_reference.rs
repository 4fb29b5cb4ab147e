//! The generated script API reference (`emns doc`, `script::reference`): the committed
//! `docs/script-api.md` and `docs/definitions/` are what the engine generates, byte for
//! byte; every host function carries a text with an example; every example in the reference
//! runs to success on the simulated rig.

mod common;

use emns::script::reference::{examples_in, Generated, EXAMPLE_SETUP};
use std::process::Command;

fn generated() -> Generated {
    Generated::new().expect("the reference")
}

#[test]
fn the_committed_reference_and_definitions_are_what_the_engine_generates() {
    let g = generated();
    let root = common::root();
    let have =
        std::fs::read_to_string(root.join("docs/script-api.md")).expect("docs/script-api.md");
    assert!(
        have == g.markdown(),
        "docs/script-api.md differs from the engine's registrations — regenerate it with `emns doc --out docs --definitions docs/definitions`"
    );
    for (rel, text) in &g.definitions {
        let p = root.join("docs/definitions").join(rel);
        let have = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert!(
            &have == text,
            "{} differs — regenerate it with `emns doc`",
            p.display()
        );
    }
    // and twice in a row alike (nothing time- or order-dependent in it)
    assert_eq!(generated().markdown(), g.markdown());
    // the binary's --check agrees
    let out = Command::new(env!("CARGO_BIN_EXE_emns"))
        .args([
            "doc",
            "--out",
            "docs",
            "--definitions",
            "docs/definitions",
            "--check",
        ])
        .current_dir(&root)
        .output()
        .expect("emns doc");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn every_host_function_has_a_text_and_an_example_and_every_stdlib_function_a_text() {
    let g = generated();
    assert!(g.host.len() >= 60, "{} host entries", g.host.len());
    for e in &g.host {
        assert!(
            !e.text.trim().is_empty(),
            "{} has no reference text: register it with api::doc",
            e.signature()
        );
        assert_eq!(
            e.examples().len(),
            1,
            "{}: one ```rhai example",
            e.signature()
        );
        // parameters carry names (and units in them), not rhai's `_`
        for p in &e.params {
            assert!(
                !p.starts_with("_:"),
                "{}: an unnamed parameter",
                e.signature()
            );
        }
    }
    for name in [
        "setpoint",
        "track",
        "control",
        "wait",
        "release",
        "traj_circle",
        "store_save",
    ] {
        assert!(g.host.iter().any(|e| e.name == name), "{name} missing");
    }
    assert!(g.stdlib.len() >= 5);
    for m in &g.stdlib {
        assert!(
            !m.header.trim().is_empty(),
            "stdlib/{}.rhai has no //! header",
            m.name
        );
        for f in &m.functions {
            assert!(
                !f.text.trim().is_empty(),
                "stdlib/{}.rhai: {} has no /// text",
                m.name,
                f.name
            );
        }
    }
    // the definitions carry the same texts (an editor's hover)
    let stat = g
        .definitions
        .iter()
        .find(|(n, _)| n == "__static__.d.rhai")
        .expect("static definitions");
    assert!(
        stat.1
            .contains("fn setpoint(agent: Agent, alpha_rad: float, beta_rad: float) -> ();"),
        "{}",
        &stat.1[..400.min(stat.1.len())]
    );
    assert!(stat.1.contains("/// Hold the pendulum at the tilt"));
    // :help's index finds methods by both spellings
    let ix = g.index();
    assert!(ix["agent.setpoint"].contains("more than 20° from upright"));
    assert!(ix.contains_key("release::sequential"));
}

#[test]
fn every_example_in_the_reference_runs_on_the_simulated_rig() {
    let g = generated();
    let mut examples: Vec<(String, String)> = Vec::new();
    for e in &g.host {
        for x in e.examples() {
            examples.push((e.signature(), x));
        }
    }
    for m in &g.stdlib {
        for x in examples_in(&m.header) {
            examples.push((format!("emns/{}", m.name), x));
        }
        for f in &m.functions {
            for x in f.examples() {
                examples.push((f.name.clone(), x));
            }
        }
    }
    assert!(examples.len() >= 60, "{} examples", examples.len());
    let dir = common::fresh_dir("emns-doc-examples", "run");
    let state = dir.join("state");
    let mut failed = Vec::new();
    for (k, (what, src)) in examples.iter().enumerate() {
        let src = if src.contains("// setup:") {
            src.clone()
        } else {
            format!("// setup: {EXAMPLE_SETUP}\n{src}")
        };
        let f = dir.join(format!("example{k}.rhai"));
        std::fs::write(&f, &src).expect("write");
        let out = Command::new(env!("CARGO_BIN_EXE_emns"))
            .arg("--state-dir")
            .arg(&state)
            .args(["script", f.to_str().expect("utf8"), "--quiet"])
            .output()
            .expect("emns script");
        if !out.status.success() {
            failed.push(format!(
                "{what}:\n{src}\n{}{}",
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            ));
        }
    }
    assert!(
        failed.is_empty(),
        "{} of {} examples failed:\n{}",
        failed.len(),
        examples.len(),
        failed.join("\n---\n")
    );
}

#[test]
fn check_format_json_gives_editors_file_line_column_severity_message_and_fix() {
    let dir = common::fresh_dir("emns-check-json", "run");
    let bad = dir.join("bad.rhai");
    std::fs::write(
        &bad,
        "// setup: octomag-2x3d\nlet l = rig().agent(\"lefft\");\nl.relase();\nrig().control(#{ paradigm: \"torqe\" });\n",
    )
    .expect("write");
    let out = Command::new(env!("CARGO_BIN_EXE_emns"))
        .args(["check", bad.to_str().expect("utf8"), "--format", "json"])
        .output()
        .expect("emns check");
    assert_eq!(out.status.code(), Some(2));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    let d = v.as_array().expect("an array");
    assert_eq!(d.len(), 3, "{v}");
    let f = |i: usize, k: &str| d[i][k].clone();
    assert_eq!(f(0, "line"), 2);
    assert_eq!(f(0, "column"), 22); // the `l` of "lefft"
    assert_eq!(f(0, "severity"), "error");
    assert!(f(0, "suggestion")
        .as_str()
        .expect("fix")
        .contains("did you mean \"left\""));
    assert_eq!((f(1, "line"), f(1, "column")), (3.into(), 3.into()));
    assert_eq!(f(1, "message"), "unknown function `relase`");
    assert_eq!(f(1, "suggestion"), "did you mean `release`?");
    assert_eq!(f(2, "line"), 4);
    assert!(f(2, "message").as_str().expect("msg").contains("torqe"));
    // a parse error is one diagnostic at its position
    let syn = dir.join("syntax.rhai");
    std::fs::write(&syn, "// setup: octomag-2x3d\nlet x = ;\n").expect("write");
    let out = Command::new(env!("CARGO_BIN_EXE_emns"))
        .args(["check", syn.to_str().expect("utf8"), "--format", "json"])
        .output()
        .expect("emns check");
    assert_eq!(out.status.code(), Some(2));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(
        (v[0]["line"].clone(), v[0]["column"].clone()),
        (2.into(), 9.into()),
        "{v}"
    );
    // a clean script: an empty array, exit 0
    let ok = common::root().join("experiments/octomag_2x3d_circles.rhai");
    let out = Command::new(env!("CARGO_BIN_EXE_emns"))
        .args(["check", ok.to_str().expect("utf8"), "--format", "json"])
        .output()
        .expect("emns check");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert_eq!(
        serde_json::from_slice::<serde_json::Value>(&out.stdout).expect("JSON"),
        serde_json::json!([])
    );
}

fn is_ident(s: &str) -> bool {
    let mut c = s.chars();
    c.next().is_some_and(|f| f.is_alphabetic() || f == '_')
        && c.all(|x| x.is_alphanumeric() || x == '_')
}

/// What the Rhai language server's definition parser (rhaiscript/lsp, `rhai-rowan`'s
/// `parse_def_module` and `parse_def_fn`) requires of a line, checked without it (it is not
/// published on crates.io): `module` with an identifier, `static` or a string literal; `fn
/// name(param: type, …) -> type;` with every parameter named and typed.
fn def_line_error(line: &str) -> Option<String> {
    if let Some(rest) = line.strip_prefix("module ") {
        let name = rest.strip_suffix(';')?;
        let ok = name == "static"
            || is_ident(name)
            || (name.len() >= 2 && name.starts_with('"') && name.ends_with('"'));
        return (!ok)
            .then(|| format!("module name `{name}`: an identifier, static or a \"string\""));
    }
    let rest = line.strip_prefix("fn ")?;
    let rest = rest
        .strip_prefix("get ")
        .or_else(|| rest.strip_prefix("set "))
        .unwrap_or(rest);
    let Some((name, params)) = rest.split_once('(') else {
        return Some("no `(`".into());
    };
    if !is_ident(name) {
        return Some(format!("function name `{name}`"));
    }
    let Some((params, tail)) = params.rsplit_once(')') else {
        return Some("no `)`".into());
    };
    if !tail.ends_with(';') || !(tail == ";" || tail.starts_with(" -> ")) {
        return Some(format!(
            "after the parameters: `{tail}` (want ` -> type;` or `;`)"
        ));
    }
    for p in params.split(", ").filter(|p| !p.is_empty()) {
        let p = p.strip_prefix("...").unwrap_or(p);
        match p.split_once(": ") {
            Some((n, t)) if is_ident(n) && !t.trim().is_empty() => {}
            _ => return Some(format!("parameter `{p}`: want `name: type`")),
        }
    }
    None
}

#[test]
fn the_definitions_follow_the_language_servers_grammar() {
    let g = generated();
    for (rel, text) in &g.definitions {
        let first = text.lines().next().unwrap_or_default();
        assert!(
            first.starts_with("module "),
            "{rel}: the first line declares the module: {first}"
        );
        let mut fns = 0;
        for (k, line) in text.lines().enumerate() {
            if let Some(e) = def_line_error(line) {
                panic!("{rel}:{}: {e}\n{line}", k + 1);
            }
            fns += usize::from(line.starts_with("fn "));
        }
        assert!(fns > 0, "{rel}: no functions");
        if let Some(m) = rel
            .strip_prefix("emns/")
            .and_then(|r| r.strip_suffix(".d.rhai"))
        {
            assert_eq!(
                first,
                format!("module \"emns/{m}\";"),
                "{rel}: as `import` names it"
            );
        }
    }
    // the check itself
    assert!(def_line_error("module emns/release;").is_some());
    assert!(def_line_error("module static;").is_none());
    assert!(def_line_error("fn f(a: ?, b) -> ?;").is_some());
    assert!(def_line_error("fn f(a: ?, b: int) -> ?;").is_none());
}
