//! Simulation-only controls (`rig.sim()` fails on hardware and replay backends):
//!
//! ```rhai
//! let sim = rig().sim();
//! let a = rig().agent("a");
//! sim.push(a, 0.002, 0.0, 0.1);          // body-frame torque (N·m) for 0.1 s
//! sim.move_pivot(a, [-0.011, -0.5, -0.0205], 0.02);
//! sim.tilt_mocap(deg(0.8), deg(-0.25));  // motion-capture frame tilt
//! sim.noise(1e-4);                       // angle noise σ (rad)
//! let t = sim.true_angles(a);            // #{ alpha, beta, phi, theta }
//! ```

use super::agent::AgentHandle;
use super::{doc, num, Shared};
use crate::script::request::{Read, Request, SimChange};
use rhai::{Array, Dynamic, Engine, EvalAltResult, Map};

/// Simulation controls.
#[derive(Clone)]
pub struct SimHandle {
    pub(crate) s: Shared,
}

fn change(h: &SimHandle, c: SimChange) -> Result<(), Box<EvalAltResult>> {
    h.s.call(Request::Sim(c))?.done()?;
    Ok(())
}

pub fn register(engine: &mut Engine) {
    engine.register_type_with_name::<SimHandle>("Sim");
    doc(
        "push",
        &["sim: Sim", "agent: Agent", "tau_x_nm: float", "tau_y_nm: float", "duration_s: float", "()"],
        r#"
            Push the pendulum: a body-frame disturbance torque (τx, τy) for `duration_s` (a flick of the
            finger, for disturbance-rejection tests).

            Units: N·m, s.

            Errors: `sim.push(agent, tau_x, …) N·m must be a number, found string`; non-finite values.

            ```rhai
            let l = rig().agent("left");
            l.release();
            rig().sim().push(l, 0.002, 0.0, 0.1);
            wait(1.0);
            expect_lt(l.stats(0.3).phi_max, deg(5.0), "recovered");
            ```
        "#,
    )
    .register_into_engine(engine, |h: &mut SimHandle,
         a: AgentHandle,
         tx: Dynamic,
         ty: Dynamic,
         dur: Dynamic|
         -> Result<(), Box<EvalAltResult>> {
            let (tx, ty, d) = (
                num(&tx, "sim.push(agent, tau_x, …) N·m")?,
                num(&ty, "sim.push(…, tau_y, …) N·m")?,
                num(&dur, "sim.push(…, duration_s)")?,
            );
            change(
                h,
                SimChange::Push {
                    agent: a.k,
                    torque_body_nm: [tx, ty],
                    duration_s: d,
                },
            )
        },
    );
    doc(
        "move_pivot",
        &["sim: Sim", "agent: Agent", "to_m: Array", "speed_m_s: float", "()"],
        r#"
            Move the agent's pivot (the pendulum's base) to `[x, y, z]` in the world frame at a constant
            speed — the controller is not told (its model keeps the old pivot unless the script says).

            Units: m, m/s.

            Errors: `sim.move_pivot(agent, [x, y, z], speed): 2 coordinates given`; `sim.move_pivot:
            speed must be positive (m/s)`.

            ```rhai
            let sim = rig().sim();
            let l = rig().agent("left");
            let p = sim.pivot(l);
            sim.move_pivot(l, [p[0] + 0.001, p[1], p[2]], 0.01);
            wait(0.2);
            ```
        "#,
    )
    .register_into_engine(engine, |h: &mut SimHandle,
         a: AgentHandle,
         to: Array,
         speed: Dynamic|
         -> Result<(), Box<EvalAltResult>> {
            if to.len() != 3 {
                return Err(format!(
                    "sim.move_pivot(agent, [x, y, z], speed): {} coordinates given",
                    to.len()
                )
                .into());
            }
            let p = [num(&to[0], "x")?, num(&to[1], "y")?, num(&to[2], "z")?];
            let v = num(&speed, "sim.move_pivot: speed (m/s)")?;
            if v <= 0.0 {
                return Err("sim.move_pivot: speed must be positive (m/s)".into());
            }
            change(
                h,
                SimChange::MovePivot {
                    agent: a.k,
                    target_m: p,
                    speed_m_s: v,
                },
            )
        },
    );
    doc(
        "tilt_mocap",
        &["sim: Sim", "about_y_rad: float", "about_x_rad: float", "()"],
        r#"
            Tilt the simulated motion-capture frame against gravity (what `emns/gravity` calibrates away).

            Units: rad.

            ```rhai
            rig().sim().tilt_mocap(deg(0.8), deg(-0.25));
            ```
        "#,
    )
    .register_into_engine(engine, |h: &mut SimHandle, a: Dynamic, b: Dynamic| -> Result<(), Box<EvalAltResult>> {
            let (x, y) = (
                num(&a, "sim.tilt_mocap(about_y, …) rad")?,
                num(&b, "sim.tilt_mocap(…, about_x) rad")?,
            );
            change(h, SimChange::TiltMocap([x, y]))
        },
    );
    doc(
        "noise",
        &["sim: Sim", "sigma_rad: float", "()"],
        r#"
            White noise on every measured angle, standard deviation `sigma_rad` (0: none).

            Units: rad.

            ```rhai
            rig().sim().noise(1e-4);
            ```
        "#,
    )
    .register_into_engine(
        engine,
        |h: &mut SimHandle, s: Dynamic| -> Result<(), Box<EvalAltResult>> {
            let s = num(&s, "sim.noise(sigma_rad)")?;
            change(h, SimChange::Noise(s))
        },
    );
    doc(
        "true_angles",
        &["sim: Sim", "agent: Agent", "Map"],
        r#"
            The simulator's true angles `#{ alpha, beta, phi, theta }` (rad), without noise, latency or
            motion-capture tilt — to judge what the controller sees against what is.

            ```rhai
            let t = rig().sim().true_angles(rig().agent("left"));
            print(`true α ${to_deg(t.alpha)}°`);
            ```
        "#,
    )
    .register_into_engine(engine, |h: &mut SimHandle, a: AgentHandle| -> Result<Map, Box<EvalAltResult>> {
            let q = h.s.call(Request::Read(Read::TrueAngles(a.k)))?.angles()?;
            let mut m = Map::new();
            for (i, n) in ["alpha", "beta", "phi", "theta"].iter().enumerate() {
                m.insert((*n).into(), Dynamic::from_float(q[i]));
            }
            Ok(m)
        },
    );
    doc(
        "pivot",
        &["sim: Sim", "agent: Agent", "Array"],
        r#"
            The agent's true pivot `[x, y, z]` in the world frame (m).

            ```rhai
            let p = rig().sim().pivot(rig().agent("left"));
            expect(p.len() == 3, "a point");
            ```
        "#,
    )
    .register_into_engine(
        engine,
        |h: &mut SimHandle, a: AgentHandle| -> Result<Array, Box<EvalAltResult>> {
            let p = h.s.call(Request::Read(Read::Pivot(a.k)))?.triple()?;
            Ok(vec![
                Dynamic::from_float(p[0]),
                Dynamic::from_float(p[1]),
                Dynamic::from_float(p[2]),
            ])
        },
    );
}
