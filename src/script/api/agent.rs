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

use super::{command, doc, doc_get, num, Shared};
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
    doc_get(
        "name",
        &["agent: Agent", "String"],
        r#"
            The agent's name, as the setup file spells it (`[[agents]] name = …`).

            ```rhai
            let l = rig().agent("left");
            expect(l.name == "left", "the name from the setup");
            ```
        "#,
    )
    .register_into_engine(
        engine,
        |a: &mut AgentHandle| -> Result<String, Box<EvalAltResult>> {
            let k = a.k;
            Ok(a.s.setup().agent_name(k))
        },
    );
    doc(
        "to_string",
        &["agent: Agent", "String"],
        r#"
            `agent `left`` — how `print(agent)` and string interpolation show an agent.

            ```rhai
            print(rig().agent("left"));
            ```
        "#,
    )
    .register_into_engine(
        engine,
        |a: &mut AgentHandle| -> Result<String, Box<EvalAltResult>> {
            let k = a.k;
            Ok(format!("agent `{}`", a.s.setup().agent_name(k)))
        },
    );
    doc(
        "release",
        &["agent: Agent", "()"],
        r#"
            Let the pendulum go: the agent's controller takes over from the hand. On the simulated rig
            the release is immediate; on hardware emns asks the operator to confirm that the pendulum
            is held upright and waits (the loop keeps ticking; `--operator auto` confirms itself).

            Errors: `agent.release: …` when the runtime refuses it (the run is stopping); on hardware,
            `` release of `NAME` declined by the operator ``.

            ```rhai
            let l = rig().agent("left");
            l.release();
            wait(0.5);
            ```
        "#,
    )
    .register_into_engine(engine, |a: &mut AgentHandle| -> Result<(), Box<EvalAltResult>> {
            let k = a.k;
            if !a.s.simulated() {
                let name = a.s.setup().agent_name(k);
                // a person holds the pendulum: ask and wait (the runtime keeps ticking)
                a.s.confirm_release(&name)?;
            }
            command(&a.s, "agent.release", Command::Release { agent: k })
        },
    );
    doc(
        "hold",
        &["agent: Agent", "()"],
        r#"
            Simulated rig only: the hand takes the pendulum back (held upright, the controller's output
            for it is zeroed). The reverse of `release`.

            Errors: on hardware: `agent.hold(): only the simulated hand can take a pendulum back; on
            hardware ask the operator`.

            ```rhai
            let l = rig().agent("left");
            l.release();
            wait(0.2);
            l.hold();
            ```
        "#,
    )
    .register_into_engine(engine, |a: &mut AgentHandle| -> Result<(), Box<EvalAltResult>> {
            let k = a.k;
            a.s.call(Request::Sim(SimChange::Hold(k)))?.done()?;
            Ok(())
        },
    );
    doc(
        "setpoint",
        &["agent: Agent", "alpha_rad: float", "beta_rad: float", "()"],
        r#"
            Hold the pendulum at the tilt (α, β) from upright; replaces any schedule it was tracking.

            Units: rad (write `deg(1.0)`); |α|, |β| ≤ 0.35 rad (20°).

            Errors: `setpoint(0.500, 0.000): more than 20° from upright — setpoints are in radians, use
            deg(…)`; `… must be a number, found string`; `… is not a finite number`.

            ```rhai
            let l = rig().agent("left");
            l.release();
            l.setpoint(deg(1.0), 0.0);
            wait(1.0);
            ```
        "#,
    )
    .register_into_engine(engine, |a: &mut AgentHandle, alpha: Dynamic, beta: Dynamic| -> Result<(), Box<EvalAltResult>> {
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
    doc(
        "track",
        &["agent: Agent", "trajectory: Trajectory", "()"],
        r#"
            Follow a trajectory schedule (from `traj_*` or `emns/trajectories`), its time zero now;
            replaces the setpoint or the schedule before it.

            Errors: `agent.track(…): expected a trajectory (from traj.circle(…), traj.step(…), …), found
            map`.

            ```rhai
            let l = rig().agent("left");
            l.release();
            l.track(traj_circle(#{ amplitude: deg(1.0), freq_hz: 0.5 }));
            wait(1.0);
            ```
        "#,
    )
    .register_into_engine(engine, |a: &mut AgentHandle, t: Dynamic| -> Result<(), Box<EvalAltResult>> {
        let tn = t.type_name().to_string();
        let tr = t.try_cast::<Trajectory>().ok_or_else(|| -> Box<EvalAltResult> { format!("agent.track(…): expected a trajectory (from traj.circle(…), traj.step(…), …), found {tn}").into() })?;
        let k = a.k;
        a.s.call(Request::Track { agent: k, trajectory: tr })?.done()?;
        Ok(())
    });
    doc(
        "stats",
        &["agent: Agent", "window_s: float", "Map"],
        r#"
            Statistics over the last `window_s` seconds: `alpha_rms`, `alpha_max`, `beta_*`, `phi_*`,
            `theta_*` (rad; α, β the tilt, φ, θ the actuator's angles — DESIGN §2), `u_alpha_*`,
            `u_beta_*` (the control input: N·m in torque control, rad in field control), `norm2_rms_a`
            (RMS of the commanded ‖i‖₂, A), `current_max_a` and `current_p98_a` (the largest *actual*
            coil current — the drivers' output — and its 98th percentile, A), `command_max_a` and
            `command_p98_a` (the same of the *commanded* currents, what the amplifiers are asked
            for: larger during fast transients, the drivers lag), `currents_measured` (false when
            the backend cannot read the drivers — ROS without a measured topic or GetActCurrents —
            and the commands stand in for the actual currents), and for a shadow allocation
            `shadow_norm2_rms_a`, `shadow_ge_fraction`.

            Units: s in; rad, N·m, A out.

            Errors: `stats(0): the window must be a positive number of seconds (the last w seconds are
            summarised)`.

            ```rhai
            let l = rig().agent("left");
            l.release();
            wait(1.0);
            let s = l.stats(1.0);
            expect_lt(s.phi_max, deg(2.0), "upright");
            ```
        "#,
    )
    .register_into_engine(engine, |a: &mut AgentHandle, window: Dynamic| -> Result<Map, Box<EvalAltResult>> {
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
            m.insert("command_max_a".into(), Dynamic::from_float(st.command_max_a));
            m.insert("command_p98_a".into(), Dynamic::from_float(st.command_p98_a));
            m.insert("currents_measured".into(), Dynamic::from_bool(st.currents_measured));
            Ok(m)
        },
    );
    doc(
        "angles",
        &["agent: Agent", "Map"],
        r#"
            The latest measured angles `#{ alpha, beta, phi, theta }` (rad), as the controller sees them
            (after the gravity offset).

            ```rhai
            let a = rig().agent("left").angles();
            print(`α = ${to_deg(a.alpha)}°`);
            ```
        "#,
    )
    .register_into_engine(engine, |a: &mut AgentHandle| -> Result<Map, Box<EvalAltResult>> {
            let k = a.k;
            let m = a.s.call(Request::Read(Read::Angles(k)))?.angles()?;
            let mut out = Map::new();
            for (i, name) in ["alpha", "beta", "phi", "theta"].iter().enumerate() {
                out.insert((*name).into(), Dynamic::from_float(m[i]));
            }
            Ok(out)
        },
    );
    doc(
        "set_gravity_offset",
        &["agent: Agent", "alpha_rad: float", "beta_rad: float", "()"],
        r#"
            The motion-capture frame's tilt against gravity for this agent, subtracted from every
            measured α, β (what `emns/gravity` calibrates and stores).

            Units: rad.

            Errors: `set_gravity_offset: …` when the runtime refuses it; non-numbers and non-finite
            values are refused at the call.

            ```rhai
            let l = rig().agent("left");
            l.set_gravity_offset(deg(0.1), 0.0);
            expect(abs(l.gravity_offset().alpha - deg(0.1)) < 1e-12, "stored");
            ```
        "#,
    )
    .register_into_engine(
        engine,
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
    doc(
        "gravity_offset",
        &["agent: Agent", "Map"],
        r#"
            The gravity offset in force, `#{ alpha, beta }` (rad).

            ```rhai
            print(rig().agent("left").gravity_offset());
            ```
        "#,
    )
    .register_into_engine(
        engine,
        |a: &mut AgentHandle| -> Result<Map, Box<EvalAltResult>> {
            let k = a.k;
            let [x, y] = a.s.call(Request::Read(Read::GravityOffset(k)))?.pair()?;
            let mut m = Map::new();
            m.insert("alpha".into(), Dynamic::from_float(x));
            m.insert("beta".into(), Dynamic::from_float(y));
            Ok(m)
        },
    );
    doc_get(
        "integrator",
        &["agent: Agent", "Integrator"],
        r#"
            The agent's integrators (both planes): `enable`, `disable`, `hold`, `reset`, `value`,
            `set_value`, `is_enabled`.

            ```rhai
            let i = rig().agent("left").integrator;
            i.enable();
            ```
        "#,
    )
    .register_into_engine(engine, |a: &mut AgentHandle| IntegratorHandle {
        s: a.s.clone(),
        k: a.k,
    });
    doc(
        "enable",
        &["integrator: Integrator", "()"],
        r#"
            Integrate the tracking error (the LQR's integral action; DESIGN §5).

            Errors: `integrator: …` when the runtime refuses it.

            ```rhai
            let l = rig().agent("left");
            l.release();
            l.integrator.enable();
            wait(1.0);
            expect(l.integrator.is_enabled(), "integrating");
            ```
        "#,
    )
    .register_into_engine(engine, |h: &mut IntegratorHandle| {
        set_mode(h, IntegratorMode::Enabled)
    });
    doc(
        "disable",
        &["integrator: Integrator", "()"],
        r#"
            Stop integrating and drop the integral action (the value is kept for `enable`).

            ```rhai
            let i = rig().agent("left").integrator;
            i.enable();
            i.disable();
            expect(!i.is_enabled(), "off");
            ```
        "#,
    )
    .register_into_engine(engine, |h: &mut IntegratorHandle| {
        set_mode(h, IntegratorMode::Disabled)
    });
    doc(
        "hold",
        &["integrator: Integrator", "()"],
        r#"
            Freeze the learned value: its action stays applied, it no longer integrates (e.g. during
            a trajectory, after the warm start).

            ```rhai
            let l = rig().agent("left");
            l.release();
            l.integrator.enable();
            wait(1.0);
            l.integrator.hold();
            ```
        "#,
    )
    .register_into_engine(engine, |h: &mut IntegratorHandle| {
        set_mode(h, IntegratorMode::Held)
    });
    doc(
        "reset",
        &["integrator: Integrator", "()"],
        r#"
            Set both integrator states to zero.

            Errors: `integrator.reset: …` when the runtime refuses it.

            ```rhai
            let i = rig().agent("left").integrator;
            i.reset();
            expect(i.value().alpha == 0.0, "zero");
            ```
        "#,
    )
    .register_into_engine(
        engine,
        |h: &mut IntegratorHandle| -> Result<(), Box<EvalAltResult>> {
            let agent = h.k;
            command(&h.s, "integrator.reset", Command::IntegratorReset { agent })
        },
    );
    doc(
        "value",
        &["integrator: Integrator", "Map"],
        r#"
            The integrator states `#{ alpha, beta }` in the paradigm's unit (N·m in torque control, rad
            in field control).

            ```rhai
            let l = rig().agent("left");
            l.release();
            l.integrator.enable();
            wait(1.0);
            print(l.integrator.value());
            ```
        "#,
    )
    .register_into_engine(engine, |h: &mut IntegratorHandle| -> Result<Map, Box<EvalAltResult>> {
            let k = h.k;
            let [x, y] = h.s.call(Request::Read(Read::Integrator(k)))?.pair()?;
            let mut m = Map::new();
            m.insert("alpha".into(), Dynamic::from_float(x));
            m.insert("beta".into(), Dynamic::from_float(y));
            Ok(m)
        },
    );
    doc(
        "set_value",
        &["integrator: Integrator", "value: Map", "()"],
        r#"
            Set the integrator states `#{ alpha, beta }` (a warm start; `emns/warmstart` stores them).

            Units: N·m in torque control, rad in field control.

            Errors: `` integrator.set_value: missing `alpha` ``; `integrator.set_value: alpha must be a number,
            found string`; `integrator.set_value: …` when the runtime refuses the value.

            ```rhai
            let i = rig().agent("left").integrator;
            i.set_value(#{ alpha: 1e-4, beta: -5e-5 });
            expect(abs(i.value().alpha - 1e-4) < 1e-12, "warm start");
            ```
        "#,
    )
    .register_into_engine(engine, |h: &mut IntegratorHandle, m: Map| -> Result<(), Box<EvalAltResult>> {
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
    doc(
        "is_enabled",
        &["integrator: Integrator", "bool"],
        r#"
            Whether the integrators are integrating.

            ```rhai
            expect(!rig().agent("left").integrator.is_enabled(), "off at the start");
            ```
        "#,
    )
    .register_into_engine(
        engine,
        |h: &mut IntegratorHandle| -> Result<bool, Box<EvalAltResult>> {
            let k = h.k;
            Ok(h.s
                .call(Request::Read(Read::IntegratorEnabled(k)))?
                .flag()?)
        },
    );
}
