//! `emns lqr`: the linear plane models of an agent and the LQR(I) gains at a rate.

use super::CliError;
use crate::control::design::{default_weights, design_plane, PlaneDesign};
use crate::plant::agent::find_agent;
use crate::plant::linear::ModelInput;
use serde_json::{json, Value};

#[derive(clap::Args, Debug)]
pub struct LqrArgs {
    /// Agent name (calibrations/agents/NAME.toml) or path.
    #[arg(long)]
    agent: String,
    /// torque or field.
    #[arg(long, value_parser = ["torque", "field"])]
    paradigm: String,
    /// Field magnitude for the field paradigm (T).
    #[arg(long, default_value_t = 0.025)]
    field_t: f64,
    /// Control rate (Hz).
    #[arg(long)]
    rate_hz: f64,
    /// State weights q1,q2,q3,q4 (default per paradigm).
    #[arg(long)]
    q: Option<String>,
    /// Input weight (default per paradigm).
    #[arg(long, allow_hyphen_values = true)]
    r: Option<f64>,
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

pub fn run(a: LqrArgs) -> Result<(), CliError> {
    let agent = find_agent(&a.agent)?;
    let input = match a.paradigm.as_str() {
        "torque" => ModelInput::Torque,
        _ => ModelInput::Field { field_t: a.field_t },
    };
    let mut w = default_weights(&agent, input);
    if let Some(q) = &a.q {
        let v = super::parse::floats(q, 4, "--q")?;
        w.q = [v[0], v[1], v[2], v[3]];
    }
    if let Some(r) = a.r {
        w.r = r;
    }
    let d = design_plane(&agent, input, 9.81, a.rate_hz, &w)
        .map_err(|e| CliError::input(format!("{}: {e}", agent.path.display())))?;
    // the β plane has the same model (symmetric joints)
    let params = json!({
        "agent": agent.name,
        "paradigm": a.paradigm,
        "field_t": if a.paradigm == "field" { Some(a.field_t) } else { None },
        "rate_hz": a.rate_hz,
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
    let v = json!({ "parameters": params, "planes": { "alpha": plane_json(&d), "beta": plane_json(&d) } });
    if a.json {
        println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
        return Ok(());
    }
    println!(
        "agent {} · {} paradigm · {} Hz",
        agent.name, a.paradigm, a.rate_hz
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
