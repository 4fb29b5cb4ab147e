//! Store natives behind `stdlib/emns/warmstart.rhai` and `stdlib/emns/gravity.rhai`:
//!
//! ```rhai
//! store_save("warmstart", "octomag-2x3d", #{ left: [0.001, -0.0005], right: [0.0, 0.0] });
//! let v = store_load("warmstart", "octomag-2x3d", false);   // refuses another setup/calibration
//! ```

use super::{num, Shared};
use crate::script::stores::{load, model_hash, save, Record};
use rhai::{Array, Dynamic, Engine, EvalAltResult, Map};

pub fn register(engine: &mut Engine, session: &Shared) {
    let s = session.clone();
    engine.register_fn(
        "store_save",
        move |kind: &str, name: &str, values: Map| -> Result<String, Box<EvalAltResult>> {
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
    engine.register_fn(
        "store_load",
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
