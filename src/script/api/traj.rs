//! Trajectory constructors (used by `stdlib/emns/trajectories.rhai`; any script may call them):
//!
//! ```rhai
//! let c = traj_circle(#{ amplitude: deg(3.0), freq_hz: 0.25, direction: "ccw", phase: 0.0 });
//! let s = traj_sequence([[traj_hold(0.0, 0.0), 2.0], [c, 10.0]]);
//! rig().agent("left").track(s);
//! ```

use super::num;
use crate::script::trajectory::Trajectory;
use rhai::{Array, Dynamic, Engine, EvalAltResult, Map};

fn get(m: &Map, key: &str, default: Option<f64>, f: &str) -> Result<f64, Box<EvalAltResult>> {
    match m.get(key) {
        Some(v) => num(v, &format!("{f}: `{key}`")),
        None => default.ok_or_else(|| format!("{f}: missing key `{key}`").into()),
    }
}

/// `(from, to)` angle pairs of a step or ramp (missing keys are 0).
fn endpoints(m: &Map, f: &str) -> Result<([f64; 2], [f64; 2]), Box<EvalAltResult>> {
    Ok((
        [
            get(m, "from_alpha", Some(0.0), f)?,
            get(m, "from_beta", Some(0.0), f)?,
        ],
        [
            get(m, "to_alpha", Some(0.0), f)?,
            get(m, "to_beta", Some(0.0), f)?,
        ],
    ))
}

fn check_keys(m: &Map, allowed: &[&str], f: &str) -> Result<(), Box<EvalAltResult>> {
    for k in m.keys() {
        if !allowed.contains(&k.as_str()) {
            return Err(format!("{f}: unknown key `{k}` — allowed: {}", allowed.join(", ")).into());
        }
    }
    Ok(())
}

pub fn register(engine: &mut Engine) {
    engine.register_type_with_name::<Trajectory>("Trajectory");
    engine.register_fn("to_string", |t: &mut Trajectory| format!("{t:?}"));
    engine.register_fn(
        "traj_hold",
        |a: Dynamic, b: Dynamic| -> Result<Trajectory, Box<EvalAltResult>> {
            Ok(Trajectory::Hold {
                alpha: num(&a, "traj_hold(alpha, …)")?,
                beta: num(&b, "traj_hold(…, beta)")?,
            })
        },
    );
    engine.register_fn(
        "traj_step",
        |m: Map| -> Result<Trajectory, Box<EvalAltResult>> {
            let f = "traj_step";
            check_keys(
                &m,
                &["from_alpha", "from_beta", "to_alpha", "to_beta", "at_s"],
                f,
            )?;
            let (from, to) = endpoints(&m, f)?;
            Ok(Trajectory::Step {
                from,
                to,
                at_s: get(&m, "at_s", Some(0.0), f)?,
            })
        },
    );
    engine.register_fn(
        "traj_ramp",
        |m: Map| -> Result<Trajectory, Box<EvalAltResult>> {
            let f = "traj_ramp";
            check_keys(
                &m,
                &[
                    "from_alpha",
                    "from_beta",
                    "to_alpha",
                    "to_beta",
                    "duration_s",
                ],
                f,
            )?;
            let (from, to) = endpoints(&m, f)?;
            Ok(Trajectory::Ramp {
                from,
                to,
                duration_s: get(&m, "duration_s", None, f)?,
            })
        },
    );
    engine.register_fn(
        "traj_circle",
        |m: Map| -> Result<Trajectory, Box<EvalAltResult>> {
            let f = "traj_circle";
            check_keys(
                &m,
                &[
                    "amplitude",
                    "freq_hz",
                    "phase",
                    "direction",
                    "center_alpha",
                    "center_beta",
                ],
                f,
            )?;
            let dir = match m.get("direction").map(|d| d.to_string()) {
                None => 1.0,
                Some(d) if d == "ccw" => 1.0,
                Some(d) if d == "cw" => -1.0,
                Some(d) => {
                    return Err(
                        format!("traj_circle: direction `{d}` — use \"ccw\" or \"cw\"").into(),
                    )
                }
            };
            Ok(Trajectory::Circle {
                amplitude: get(&m, "amplitude", None, f)?,
                freq_hz: get(&m, "freq_hz", None, f)?,
                phase: get(&m, "phase", Some(0.0), f)?,
                direction: dir,
                center: [
                    get(&m, "center_alpha", Some(0.0), f)?,
                    get(&m, "center_beta", Some(0.0), f)?,
                ],
            })
        },
    );
    engine.register_fn(
        "traj_lissajous",
        |m: Map| -> Result<Trajectory, Box<EvalAltResult>> {
            let f = "traj_lissajous";
            check_keys(
                &m,
                &[
                    "amp_alpha",
                    "amp_beta",
                    "freq_alpha_hz",
                    "freq_beta_hz",
                    "phase",
                ],
                f,
            )?;
            Ok(Trajectory::Lissajous {
                amp: [
                    get(&m, "amp_alpha", None, f)?,
                    get(&m, "amp_beta", None, f)?,
                ],
                freq_hz: [
                    get(&m, "freq_alpha_hz", None, f)?,
                    get(&m, "freq_beta_hz", None, f)?,
                ],
                phase: get(&m, "phase", Some(0.0), f)?,
            })
        },
    );
    engine.register_fn(
        "traj_sequence",
        |segs: Array| -> Result<Trajectory, Box<EvalAltResult>> {
            let mut out = Vec::new();
            for (i, s) in segs.into_iter().enumerate() {
                let pair = s.try_cast::<Array>().filter(|p| p.len() == 2).ok_or_else(
                    || -> Box<EvalAltResult> {
                        format!("traj_sequence: segment {i} must be [trajectory, duration_s]")
                            .into()
                    },
                )?;
                let dur = num(&pair[1], &format!("traj_sequence: segment {i} duration"))?;
                let t = pair[0].clone().try_cast::<Trajectory>().ok_or_else(
                    || -> Box<EvalAltResult> {
                        format!(
                            "traj_sequence: segment {i}: the first element must be a trajectory"
                        )
                        .into()
                    },
                )?;
                out.push((t, dur));
            }
            if out.is_empty() {
                return Err(
                    "traj_sequence: give at least one [trajectory, duration_s] segment".into(),
                );
            }
            Ok(Trajectory::Sequence(out))
        },
    );
}
