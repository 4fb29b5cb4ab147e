//! Agent handles and their integrators:
//!
//! ```rhai
//! let a = rig().agent("a");
//! a.release();                         // the hand lets go (hardware: asks the operator)
//! a.integrator.enable();
//! wait(5.0);
//! a.integrator.hold();                 // freeze the learned value
//! let v = a.integrator.value();        // #{ alpha: …, beta: … } (N·m or rad)
//! a.setpoint(deg(1.0), 0.0);
//! a.track(traj_circle(#{ amplitude: deg(2.0), freq_hz: 0.25 }));
//! let s = a.stats(5.0);                // s.phi_rms, s.alpha_max, s.current_p98_a, …
//! ```

use super::{command, num, Shared};
use crate::control::lqri::IntegratorMode;
use crate::runtime::command::Command;
use crate::script::request::{Read, Request, SimChange};
use crate::script::trajectory::Trajectory;
use rhai::{Dynamic, Engine, EvalAltResult, Map};

/// An agent of the rig.
#[derive(Clone)]
pub struct AgentHandle {
    pub(crate) s: Shared,
    pub(crate) k: usize,
}

/// An agent's integrators (both planes).
#[derive(Clone)]
pub struct IntegratorHandle {
    s: Shared,
    k: usize,
}

fn set_mode(h: &mut IntegratorHandle, mode: IntegratorMode) -> Result<(), Box<EvalAltResult>> {
    let agent = h.k;
    command(&h.s, "integrator", Command::IntegratorMode { agent, mode })
}

pub fn register(engine: &mut Engine) {
    engine.register_type_with_name::<AgentHandle>("Agent");
    engine.register_type_with_name::<IntegratorHandle>("Integrator");
    engine.register_get(
        "name",
        |a: &mut AgentHandle| -> Result<String, Box<EvalAltResult>> {
            let k = a.k;
            Ok(a.s.setup().agent_name(k))
        },
    );
    engine.register_fn(
        "to_string",
        |a: &mut AgentHandle| -> Result<String, Box<EvalAltResult>> {
            let k = a.k;
            Ok(format!("agent `{}`", a.s.setup().agent_name(k)))
        },
    );
    engine.register_fn(
        "release",
        |a: &mut AgentHandle| -> Result<(), Box<EvalAltResult>> {
            let k = a.k;
            if !a.s.simulated() {
                let name = a.s.setup().agent_name(k);
                // a person holds the pendulum: ask and wait (the runtime keeps ticking)
                a.s.confirm_release(&name)?;
            }
            command(&a.s, "agent.release", Command::Release { agent: k })
        },
    );
    engine.register_fn(
        "hold",
        |a: &mut AgentHandle| -> Result<(), Box<EvalAltResult>> {
            let k = a.k;
            a.s.call(Request::Sim(SimChange::Hold(k)))?.done()?;
            Ok(())
        },
    );
    engine.register_fn("setpoint", |a: &mut AgentHandle, alpha: Dynamic, beta: Dynamic| -> Result<(), Box<EvalAltResult>> {
        let (x, y) = (num(&alpha, "setpoint(alpha, …) in rad")?, num(&beta, "setpoint(…, beta) in rad")?);
        if x.abs() > 0.35 || y.abs() > 0.35 {
            return Err(format!("setpoint({x:.3}, {y:.3}): more than 20° from upright — setpoints are in radians, use deg(…)").into());
        }
        let k = a.k;
        let target_rad = [x, y];
        a.s.call(Request::Setpoint { agent: k, target_rad })?
            .done()
            .map(|_| ())
            .map_err(|e| format!("agent.setpoint: {e}").into())
    });
    engine.register_fn("track", |a: &mut AgentHandle, t: Dynamic| -> Result<(), Box<EvalAltResult>> {
        let tn = t.type_name().to_string();
        let tr = t.try_cast::<Trajectory>().ok_or_else(|| -> Box<EvalAltResult> { format!("agent.track(…): expected a trajectory (from traj.circle(…), traj.step(…), …), found {tn}").into() })?;
        let k = a.k;
        a.s.call(Request::Track { agent: k, trajectory: tr })?.done()?;
        Ok(())
    });
    engine.register_fn(
        "stats",
        |a: &mut AgentHandle, window: Dynamic| -> Result<Map, Box<EvalAltResult>> {
            let w = num(&window, "stats(window_s)")?;
            if w <= 0.0 {
                return Err(format!("stats({w}): the window must be a positive number of seconds (the last w seconds are summarised)").into());
            }
            let k = a.k;
            let st = a
                .s
                .call(Request::Read(Read::Stats { agent: k, window_s: w }))?
                .stats()?;
            let (rms, mx) = (st.rms, st.max);
            let mut m = Map::new();
            for (i, name) in ["alpha", "beta", "phi", "theta", "u_alpha", "u_beta"]
                .iter()
                .enumerate()
            {
                m.insert(format!("{name}_rms").into(), Dynamic::from_float(rms[i]));
                m.insert(format!("{name}_max").into(), Dynamic::from_float(mx[i]));
            }
            m.insert("norm2_rms_a".into(), Dynamic::from_float(st.norm_rms_a));
            m.insert("shadow_norm2_rms_a".into(), Dynamic::from_float(st.shadow_norm_rms_a));
            m.insert("shadow_ge_fraction".into(), Dynamic::from_float(st.shadow_ge_fraction));
            m.insert("current_max_a".into(), Dynamic::from_float(st.current_max_a));
            m.insert("current_p98_a".into(), Dynamic::from_float(st.current_p98_a));
            Ok(m)
        },
    );
    engine.register_fn(
        "angles",
        |a: &mut AgentHandle| -> Result<Map, Box<EvalAltResult>> {
            let k = a.k;
            let m = a.s.call(Request::Read(Read::Angles(k)))?.angles()?;
            let mut out = Map::new();
            for (i, name) in ["alpha", "beta", "phi", "theta"].iter().enumerate() {
                out.insert((*name).into(), Dynamic::from_float(m[i]));
            }
            Ok(out)
        },
    );
    engine.register_fn(
        "set_gravity_offset",
        |a: &mut AgentHandle, alpha: Dynamic, beta: Dynamic| -> Result<(), Box<EvalAltResult>> {
            let (x, y) = (
                num(&alpha, "set_gravity_offset(alpha, …)")?,
                num(&beta, "set_gravity_offset(…, beta)")?,
            );
            let agent = a.k;
            let offset_rad = [x, y];
            command(
                &a.s,
                "set_gravity_offset",
                Command::GravityOffset { agent, offset_rad },
            )
        },
    );
    engine.register_fn(
        "gravity_offset",
        |a: &mut AgentHandle| -> Result<Map, Box<EvalAltResult>> {
            let k = a.k;
            let [x, y] = a.s.call(Request::Read(Read::GravityOffset(k)))?.pair()?;
            let mut m = Map::new();
            m.insert("alpha".into(), Dynamic::from_float(x));
            m.insert("beta".into(), Dynamic::from_float(y));
            Ok(m)
        },
    );
    engine.register_get("integrator", |a: &mut AgentHandle| IntegratorHandle {
        s: a.s.clone(),
        k: a.k,
    });
    engine.register_fn("enable", |h: &mut IntegratorHandle| {
        set_mode(h, IntegratorMode::Enabled)
    });
    engine.register_fn("disable", |h: &mut IntegratorHandle| {
        set_mode(h, IntegratorMode::Disabled)
    });
    engine.register_fn("hold", |h: &mut IntegratorHandle| {
        set_mode(h, IntegratorMode::Held)
    });
    engine.register_fn(
        "reset",
        |h: &mut IntegratorHandle| -> Result<(), Box<EvalAltResult>> {
            let agent = h.k;
            command(&h.s, "integrator.reset", Command::IntegratorReset { agent })
        },
    );
    engine.register_fn(
        "value",
        |h: &mut IntegratorHandle| -> Result<Map, Box<EvalAltResult>> {
            let k = h.k;
            let [x, y] = h.s.call(Request::Read(Read::Integrator(k)))?.pair()?;
            let mut m = Map::new();
            m.insert("alpha".into(), Dynamic::from_float(x));
            m.insert("beta".into(), Dynamic::from_float(y));
            Ok(m)
        },
    );
    engine.register_fn(
        "set_value",
        |h: &mut IntegratorHandle, m: Map| -> Result<(), Box<EvalAltResult>> {
            let a = num(
                m.get("alpha").ok_or_else(|| -> Box<EvalAltResult> {
                    "integrator.set_value: missing `alpha`".into()
                })?,
                "integrator.set_value: alpha",
            )?;
            let b = num(
                m.get("beta").ok_or_else(|| -> Box<EvalAltResult> {
                    "integrator.set_value: missing `beta`".into()
                })?,
                "integrator.set_value: beta",
            )?;
            let agent = h.k;
            command(
                &h.s,
                "integrator.set_value",
                Command::IntegratorSet {
                    agent,
                    value: [a, b],
                },
            )
        },
    );
    engine.register_fn(
        "is_enabled",
        |h: &mut IntegratorHandle| -> Result<bool, Box<EvalAltResult>> {
            let k = h.k;
            Ok(h.s
                .call(Request::Read(Read::IntegratorEnabled(k)))?
                .flag()?)
        },
    );
}
