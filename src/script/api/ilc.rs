//! Learning-control natives behind `stdlib/emns/ilc.rhai` (the library composes them; see its
//! header): a periodic schedule with a learned feed-forward, its trials, the native
//! norm-optimal learner ([`crate::control::ilc`]) and the `ilc` store.
//!
//! ```rhai
//! let l = rig().agent("left");
//! l.track_periodic(traj_circle(#{ amplitude: deg(1.0), freq_hz: 0.2 }), 5.0);
//! let learner = ilc_learner(l, #{ gain: 1.0, robustness: 1e-3, q_cutoff_hz: 5.0 });
//! let t = l.trial();                          // a whole period's error, α and β (rad)
//! let ff = learner.update(#{ alpha: [], beta: [] }, t);
//! l.set_feedforward(ff);                      // from the next period's start
//! ```
//!
//! The learner's model is the loop as it runs when the learner is made (paradigm, gains, the
//! integrator's mode, the delay estimate and whether it is predicted); make it after the
//! loop is set up. Its matrices are built here, on the script thread, never in the tick.

use super::agent::AgentHandle;
use super::{doc, num, Shared};
use crate::control::ilc::{rms, trial_line, IlcParams, NormOptimal, PlaneLoop, TrialPoint};
use crate::runtime::controller::plane_design;
use crate::script::request::{Read, Request};
use crate::script::stores::{load_learned, model_hash, save_learned, LearnedRecord, LearnedTable};
use crate::script::trajectory::Trajectory;
use rhai::{Array, Dynamic, Engine, EvalAltResult, Map, NativeCallContext};
use std::sync::Arc;

/// A norm-optimal learner for one agent's periodic schedule.
#[derive(Clone)]
pub struct Learner {
    agent: String,
    ticks: usize,
    update: Arc<NormOptimal>,
    params: IlcParams,
    delay_s: f64,
}

type Fallible<T> = Result<T, Box<EvalAltResult>>;

fn floats(d: &Dynamic, what: &str, n: usize) -> Fallible<Vec<f64>> {
    let arr = d
        .clone()
        .try_cast::<Array>()
        .ok_or_else(|| -> Box<EvalAltResult> {
            format!(
                "{what}: expected an array of {n} numbers, found {}",
                d.type_name()
            )
            .into()
        })?;
    if arr.is_empty() {
        return Ok(vec![0.0; n]); // `[]`: none yet
    }
    if arr.len() != n {
        return Err(format!(
            "{what}: {} values for a period of {n} ticks — give one per tick (or [] for none)",
            arr.len()
        )
        .into());
    }
    arr.iter()
        .enumerate()
        .map(|(i, v)| num(v, &format!("{what}[{i}]")))
        .collect()
}

fn plane_arrays(m: &Map, what: &str, n: usize) -> Fallible<(Vec<f64>, Vec<f64>)> {
    let get = |key: &str| -> Fallible<Vec<f64>> {
        let v = m.get(key).ok_or_else(|| -> Box<EvalAltResult> {
            format!("{what}: needs `{key}` (an array of {n} values, one per tick; [] for none)")
                .into()
        })?;
        floats(v, &format!("{what}.{key}"), n)
    };
    Ok((get("alpha")?, get("beta")?))
}

fn to_array(v: &[f64]) -> Array {
    v.iter().map(|x| Dynamic::from_float(*x)).collect()
}

fn opt(m: &Map, key: &str, default: f64) -> Fallible<f64> {
    match m.get(key) {
        None => Ok(default),
        Some(v) if v.is_unit() => Ok(f64::INFINITY),
        Some(v) => num(v, &format!("ilc_learner(#{{ {key} }})")),
    }
}

fn state(a: &AgentHandle) -> Fallible<crate::script::request::TrialsState> {
    let k = a.k;
    Ok(a.s.call(Request::Read(Read::Trials(k)))?.trials()?)
}

/// The trial of the latest feed-forward given (waiting for it to finish when it has not).
fn next_trial(a: &AgentHandle, here: &str) -> Fallible<Map> {
    let name = a.s.setup().agent_name(a.k);
    let period_s = a.s.clock(None)?.1;
    let mut waited = 0usize;
    let trial = loop {
        let st = state(a)?;
        match &st.last {
            Some(t) if t.version == st.versions.1 => break t.clone(),
            _ => {}
        }
        // a whole period with the new feed-forward: at most the one running and the next
        if waited > 3 * st.ticks + 1 {
            return Err(format!("agent.trial(): no whole trial of `{name}` in {waited} ticks (the schedule was paused?)").into());
        }
        // to the end of the period being run, or through the next one if it has just ended
        let ticks = if st.ticks_left == 0 {
            st.ticks
        } else {
            st.ticks_left
        };
        crate::script::handle::wait_for(&a.s, ticks as f64 * period_s)?;
        waited += ticks;
    };
    let (ea, eb): (Vec<f64>, Vec<f64>) = trial.error_rad.iter().map(|e| (e[0], e[1])).unzip();
    let rms_rad = [rms(&ea), rms(&eb)];
    a.s.log(
        "info",
        here,
        &trial_line(&TrialPoint {
            agent: name,
            version: trial.version,
            rms_rad,
        }),
    )?;
    let mut m = Map::new();
    m.insert("period".into(), Dynamic::from_int(trial.period as i64));
    m.insert(
        "feedforward".into(),
        Dynamic::from_int(trial.version as i64),
    );
    m.insert("end_s".into(), Dynamic::from_float(trial.end_s));
    m.insert("rms_alpha".into(), Dynamic::from_float(rms_rad[0]));
    m.insert("rms_beta".into(), Dynamic::from_float(rms_rad[1]));
    let peak = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    m.insert("max_alpha".into(), Dynamic::from_float(peak(&ea)));
    m.insert("max_beta".into(), Dynamic::from_float(peak(&eb)));
    m.insert("error_alpha".into(), Dynamic::from_array(to_array(&ea)));
    m.insert("error_beta".into(), Dynamic::from_array(to_array(&eb)));
    Ok(m)
}

fn make_learner(a: &AgentHandle, opts: &Map) -> Fallible<Learner> {
    let k = a.k;
    let name = a.s.setup().agent_name(k);
    let st = state(a).map_err(|e| format!("ilc_learner: {e}"))?;
    let params = IlcParams {
        gain: opt(opts, "gain", IlcParams::default().gain)?,
        robustness: opt(opts, "robustness", IlcParams::default().robustness)?,
        q_cutoff_hz: opt(opts, "q_cutoff_hz", IlcParams::default().q_cutoff_hz)?,
    };
    let (_, cfg) = a.s.call(Request::Read(Read::Design))?.design()?;
    let design = plane_design(a.s.setup(), &cfg, k).map_err(|e| format!("ilc_learner: {e}"))?;
    let ls = a.s.call(Request::Read(Read::LoopState(k)))?.loop_state()?;
    // what the gains act on: the prediction (no delay left) or a frame `horizon` old; an
    // unknown horizon (no estimate yet): one frame period
    let delay_s = if ls.predicting {
        0.0
    } else if ls.horizon_s.is_finite() {
        ls.horizon_s.max(0.0)
    } else {
        design.dt_s
    };
    let plane = PlaneLoop {
        design,
        driver_bandwidth_hz: ls.driver_bandwidth_hz,
        delay_s,
        velocity_filter: ls.velocity_filter,
        integrator: ls.integrator,
    };
    let update = NormOptimal::new(&plane, st.ticks, params)
        .map_err(|e| format!("ilc_learner(`{name}`): {e}"))?;
    Ok(Learner {
        agent: name,
        ticks: st.ticks,
        update: Arc::new(update),
        params,
        delay_s,
    })
}

fn learned_map(period_s: f64, agents: Vec<(String, Vec<f64>, Vec<f64>)>) -> Map {
    let mut per = Map::new();
    for (name, a, b) in agents {
        let mut m = Map::new();
        m.insert("alpha".into(), Dynamic::from_array(to_array(&a)));
        m.insert("beta".into(), Dynamic::from_array(to_array(&b)));
        per.insert(name.into(), Dynamic::from_map(m));
    }
    let mut m = Map::new();
    m.insert("period_s".into(), Dynamic::from_float(period_s));
    m.insert("agents".into(), Dynamic::from_map(per));
    m
}

const SET_FEEDFORWARD_DOC: &str = r#"
    Give the agent's periodic schedule a feed-forward `#{ alpha: [...], beta: [...] }` (one value
    per tick of the period, added to the controller's output of that plane; `[]`: none), in force
    from the next period's start; its trials count after `settle_periods` periods with it (default
    0: the first; the loop's transient from the change passes in them). Returns its version (what
    `trial().feedforward` names).

    Units: the controller output's: N·m in torque control, rad in field alignment; each value
    within the anti-windup bound.

    Errors: `feedforward.alpha: 10 values for a period of 200 ticks — give one per tick (or [] for
    none)`; `tick 3: (…) is not finite or beyond the anti-windup bound ±2e-2 …`.

    ```rhai
    let l = rig().agent("left");
    l.release();
    l.track_periodic(traj_hold(0.0, 0.0), 0.5);
    let v = l.set_feedforward(#{ alpha: [], beta: [] }, 1);
    expect(v == 1, "the first table");
    ```
"#;

pub fn register(engine: &mut Engine, session: &Shared) {
    engine.register_type_with_name::<Learner>("Learner");
    doc(
        "track_periodic",
        &["agent: Agent", "trajectory: Trajectory", "period_s: float", "()"],
        r#"
            Follow a schedule that repeats every `period_s` (its time zero now), with a learned
            feed-forward added to the controller's output (none until `set_feedforward`) and each
            whole period kept as a trial (`agent.trial()`). What `emns/ilc` runs on; `track` or
            `setpoint` end it (the feed-forward back to zero).

            Units: s; the period must be a whole number of control periods (5 ms at 200 Hz).

            Errors: `agent.track_periodic(…, 5.0013): the period must be a whole number of control
            periods (0.005 s) — e.g. 5.0`; `… expected a trajectory …`.

            ```rhai
            let l = rig().agent("left");
            l.release();
            l.track_periodic(traj_circle(#{ amplitude: deg(1.0), freq_hz: 0.5 }), 2.0);
            wait(2.0);
            ```
        "#,
    )
    .register_into_engine(engine, |a: &mut AgentHandle, t: Dynamic, period: Dynamic| -> Fallible<()> {
        let p = num(&period, "agent.track_periodic(…, period_s)")?;
        let tn = t.type_name().to_string();
        let tr = t.try_cast::<Trajectory>().ok_or_else(|| -> Box<EvalAltResult> {
            format!("agent.track_periodic(…): expected a trajectory (from traj.circle(…), …), found {tn}").into()
        })?;
        let dt = a.s.clock(None)?.1;
        let ticks = (p / dt).round();
        if !(ticks >= 2.0 && (p - ticks * dt).abs() <= 1e-9 * p.max(1.0)) {
            return Err(format!("agent.track_periodic(…, {p}): the period must be a whole number of control periods ({dt} s), at least two — e.g. {:.3}", (ticks.max(2.0)) * dt).into());
        }
        if ticks as usize > crate::control::ilc::MAX_TICKS {
            return Err(format!("agent.track_periodic(…, {p}): at most {} ticks ({:.1} s) per period", crate::control::ilc::MAX_TICKS, crate::control::ilc::MAX_TICKS as f64 * dt).into());
        }
        let k = a.k;
        a.s.call(Request::TrackPeriodic { agent: k, trajectory: tr, ticks: ticks as usize })?.done()?;
        Ok(())
    });
    doc(
        "trial",
        &["agent: Agent", "Map"],
        r#"
            The trial of the latest feed-forward given to the agent's periodic schedule — a whole
            period run with it from its first tick to its last — waiting until it has finished:
            `#{ period, feedforward, end_s, rms_alpha, rms_beta, max_alpha, max_beta, error_alpha,
            error_beta }` (the errors `α_SP − α`, `β_SP − β` per tick, measured angles after the
            gravity offset). Logs an `ilc trial:` line (the recording's learning curve: `emns plot
            LOG --preset ilc`).

            Units: rad, s.

            Errors: `the agent does not track a periodic schedule (start one with
            agent.track_periodic(trajectory, period_s))`.

            ```rhai
            let l = rig().agent("left");
            l.release();
            l.track_periodic(traj_circle(#{ amplitude: deg(1.0), freq_hz: 1.0 }), 1.0);
            let t = l.trial();
            expect(t.error_alpha.len() == 200, "one error per tick");
            ```
        "#,
    )
    .register_into_engine(
        engine,
        |ctx: NativeCallContext, a: &mut AgentHandle| -> Fallible<Map> {
            let here = super::at(&ctx);
            next_trial(a, &here).map_err(|e| format!("agent.trial(): {e}").into())
        },
    );
    for with_settle in [false, true] {
        let params: &[&str] = if with_settle {
            &[
                "agent: Agent",
                "feedforward: Map",
                "settle_periods: int",
                "int",
            ]
        } else {
            &["agent: Agent", "feedforward: Map", "int"]
        };
        let f = move |a: &mut AgentHandle, m: Map, settle: i64| -> Fallible<i64> {
            let n = state(a)
                .map_err(|e| format!("agent.set_feedforward: {e}"))?
                .ticks;
            let (fa, fb) = plane_arrays(&m, "feedforward", n)?;
            if settle < 0 {
                return Err(format!(
                    "agent.set_feedforward(…, {settle}): the settling periods must be ≥ 0"
                )
                .into());
            }
            let table: Vec<[f64; 2]> = fa.into_iter().zip(fb).map(|(x, y)| [x, y]).collect();
            let k = a.k;
            let v =
                a.s.call(Request::FeedForward {
                    agent: k,
                    table,
                    settle_periods: settle as usize,
                })?
                .count()
                .map_err(|e| format!("agent.set_feedforward: {e}"))?;
            Ok(v as i64)
        };
        let reg = doc("set_feedforward", params, SET_FEEDFORWARD_DOC);
        if with_settle {
            reg.register_into_engine(engine, move |a: &mut AgentHandle, m: Map, settle: i64| {
                f(a, m, settle)
            });
        } else {
            reg.register_into_engine(engine, move |a: &mut AgentHandle, m: Map| f(a, m, 0));
        }
    }
    doc(
        "ilc_learner",
        &["agent: Agent", "options: Map", "Learner"],
        r#"
            A norm-optimal learner for the agent's periodic schedule (lifted model of the loop as it
            runs now: paradigm, gains, integrator, delay; see the `emns/ilc` header for the law):
            options `gain` (γ in (0, 2), default 1), `robustness` (ρ ≥ 0, relative to the loop's
            largest gain squared, default 1e-3), `q_cutoff_hz` (the zero-phase Q-filter's cut-off,
            default 5 Hz; `()`: none). Build it after `track_periodic` and after the integrator's
            mode is set. Takes about a second for a 1000-tick period.

            Errors: `ilc_learner(`left`): gain = 2.5: the learning gain must be in (0, 2) …`; `the
            closed loop … does not settle … turn delay compensation on`.

            ```rhai
            let l = rig().agent("left");
            l.release();
            l.track_periodic(traj_circle(#{ amplitude: deg(1.0), freq_hz: 1.0 }), 1.0);
            let learner = ilc_learner(l, #{ gain: 0.8 });
            print(learner);
            ```
        "#,
    )
    .register_into_engine(engine, |a: AgentHandle, m: Map| -> Fallible<Learner> {
        make_learner(&a, &m)
    });
    doc(
        "update",
        &["learner: Learner", "feedforward: Map", "trial: Map", "Map"],
        r#"
            The next feed-forward `#{ alpha, beta }` from the one in force during `trial` (`[]`: none)
            and the trial's errors: `f ← Q (f + γ L e)` per plane (see `emns/ilc`).

            Errors: `learner.update: trial.error_alpha: … give one per tick`.

            ```rhai
            let l = rig().agent("left");
            l.release();
            l.track_periodic(traj_circle(#{ amplitude: deg(1.0), freq_hz: 1.0 }), 1.0);
            let learner = ilc_learner(l, #{});
            let ff = learner.update(#{ alpha: [], beta: [] }, l.trial());
            l.set_feedforward(ff);
            ```
        "#,
    )
    .register_into_engine(engine, |l: &mut Learner, ff: Map, trial: Map| -> Fallible<Map> {
        let n = l.ticks;
        let (fa, fb) = plane_arrays(&ff, "learner.update: feedforward", n)?;
        let ea = floats(trial.get("error_alpha").unwrap_or(&Dynamic::UNIT), "learner.update: trial.error_alpha", n)?;
        let eb = floats(trial.get("error_beta").unwrap_or(&Dynamic::UNIT), "learner.update: trial.error_beta", n)?;
        let mut out = Map::new();
        out.insert("alpha".into(), Dynamic::from_array(to_array(&l.update.update(&fa, &ea))));
        out.insert("beta".into(), Dynamic::from_array(to_array(&l.update.update(&fb, &eb))));
        Ok(out)
    });
    doc(
        "to_string",
        &["learner: Learner", "String"],
        r#"
            `ILC `left`: 1000 ticks, γ = 1, ρ = 1e-3, Q 5 Hz, model delay 5.0 ms, σ_max = …`.

            ```rhai
            let l = rig().agent("left");
            l.release();
            l.track_periodic(traj_hold(0.0, 0.0), 0.5);
            print(ilc_learner(l, #{}));
            ```
        "#,
    )
    .register_into_engine(engine, |l: &mut Learner| {
        format!(
            "ILC `{}`: {} ticks, γ = {}, ρ = {:e}, Q {}, model delay {:.1} ms, σ_max = {:.3e} rad per unit of u",
            l.agent,
            l.ticks,
            l.params.gain,
            l.params.robustness,
            if l.params.q_cutoff_hz.is_finite() { format!("{} Hz", l.params.q_cutoff_hz) } else { "none".into() },
            1e3 * l.delay_s,
            l.update.sigma_max()
        )
    });
    let s = session.clone();
    doc(
        "ilc_save",
        &["name: String", "learned: Map", "notes: String", "String"],
        r#"
            Save a learned feed-forward `#{ period_s, agents: #{ left: #{ alpha, beta }, … } }` to the
            `ilc` store under `name`, keyed by the setup and the calibration hash (like the warm
            starts); returns the file written. Used by `emns/ilc`.

            Errors: `` ilc_save: unknown agent `l` — setup octomag-2x3d has: `left`, `right` ``;
            `ilc_save: learned.agents.left.alpha: … give one per tick`.

            ```rhai
            let f = ilc_save("doc-example", #{ period_s: 0.01, agents: #{ left: #{ alpha: [0.0, 0.0], beta: [0.0, 0.0] } } }, "an example");
            let back = ilc_load("doc-example", false);
            expect(back.agents.left.alpha.len() == 2, "read back");
            ```
        "#,
    )
    .register_into_engine(engine, move |name: &str, learned: Map, notes: &str| -> Fallible<String> {
        let setup = s.setup();
        let period_s = num(learned.get("period_s").unwrap_or(&Dynamic::UNIT), "ilc_save: learned.period_s")?;
        let rate_hz = setup.system.control_rate_hz;
        let n = (period_s * rate_hz).round() as usize;
        let per = learned.get("agents").and_then(|d| d.clone().try_cast::<Map>()).ok_or("ilc_save: learned.agents must be a map #{ agent: #{ alpha, beta } }")?;
        let mut agents = std::collections::BTreeMap::new();
        for (agent, v) in per {
            if !setup.agents.iter().any(|a| a.name == agent.as_str()) {
                let names: Vec<String> = setup.agents.iter().map(|a| format!("`{}`", a.name)).collect();
                return Err(format!("ilc_save: unknown agent `{agent}` — setup {} has: {}", setup.name, names.join(", ")).into());
            }
            let m = v.try_cast::<Map>().ok_or_else(|| format!("ilc_save: learned.agents.{agent} must be #{{ alpha, beta }}"))?;
            let (alpha, beta) = plane_arrays(&m, &format!("ilc_save: learned.agents.{agent}"), n)?;
            agents.insert(agent.to_string(), LearnedTable { alpha, beta });
        }
        let rec = LearnedRecord {
            kind: "ilc".into(),
            written_unix_s: std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0),
            setup: setup.name.clone(),
            calibration_hash: model_hash(&setup.system.field),
            period_s,
            rate_hz,
            agents,
            notes: notes.to_string(),
        };
        Ok(save_learned(name, &rec).map_err(|e| format!("ilc_save: {e}"))?.display().to_string())
    });
    let s = session.clone();
    doc(
        "ilc_load",
        &["name: String", "force: bool", "Map"],
        r#"
            Load a learned feed-forward saved by `ilc_save`: `#{ period_s, agents, notes }`. One
            learned on another setup or calibration, or at another control rate, is refused unless
            `force` (the rate always: a table is one value per tick).

            Errors: `ilc_load: …: recorded on setup `x`, this run is `y` — record a new one, or force
            it`; `… no stored ilc `name` … record one first`.

            ```rhai
            ilc_save("doc-example", #{ period_s: 0.01, agents: #{ left: #{ alpha: [0.0, 0.0], beta: [0.0, 0.0] } } }, "");
            let back = ilc_load("doc-example", false);
            expect(back.period_s == 0.01, "the period");
            ```
        "#,
    )
    .register_into_engine(engine, move |name: &str, force: bool| -> Fallible<Map> {
        let setup = s.setup();
        let rec = load_learned(name, &setup.name, &model_hash(&setup.system.field), force).map_err(|e| format!("ilc_load: {e}"))?;
        if (rec.rate_hz - setup.system.control_rate_hz).abs() > 1e-9 {
            return Err(format!("ilc_load: `{name}` was learned at {} Hz, this rig runs at {} Hz — learn it again at this rate", rec.rate_hz, setup.system.control_rate_hz).into());
        }
        let agents = rec.agents.into_iter().map(|(k, t)| (k, t.alpha, t.beta)).collect();
        let mut m = learned_map(rec.period_s, agents);
        m.insert("notes".into(), Dynamic::from(rec.notes));
        Ok(m)
    });
}
