//! Store natives behind `stdlib/emns/warmstart.rhai` and `stdlib/emns/gravity.rhai`:
//!
//! ```rhai
//! store_save("warmstart", "octomag-2x3d", #{ left: [0.001, -0.0005], right: [0.0, 0.0] });
//! let v = store_load("warmstart", "octomag-2x3d", false);   // refuses another setup/calibration
//! ```

use super::{doc, num, Shared};
use crate::script::stores::{load, model_hash, save, Record};
use rhai::{Array, Dynamic, Engine, EvalAltResult, Map};

pub fn register(engine: &mut Engine, session: &Shared) {
    let s = session.clone();
    doc(
        "store_save",
        &["kind: String", "name: String", "values: Map", "String"],
        r#"
            Save per-agent values `#{ agent: [alpha, beta] }` to the store of `kind` ("warmstart" or
            "gravity") under `name`, keyed by the setup and the calibration hash; returns the file
            written. Used by `emns/warmstart` and `emns/gravity`.

            Units: the kind's: integrator states (N·m or rad) for warm starts, rad for gravity offsets.

            Errors: `` store_save: kind `x` — use "warmstart" or "gravity" ``; `` store_save: unknown agent
            `l` — setup octomag-2x3d has: `left`, `right` ``; `` store_save: `left` needs [alpha, beta] ``.

            ```rhai
            let f = store_save("gravity", "doc-example", #{ left: [0.001, -0.0005] });
            let v = store_load("gravity", "doc-example", false);
            expect(v.left[0] == 0.001, "read back");
            ```
        "#,
    )
    .register_into_engine(engine, move |kind: &str, name: &str, values: Map| -> Result<String, Box<EvalAltResult>> {
            if kind != "warmstart" && kind != "gravity" {
                return Err(format!(
                    "store_save: kind `{kind}` — use \"warmstart\" or \"gravity\""
                )
                .into());
            }
            let setup = s.setup();
            let (setup_name, field_hash) = (setup.name.clone(), model_hash(&setup.system.field));
            let agents: Vec<String> = setup.agents.iter().map(|a| a.name.clone()).collect();
            let mut vals = std::collections::BTreeMap::new();
            for (agent, v) in values {
                if !agents.iter().any(|a| a == agent.as_str()) {
                    return Err(format!(
                        "store_save: unknown agent `{agent}` — setup {setup_name} has: {}",
                        agents
                            .iter()
                            .map(|a| format!("`{a}`"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                    .into());
                }
                let arr = v.try_cast::<Array>().filter(|a| a.len() == 2).ok_or_else(
                    || -> Box<EvalAltResult> {
                        format!("store_save: `{agent}` needs [alpha, beta]").into()
                    },
                )?;
                vals.insert(
                    agent.to_string(),
                    [num(&arr[0], "alpha")?, num(&arr[1], "beta")?],
                );
            }
            let rec = Record {
                kind: kind.into(),
                written_unix_s: std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map(|d| d.as_secs())
                    .unwrap_or(0),
                setup: setup_name,
                calibration_hash: field_hash,
                values: vals,
            };
            save(kind, name, &rec)
                .map(|p| p.display().to_string())
                .map_err(|e| e.into())
        },
    );
    let s = session.clone();
    doc(
        "store_load",
        &["kind: String", "name: String", "force: bool", "Map"],
        r#"
            Load what `store_save` wrote: `#{ agent: [alpha, beta] }`. A record written for another
            setup or calibration is refused unless `force` is true.

            Errors: the store's own, naming the file: no such record, or written for another setup /
            calibration hash (and how to force or rewrite it).

            ```rhai
            store_save("warmstart", "doc-example", #{ left: [1e-4, 0.0], right: [0.0, 0.0] });
            let v = store_load("warmstart", "doc-example", false);
            expect(v.right[1] == 0.0, "read back");
            ```
        "#,
    )
    .register_into_engine(
        engine,
        move |kind: &str, name: &str, force: bool| -> Result<Map, Box<EvalAltResult>> {
            let setup = s.setup();
            let (setup_name, field_hash) = (setup.name.clone(), model_hash(&setup.system.field));
            let rec = load(kind, name, &setup_name, &field_hash, force)?;
            let mut m = Map::new();
            for (agent, v) in rec.values {
                m.insert(
                    agent.into(),
                    Dynamic::from_array(vec![Dynamic::from_float(v[0]), Dynamic::from_float(v[1])]),
                );
            }
            Ok(m)
        },
    );
}
