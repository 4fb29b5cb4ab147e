//! `emns lqr`: the linear plane models of an agent and the LQR(I) gains at a rate.

use super::CliError;
use crate::config::discovery::find_agent;
use crate::config::setup::find_setup;
use crate::control::design::{design_plane, weights_for, PlaneDesign, WeightOverride};
use crate::plant::linear::ModelInput;
use crate::runtime::controller::RunParadigm;
use serde_json::{json, Value};

#[derive(clap::Args, Debug)]
pub struct LqrArgs {
    /// Agent name (calibrations/agents/NAME.toml) or path (default: the setup's first agent).
    #[arg(long, required_unless_present_any = ["setup", "study"])]
    agent: Option<String>,
    /// A setup: its `[control]` weights apply, its system gives the rate.
    #[arg(long)]
    setup: Option<String>,
    /// torque or field (default with --setup: torque).
    #[arg(long, value_parser = ["torque", "field"], required_unless_present_any = ["study", "setup"])]
    paradigm: Option<String>,
    /// Field magnitude for the field paradigm (T).
    #[arg(long, default_value_t = 0.025)]
    field_t: f64,
    /// Control rate (Hz); default: the setup's system rate.
    #[arg(long, required_unless_present_any = ["setup", "study"])]
    rate_hz: Option<f64>,
    /// State weights q_α,q_φ,q_α̇,q_φ̇ (default: the setup's [control], else the agent's [lqr]).
    #[arg(long)]
    q: Option<String>,
    /// Torque-equivalent input weight R (per (N·m)²; the field paradigm scales it by
    /// (|m||b|)², as in a run). Default: the setup's [control], else the agent's [lqr].
    #[arg(long, allow_hyphen_values = true)]
    r: Option<f64>,
    /// Run the weight study instead: every shipped agent × paradigm × rate, candidates
    /// q_α × R, on the simulated rig without integrators, with pushes (see the README).
    #[arg(long)]
    study: bool,
    /// Weight study: candidate actuator-angle weights q_α.
    #[arg(long, default_value = "1,10,100,1000")]
    study_q_alpha: String,
    /// Weight study: candidate torque-equivalent input weights R.
    #[arg(long, default_value = "3000,10000,30000")]
    study_r: String,
    /// Weight study: simulated duration per run (s).
    #[arg(long, default_value_t = 60.0)]
    study_duration: f64,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

fn rows<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> Value {
    json!((0..R)
        .map(|i| (0..C).map(|j| m[(i, j)]).collect::<Vec<f64>>())
        .collect::<Vec<_>>())
}

fn plane_json(d: &PlaneDesign) -> Value {
    let q: Vec<Vec<f64>> = (0..4)
        .map(|i| {
            (0..4)
                .map(|j| if i == j { d.weights.q[i] } else { 0.0 })
                .collect()
        })
        .collect();
    json!({
        "A": rows(&d.model.a),
        "B": rows(&d.model.b),
        "Ad": rows(&d.ad),
        "Bd": rows(&d.bd),
        "Q": q,
        "R": [[d.weights.r]],
        "K": [d.k],
        "k_i": d.k_i,
        "closed_loop_eigenvalues": d.closed_loop_eigenvalues.iter().map(|c| [c.re, c.im]).collect::<Vec<_>>(),
        "spectral_radius": d.closed_loop_eigenvalues.iter().map(|c| c.norm()).fold(0.0, f64::max),
        "spectral_radius_with_integrator": d.spectral_radius_with_integrator,
    })
}

/// An agent's plane design as the flags ask for it: the agent, the paradigm's name, the
/// rate (Hz) and the design.
struct Designed {
    agent: crate::plant::agent::Agent,
    paradigm: String,
    rate_hz: f64,
    design: PlaneDesign,
}

fn design(a: &LqrArgs) -> Result<Designed, CliError> {
    let setup = a.setup.as_deref().map(find_setup).transpose()?;
    let agent = match (&a.agent, &setup) {
        (Some(n), _) => find_agent(n)?,
        (None, Some(s)) => s.agents[0].agent.clone(),
        (None, None) => return Err(CliError::input("give --agent NAME or --setup NAME")),
    };
    let paradigm = a.paradigm.clone().unwrap_or_else(|| "torque".into());
    let rate_hz = match (a.rate_hz, &setup) {
        (Some(r), _) => r,
        (None, Some(s)) => s.system.control_rate_hz,
        (None, None) => return Err(CliError::input("give --rate-hz R or --setup NAME")),
    };
    let input = match paradigm.as_str() {
        "torque" => ModelInput::Torque,
        _ => ModelInput::Field { field_t: a.field_t },
    };
    let mut over = WeightOverride::default();
    if let Some(q) = &a.q {
        let v = super::parse::floats(q, 4, "--q")?;
        over.q = Some([v[0], v[1], v[2], v[3]]);
    }
    over.r = a.r;
    if let Some(s) = &setup {
        over = over.or(s.control.weights);
    }
    let w = weights_for(&agent, input, over);
    let d = design_plane(&agent, input, 9.81, rate_hz, &w)
        .map_err(|e| CliError::input(format!("{}: {e}", agent.path.display())))?;
    Ok(Designed {
        agent,
        paradigm,
        rate_hz,
        design: d,
    })
}

/// What `emns lqr --json` prints: the parameters and both planes' design (Python's
/// `emns.lqr` reads it too).
pub fn design_json(a: &LqrArgs) -> Result<Value, CliError> {
    let Designed {
        agent,
        paradigm,
        rate_hz,
        design: d,
    } = design(a)?;
    // the β plane has the same model (symmetric joints)
    let params = json!({
        "agent": agent.name,
        "paradigm": paradigm,
        "field_t": if paradigm == "field" { Some(a.field_t) } else { None },
        "rate_hz": rate_hz,
        "actuator_length_m": agent.actuator_length_m,
        "pendulum_length_m": agent.pendulum_length_m,
        "actuator_rod_mass_kg": agent.actuator_rod_mass_kg,
        "pendulum_mass_kg": agent.pendulum_mass_kg,
        "joint_mass_kg": agent.joint_mass_kg,
        "magnet_mass_kg": agent.magnet_mass_kg,
        "magnet_lever_m": agent.magnet_lever_m,
        "moment_am2": agent.moment_am2,
        "eta_kgm": agent.eta_kgm(),
        "j_actuator_kgm2": agent.j_actuator_kgm2(),
        "j_pendulum_kgm2": agent.j_pendulum_kgm2(),
        "state": ["angle_actuator", "angle_pendulum", "rate_actuator", "rate_pendulum"],
        "control_law": "u = -K x (+ k_i * integral of (setpoint - actuator angle))",
    });
    Ok(
        json!({ "parameters": params, "planes": { "alpha": plane_json(&d), "beta": plane_json(&d) } }),
    )
}

pub fn run(a: LqrArgs) -> Result<(), CliError> {
    if a.study {
        return run_study(&a);
    }
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&design_json(&a)?).unwrap_or_default()
        );
        return Ok(());
    }
    let Designed {
        agent,
        paradigm,
        rate_hz,
        design: d,
    } = design(&a)?;
    let w = &d.weights;
    println!(
        "agent {} · {} paradigm · {} Hz",
        agent.name, paradigm, rate_hz
    );
    println!(
        "|m| = {:.4} A·m², ℓ_m = {:.4} m, η = {:.4e} kg·m, J = {:.4e} kg·m², J_p = {:.4e} kg·m²",
        agent.moment_am2,
        agent.magnet_lever_m,
        agent.eta_kgm(),
        agent.j_actuator_kgm2(),
        agent.j_pendulum_kgm2()
    );
    println!("A (continuous):");
    for i in 0..4 {
        println!(
            "  {:>12.5} {:>12.5} {:>12.5} {:>12.5}   B {:>12.5}",
            d.model.a[(i, 0)],
            d.model.a[(i, 1)],
            d.model.a[(i, 2)],
            d.model.a[(i, 3)],
            d.model.b[i]
        );
    }
    println!("Q = diag{:?}, R = {:e}", w.q, w.r);
    println!(
        "K = [{:.6e}, {:.6e}, {:.6e}, {:.6e}]  (u = −K x; same for the β plane)",
        d.k[0], d.k[1], d.k[2], d.k[3]
    );
    println!(
        "k_I = {:.6e} (integrator time constant {} s)",
        d.k_i, w.integrator_time_s
    );
    let eig: Vec<String> = d
        .closed_loop_eigenvalues
        .iter()
        .map(|c| format!("{:.4}{:+.4}i (|{:.4}|)", c.re, c.im, c.norm()))
        .collect();
    println!("closed-loop eigenvalues: {}", eig.join(", "));
    Ok(())
}

fn run_study(a: &LqrArgs) -> Result<(), CliError> {
    use crate::study::weights::{choose, run_study, shipped_cases};
    let qa = super::parse::float_list(&a.study_q_alpha, "--study-q-alpha")?;
    let rs = super::parse::float_list(&a.study_r, "--study-r")?;
    if !(a.study_duration.is_finite() && a.study_duration >= 10.0) {
        return Err(CliError::input("--study-duration: give at least 10 s"));
    }
    let cases = shipped_cases();
    let t0 = std::time::Instant::now();
    let results = run_study(&cases, &qa, &rs, a.study_duration)?;
    println!(
        "weight study: {} runs of {} s, no integrators, interaction on, latency 5 ms, noise 1e-4 rad, 2 mN·m × 0.1 s pushes about x and y on every agent ({:.1} s wall)",
        results.len(),
        a.study_duration,
        t0.elapsed().as_secs_f64()
    );
    println!("| agent | setup | paradigm | rate (Hz) | q_α | R | upright | p98 ‖i‖∞ actual (A) | max ‖i‖∞ actual (A) | p98 ‖i‖∞ commanded (A) | max α, β (°) |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for r in &results {
        let p = match r.case.paradigm {
            RunParadigm::Torque => "torque".to_string(),
            RunParadigm::Field(b) => format!("field {:.0} mT", b * 1e3),
        };
        let (up, p98, max, cmd, amax) = match &r.outcome {
            Some(o) => (
                if o.upright { "yes" } else { "NO" },
                format!("{:.3}", o.p98_a),
                format!("{:.3}", o.max_a),
                format!("{:.3}", o.command_p98_a),
                format!(
                    "{:.2}",
                    o.agents
                        .iter()
                        .map(|x| x.max_rad[0].max(x.max_rad[1]))
                        .fold(0.0, f64::max)
                        .to_degrees()
                ),
            ),
            None => (
                "design failed",
                "—".into(),
                "—".into(),
                "—".into(),
                "—".into(),
            ),
        };
        println!(
            "| {} | {} | {} | {} | {} | {:e} | {} | {} | {} | {} | {} |",
            r.case.agent, r.case.setup, p, r.case.rate_hz, r.q_alpha, r.r, up, p98, max, cmd, amax
        );
    }
    for (agent, best) in choose(&results) {
        match best {
            Some((q, r)) => println!("choice for {agent}: q_α = {q}, R = {r:e}"),
            None => println!("choice for {agent}: no candidate passes every case"),
        }
    }
    Ok(())
}
