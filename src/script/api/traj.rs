//! Trajectory constructors (used by `stdlib/emns/trajectories.rhai`; any script may call them):
//!
//! ```rhai
//! let c = traj_circle(#{ amplitude: deg(3.0), freq_hz: 0.25, direction: "ccw", phase: 0.0 });
//! let s = traj_sequence([[traj_hold(0.0, 0.0), 2.0], [c, 10.0]]);
//! rig().agent("left").track(s);
//! ```

use super::{doc, num};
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

/// The keys `traj_step` accepts.
pub const STEP_KEYS: &[&str] = &["from_alpha", "from_beta", "to_alpha", "to_beta", "at_s"];
/// The keys `traj_ramp` accepts.
pub const RAMP_KEYS: &[&str] = &[
    "from_alpha",
    "from_beta",
    "to_alpha",
    "to_beta",
    "duration_s",
];
/// The keys `traj_circle` accepts.
pub const CIRCLE_KEYS: &[&str] = &[
    "amplitude",
    "freq_hz",
    "phase",
    "direction",
    "center_alpha",
    "center_beta",
];
/// The keys `traj_lissajous` accepts.
pub const LISSAJOUS_KEYS: &[&str] = &[
    "amp_alpha",
    "amp_beta",
    "freq_alpha_hz",
    "freq_beta_hz",
    "phase",
];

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
    doc(
        "to_string",
        &["trajectory: Trajectory", "String"],
        r#"
            A trajectory's description (`print(t)`).

            ```rhai
            print(traj_hold(0.0, 0.0));
            ```
        "#,
    )
    .register_into_engine(engine, |t: &mut Trajectory| format!("{t:?}"));
    doc(
        "traj_hold",
        &["alpha_rad: float", "beta_rad: float", "Trajectory"],
        r#"
            A constant setpoint (α, β) as a schedule (for `traj_sequence`).

            Units: rad.

            ```rhai
            let t = traj_hold(deg(1.0), 0.0);
            ```
        "#,
    )
    .register_into_engine(
        engine,
        |a: Dynamic, b: Dynamic| -> Result<Trajectory, Box<EvalAltResult>> {
            Ok(Trajectory::Hold {
                alpha: num(&a, "traj_hold(alpha, …)")?,
                beta: num(&b, "traj_hold(…, beta)")?,
            })
        },
    );
    doc(
        "traj_step",
        &["spec: Map", "Trajectory"],
        r#"
            A step from (`from_alpha`, `from_beta`) to (`to_alpha`, `to_beta`) at `at_s` (missing keys:
            0).

            Units: rad, s.

            Errors: `` traj_step: unknown key `to` — allowed: from_alpha, from_beta, to_alpha, to_beta,
            at_s ``.

            ```rhai
            let l = rig().agent("left");
            l.release();
            l.track(traj_step(#{ to_alpha: deg(1.0), at_s: 0.5 }));
            wait(1.0);
            ```
        "#,
    )
    .register_into_engine(engine, |m: Map| -> Result<Trajectory, Box<EvalAltResult>> {
            let f = "traj_step";
            check_keys(&m, STEP_KEYS, f)?;
            let (from, to) = endpoints(&m, f)?;
            Ok(Trajectory::Step {
                from,
                to,
                at_s: get(&m, "at_s", Some(0.0), f)?,
            })
        },
    );
    doc(
        "traj_ramp",
        &["spec: Map", "Trajectory"],
        r#"
            A linear ramp from (`from_alpha`, `from_beta`) to (`to_alpha`, `to_beta`) over `duration_s`
            (required), then held.

            Units: rad, s.

            Errors: `` traj_ramp: missing key `duration_s` ``; unknown keys as for `traj_step`.

            ```rhai
            let r = traj_ramp(#{ to_beta: deg(1.0), duration_s: 2.0 });
            expect_error(|| traj_ramp(#{ to_beta: 0.01 }), "duration_s");
            ```
        "#,
    )
    .register_into_engine(engine, |m: Map| -> Result<Trajectory, Box<EvalAltResult>> {
            let f = "traj_ramp";
            check_keys(&m, RAMP_KEYS, f)?;
            let (from, to) = endpoints(&m, f)?;
            Ok(Trajectory::Ramp {
                from,
                to,
                duration_s: get(&m, "duration_s", None, f)?,
            })
        },
    );
    doc(
        "traj_circle",
        &["spec: Map", "Trajectory"],
        r#"
            A circle of the tilt: α = c_α + A cos(2πft + φ), β = c_β ± A sin(2πft + φ). Keys:
            `amplitude` (rad, required), `freq_hz` (required), `phase` (rad), `direction` ("ccw"
            default, or "cw"), `center_alpha`, `center_beta` (rad).

            Units: rad, Hz.

            Errors: `` traj_circle: missing key `freq_hz` ``; `` traj_circle: direction `up` — use "ccw" or
            "cw" ``; unknown keys, with the allowed ones.

            ```rhai
            let c = traj_circle(#{ amplitude: deg(1.0), freq_hz: 0.2, direction: "cw" });
            ```
        "#,
    )
    .register_into_engine(engine, |m: Map| -> Result<Trajectory, Box<EvalAltResult>> {
            let f = "traj_circle";
            check_keys(&m, CIRCLE_KEYS, f)?;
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
    doc(
        "traj_lissajous",
        &["spec: Map", "Trajectory"],
        r#"
            A Lissajous figure: α = A_α sin(2π f_α t + φ), β = A_β sin(2π f_β t). Keys `amp_alpha`,
            `amp_beta` (rad), `freq_alpha_hz`, `freq_beta_hz` (Hz), all required, and `phase` (rad).

            Units: rad, Hz.

            ```rhai
            let f8 = traj_lissajous(#{ amp_alpha: deg(1.0), amp_beta: deg(1.0), freq_alpha_hz: 0.2,
                                       freq_beta_hz: 0.4 });
            ```
        "#,
    )
    .register_into_engine(engine, |m: Map| -> Result<Trajectory, Box<EvalAltResult>> {
        let f = "traj_lissajous";
        check_keys(&m, LISSAJOUS_KEYS, f)?;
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
    });
    doc(
        "traj_sequence",
        &["segments: Array", "Trajectory"],
        r#"
            Segments played one after the other: `[[trajectory, duration_s], …]`, each with its own time
            zero; the last one continues past its duration.

            Units: s.

            Errors: `traj_sequence: segment 1 must be [trajectory, duration_s]`; `traj_sequence: give at
            least one [trajectory, duration_s] segment`.

            ```rhai
            let s = traj_sequence([[traj_hold(0.0, 0.0), 1.0],
                                   [traj_circle(#{ amplitude: deg(1.0), freq_hz: 0.25 }), 4.0]]);
            rig().agent("left").track(s);
            ```
        "#,
    )
    .register_into_engine(engine, |segs: Array| -> Result<Trajectory, Box<EvalAltResult>> {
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
