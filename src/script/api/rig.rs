//! `rig()` and the rig handle:
//!
//! ```rhai
//! let rig = rig();                       // the rig of the command line (simulated by default)
//! let left = rig.agent("left");          // agents come from the setup file
//! rig.control(#{ paradigm: "field", field_t: 0.065, allocation: "field_alignment" });
//! rig.control(#{ q: [300.0, 1.0, 0.1, 0.1], r: 1e5 }); // LQR weights for this phase
//! rig.limits(#{ max_current_a: 4.0 });   // tighten only
//! print(rig.time());
//! rig.sim().push(left, 0.001, 0.0, 0.1); // simulation only
//! ```

use super::agent::AgentHandle;
use super::sim::SimHandle;
use super::{command, doc, num, Shared};
use crate::allocation::saturation::POLICY_NAMES;
use crate::allocation::{SaturationPolicy, STRATEGY_NAMES};
use crate::runtime::command::Command;
use crate::runtime::controller::Controller;
use crate::runtime::controller::RunParadigm;
use crate::script::request::{PreflightInputs, Read, Request};
use rhai::{Array, Dynamic, Engine, EvalAltResult, Map};

/// The rig handle.
#[derive(Clone)]
pub struct RigHandle {
    pub(crate) s: Shared,
}

/// The keys `rig.control` accepts.
pub const CONTROL_KEYS: &[&str] = &[
    "paradigm",
    "allocation",
    "saturation",
    "field_t",
    "q",
    "r",
    "delay_compensation",
];
/// The keys `rig.limits` accepts.
pub const LIMIT_KEYS: &[&str] = &["max_current_a"];

pub fn register(engine: &mut Engine, session: &Shared) {
    engine.register_type_with_name::<RigHandle>("Rig");
    let s = session.clone();
    doc(
        "rig",
        &["Rig"],
        r#"
            The rig of this run: the simulated rig by default, or the hardware of `--rig` / the setup's
            `rig` (the same script runs on both).

            ```rhai
            let rig = rig();
            print(rig.setup_name());
            ```
        "#,
    )
    .register_into_engine(engine, move || RigHandle { s: s.clone() });
    doc(
        "agent",
        &["rig: Rig", "name: String", "Agent"],
        r#"
            The agent named `name` in the setup.

            Errors: `` unknown agent `lft` — did you mean `left`? setup octomag-2x3d has: `left`,
            `right` ``.

            ```rhai
            let l = rig().agent("left");
            expect_error(|| rig().agent("nobody"), "unknown agent");
            ```
        "#,
    )
    .register_into_engine(
        engine,
        |r: &mut RigHandle, name: &str| -> Result<AgentHandle, Box<EvalAltResult>> {
            let name = name.to_string();
            let k = r.s.agent_index(&name)?;
            Ok(AgentHandle { s: r.s.clone(), k })
        },
    );
    doc(
        "agents",
        &["rig: Rig", "Array"],
        r#"
            Every agent of the setup, in its order.

            ```rhai
            for a in rig().agents() { print(a.name); }
            expect(rig().agents().len() == 2, "a 2×3D setup");
            ```
        "#,
    )
    .register_into_engine(
        engine,
        |r: &mut RigHandle| -> Result<Array, Box<EvalAltResult>> {
            let n = r.s.setup().agents.len();
            Ok((0..n)
                .map(|k| Dynamic::from(AgentHandle { s: r.s.clone(), k }))
                .collect())
        },
    );
    doc(
        "time",
        &["rig: Rig", "float"],
        r#"
            The run's clock (s since the start): simulated time in lockstep, the runtime's clock in real
            time and on hardware.

            ```rhai
            wait(0.5);
            expect(rig().time() >= 0.5, "time advanced");
            ```
        "#,
    )
    .register_into_engine(engine, |r: &mut RigHandle| -> Result<f64, Box<EvalAltResult>> { Ok(r.s.time_s()?) },
    );
    doc(
        "period",
        &["rig: Rig", "float"],
        r#"
            The control period (s): 0.005 at the default 200 Hz.

            ```rhai
            expect(abs(rig().period() - 0.005) < 1e-12, "200 Hz");
            ```
        "#,
    )
    .register_into_engine(
        engine,
        |r: &mut RigHandle| -> Result<f64, Box<EvalAltResult>> { Ok(r.s.clock(None)?.1) },
    );
    doc(
        "setup_name",
        &["rig: Rig", "String"],
        r#"
            The setup's name (`octomag-2x3d`).

            ```rhai
            print(rig().setup_name());
            ```
        "#,
    )
    .register_into_engine(
        engine,
        |r: &mut RigHandle| -> Result<String, Box<EvalAltResult>> { Ok(r.s.setup().name.clone()) },
    );
    doc(
        "calibration_hash",
        &["rig: Rig", "String"],
        r#"
            The hash of the calibration (field model) in use — what the stores key warm starts and
            gravity offsets by.

            ```rhai
            print(rig().calibration_hash());
            ```
        "#,
    )
    .register_into_engine(
        engine,
        |r: &mut RigHandle| -> Result<String, Box<EvalAltResult>> {
            Ok(crate::magnetics::field_model::model_hash(
                &r.s.setup().system.field,
            ))
        },
    );
    doc(
        "control",
        &["rig: Rig", "config: Map", "()"],
        r#"
            Change the control for the next phase: keys `paradigm` ("torque" or "field"), `allocation`
            (one_step, two_step, field_alignment, …), `saturation` (the policy when a coil would pass
            its limit), `field_t` (T, field control's field magnitude, default 0.025), `q` (LQR state
            weights [q_α, q_φ, q_α̇, q_φ̇]), `r` (input weight, per (N·m)²) and `delay_compensation`
            (true: the setup's — a state predictor over the measured loop delay and the agents'
            mutual dipole torques cancelled, when the delay is over `[control] tolerated_delay_ms`;
            false: the paper's controller, acting on the measured state). The controller is
            designed off the loop (DARE), the preflight judges it at the present poses, and only then
            is it swapped in between two ticks; a refused change changes nothing.

            Units: field_t in T; q, r torque-equivalent, as in the setup's `[control]`.

            Errors: `` rig.control: unknown key `gain` — keys: paradigm, allocation, saturation, field_t, q,
            r, delay_compensation ``; `` rig.control: unknown paradigm `x` — use "torque" or "field" ``; `rig.control: q has 3
            entries; give 4 [q_α, q_φ, q_α̇, q_φ̇]`; `rig.control: field_t 1 T is more than the coils can
            produce at left's magnet …`; `rig.control: preflight: …` when the preflight says the
            configuration cannot work (on hardware: refused unless `--force`).

            ```rhai
            rig().control(#{ paradigm: "torque" });
            rig().control(#{ q: [300.0, 1.0, 0.1, 0.1], r: 1e5 });
            rig().control(#{ delay_compensation: false });
            expect_error(|| rig().control(#{ gain: 2 }), "unknown key");
            ```
        "#,
    )
    .register_into_engine(engine, |r: &mut RigHandle, m: Map| -> Result<(), Box<EvalAltResult>> {
        let setup = r.s.setup().clone();
        let (model, mut cfg) = r.s.call(Request::Read(Read::Design))?.design()?;
        for k in m.keys() {
            if !CONTROL_KEYS.contains(&k.as_str()) {
                return Err(format!("rig.control: unknown key `{k}` — keys: {}", CONTROL_KEYS.join(", ")).into());
            }
        }
        // LQR weights for this phase (torque-equivalent, as in the setup's [control] table)
        if let Some(v) = m.get("q") {
            let arr = v.clone().try_cast::<Array>().ok_or_else(|| -> Box<EvalAltResult> { "rig.control: q must be an array of 4 weights [q_α, q_φ, q_α̇, q_φ̇]".into() })?;
            if arr.len() != 4 {
                return Err(format!("rig.control: q has {} entries; give 4 [q_α, q_φ, q_α̇, q_φ̇]", arr.len()).into());
            }
            let mut q = [0.0; 4];
            for (d, x) in q.iter_mut().zip(&arr) {
                *d = num(x, "rig.control: q")?;
                if !(d.is_finite() && *d >= 0.0) {
                    return Err(format!("rig.control: q entry {d} must be finite and ≥ 0").into());
                }
            }
            cfg.weights.q = Some(q);
        }
        if let Some(v) = m.get("r") {
            let r = num(v, "rig.control: r")?;
            if !(r.is_finite() && r > 0.0) {
                return Err(format!("rig.control: r = {r} must be a positive weight (torque-equivalent, per (N·m)²)").into());
            }
            cfg.weights.r = Some(r);
        }
        if let Some(v) = m.get("delay_compensation") {
            let on = v.as_bool().map_err(|t| -> Box<EvalAltResult> { format!("rig.control: delay_compensation must be true or false, not a {t}").into() })?;
            cfg.delay = Some(if on {
                crate::runtime::controller::DelayCompensation { predictor: true, interaction: true, ..setup.control.delay }
            } else {
                crate::runtime::controller::DelayCompensation::off()
            });
        }
        let field_t = match m.get("field_t") {
            Some(v) => Some(num(v, "rig.control: field_t")?),
            None => None,
        };
        if let Some(p) = m.get("paradigm") {
            let p = p.to_string();
            cfg.paradigm = match p.as_str() {
                "torque" => RunParadigm::Torque,
                "field" => RunParadigm::Field(field_t.unwrap_or(0.025)),
                other => return Err(format!("rig.control: unknown paradigm `{other}` — use \"torque\" or \"field\"").into()),
            };
            cfg.allocation = if p == "torque" { "one_step".into() } else { "field_alignment".into() };
        } else if let (Some(b), RunParadigm::Field(_)) = (field_t, cfg.paradigm) {
            cfg.paradigm = RunParadigm::Field(b);
        }
        if let Some(a) = m.get("allocation") {
            let a = a.to_string();
            if !STRATEGY_NAMES.contains(&a.as_str()) {
                return Err(format!("rig.control: unknown allocation `{a}` — use one of: {}", STRATEGY_NAMES.join(", ")).into());
            }
            cfg.allocation = a;
        }
        if let Some(p) = m.get("saturation") {
            let p = p.to_string();
            cfg.saturation = SaturationPolicy::from_name(&p).ok_or_else(|| -> Box<EvalAltResult> { format!("rig.control: unknown saturation `{p}` — use one of: {}", POLICY_NAMES.join(", ")).into() })?;
        }
        if let RunParadigm::Field(b) = cfg.paradigm {
            if !(b.is_finite() && b > 0.0) {
                return Err(format!("rig.control: field_t {b} must be a positive field in T (e.g. 0.025)").into());
            }
        }
        // design here (DARE, gains), off the runtime thread; only the swap is a job
        let c_model = model.clone();
        let c = Controller::new(&setup, model, &cfg).map_err(|e| format!("rig.control: {e}"))?;
        // preflight before the new configuration is applied (computed here, like the
        // design; only logging and the swap run in the session): refused = nothing changes
        let PreflightInputs { poses, label, limits_a: limits } =
            r.s.call(Request::Read(Read::PreflightInputs))?.preflight_inputs()?;
        // a field magnitude no current within the limits can produce is an error here: the
        // triangle bound |b| ≤ Σ_k |b_k(p)| I_max,k at each agent's magnet
        if let RunParadigm::Field(b) = cfg.paradigm {
            for (k, (pose, a)) in poses.iter().zip(&setup.agents).enumerate() {
                let p = crate::plant::kinematics::magnet_position(&pose.pivot_m, a.agent.magnet_lever_m, pose.alpha, pose.beta);
                let am = c_model.actuation_matrix(&[p.x, p.y, p.z]);
                let bound: f64 = (0..limits.len())
                    .map(|j| (am[(0, j)].powi(2) + am[(1, j)].powi(2) + am[(2, j)].powi(2)).sqrt() * limits[j])
                    .sum();
                if b > bound {
                    return Err(format!(
                        "rig.control: field_t {b} T is more than the coils can produce at {}'s magnet ({label} pose): at most {:.1} mT with every coil at its limit — field alignment in the paper uses 25–65 mT",
                        setup.agents[k].name,
                        1e3 * bound
                    )
                    .into());
                }
            }
        }
        let pre = crate::runtime::preflight::preflight(&setup, &c_model, &cfg, &limits, &poses, label)
            .map_err(|e| format!("rig.control: preflight: {e}"))?;
        r.s.control(pre, c, cfg).map_err(|e| format!("rig.control: {e}"))?;
        Ok(())
    });
    doc(
        "limits",
        &["rig: Rig", "limits: Map", "()"],
        r#"
            Tighten the coil current limits for the rest of the run: `#{ max_current_a: 4.0 }` (every
            coil) or one value per coil. Limits only ever tighten.

            Units: A.

            Errors: `` rig.limits: unknown key `k` — use max_current_a (a number or one per coil) ``;
            `rig.limits: 3 values for 8 coils`; `rig.limits: coil 0: limit 100 A is looser than the
            system's 16 A — scripts may only tighten limits`.

            ```rhai
            rig().limits(#{ max_current_a: 4.0 });
            expect_error(|| rig().limits(#{ max_current_a: 100.0 }), "limits");
            ```
        "#,
    )
    .register_into_engine(engine, |r: &mut RigHandle, m: Map| -> Result<(), Box<EvalAltResult>> {
        let n = r.s.setup().system.coils.len();
        for k in m.keys() {
            if !LIMIT_KEYS.contains(&k.as_str()) {
                return Err(format!("rig.limits: unknown key `{k}` — use max_current_a (a number or one per coil)").into());
            }
        }
        let v = m.get("max_current_a").ok_or_else(|| -> Box<EvalAltResult> { "rig.limits: give max_current_a".into() })?;
        let lim: Vec<f64> = if let Some(arr) = v.clone().try_cast::<Array>() {
            if arr.len() != n {
                return Err(format!("rig.limits: {} values for {n} coils", arr.len()).into());
            }
            arr.iter().map(|x| num(x, "rig.limits: max_current_a")).collect::<Result<_, _>>()?
        } else {
            vec![num(v, "rig.limits: max_current_a")?; n]
        };
        r.s.call(Request::TightenLimits(lim))?
            .done()
            .map(|_| ())
            .map_err(|e| format!("rig.limits: {e}").into())
    });
    doc(
        "shadow_allocation",
        &["rig: Rig", "strategy: String", "()"],
        r#"
            Also compute a second allocation beside the one in use (never applied), for comparison in
            `stats` (`shadow_norm2_rms_a`, `shadow_ge_fraction`) and the recording; "" or "none" ends it.

            Errors: `` rig.shadow_allocation: unknown allocation strategy `x` — use one of: … ``.

            ```rhai
            let l = rig().agent("left");
            l.release();
            rig().shadow_allocation("two_step");
            wait(0.5);
            expect(l.stats(0.5).shadow_ge_fraction >= 0.0, "compared");
            ```
        "#,
    )
    .register_into_engine(engine, |r: &mut RigHandle, name: &str| -> Result<(), Box<EvalAltResult>> {
            let name = if name.is_empty() || name == "none" {
                None
            } else {
                Some(name.to_string())
            };
            command(
                &r.s,
                "rig.shadow_allocation",
                Command::ShadowStrategy { name },
            )
        },
    );
    doc(
        "sim",
        &["rig: Rig", "Sim"],
        r#"
            The simulated rig's own controls (pushes, pivots, motion-capture tilt, noise, the true
            state).

            Errors: on hardware and replay: `rig.sim(): simulation-only controls are not available on
            this backend (hardware or replay) — remove the call or guard it`.

            ```rhai
            let sim = rig().sim();
            sim.noise(1e-4);
            ```
        "#,
    )
    .register_into_engine(engine, |r: &mut RigHandle| -> Result<SimHandle, Box<EvalAltResult>> {
        if !r.s.simulated() {
            return Err("rig.sim(): simulation-only controls are not available on this backend (hardware or replay) — remove the call or guard it".into());
        }
        Ok(SimHandle { s: r.s.clone() })
    });
}
