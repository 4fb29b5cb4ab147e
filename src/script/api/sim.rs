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
use super::{num, Shared};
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
    engine.register_fn(
        "push",
        |h: &mut SimHandle,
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
    engine.register_fn(
        "move_pivot",
        |h: &mut SimHandle,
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
    engine.register_fn(
        "tilt_mocap",
        |h: &mut SimHandle, a: Dynamic, b: Dynamic| -> Result<(), Box<EvalAltResult>> {
            let (x, y) = (
                num(&a, "sim.tilt_mocap(about_y, …) rad")?,
                num(&b, "sim.tilt_mocap(…, about_x) rad")?,
            );
            change(h, SimChange::TiltMocap([x, y]))
        },
    );
    engine.register_fn(
        "noise",
        |h: &mut SimHandle, s: Dynamic| -> Result<(), Box<EvalAltResult>> {
            let s = num(&s, "sim.noise(sigma_rad)")?;
            change(h, SimChange::Noise(s))
        },
    );
    engine.register_fn(
        "true_angles",
        |h: &mut SimHandle, a: AgentHandle| -> Result<Map, Box<EvalAltResult>> {
            let q = h.s.call(Request::Read(Read::TrueAngles(a.k)))?.angles()?;
            let mut m = Map::new();
            for (i, n) in ["alpha", "beta", "phi", "theta"].iter().enumerate() {
                m.insert((*n).into(), Dynamic::from_float(q[i]));
            }
            Ok(m)
        },
    );
    engine.register_fn(
        "pivot",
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
