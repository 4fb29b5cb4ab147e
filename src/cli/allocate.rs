//! `emns allocate --request REQ.json`: currents for the agents' tasks with a strategy and a
//! saturation policy (the calculator is `study::allocate`); JSON (contract keys) or a
//! readable table.

use super::CliError;
use std::fmt::Write as _;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct AllocateArgs {
    /// Request file (JSON): calibration|system, strategy, max_current_a, saturation, agents.
    #[arg(long)]
    request: PathBuf,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

pub fn run(a: AllocateArgs) -> Result<(), CliError> {
    let file = &a.request;
    let text = std::fs::read_to_string(file).map_err(|e| {
        CliError::input(format!(
            "{}: cannot read the request: {e} — check --request",
            file.display()
        ))
    })?;
    let e = crate::study::allocate::evaluate(&text, file).map_err(CliError::input)?;
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&e.to_json()).unwrap_or_default()
        );
        return Ok(());
    }
    let (out, limits) = (&e.out, &e.limits_a);
    let n = e.coil_names.len();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "strategy {} · saturation {} · {}",
        e.strategy,
        e.policy.name(),
        e.source
    );
    let _ = writeln!(
        s,
        "{:<8} {:>12} {:>10} {:>6}",
        "coil", "current A", "limit A", "sat"
    );
    for c in 0..n {
        let _ = writeln!(
            s,
            "{:<8} {:>12.5} {:>10.2} {:>6}",
            e.coil_names[c],
            out.currents_a[c],
            limits[c],
            if out.saturated[c] { "SAT" } else { "" }
        );
    }
    let _ = writeln!(s, "‖i‖₂ = {:.5} A   ‖i‖∞ = {:.5} A   condition number {:.3e}   residual {:.3e} ({:.2e} relative){}", out.norm2_a, out.norm_inf_a, out.svd.condition_number, out.residual, out.residual_relative, if out.infeasible { "   INFEASIBLE within the limits: least-squares fallback" } else { "" });
    for k in 0..out.n_agents {
        let w = &out.agents[k];
        let _ = writeln!(s, "agent {k}: b = ({:.3}, {:.3}, {:.3}) mT   τ = ({:.4}, {:.4}, {:.4}) mN·m   f = ({:.4}, {:.4}, {:.4}) mN", 1e3 * w.field_t[0], 1e3 * w.field_t[1], 1e3 * w.field_t[2], 1e3 * w.torque_nm[0], 1e3 * w.torque_nm[1], 1e3 * w.torque_nm[2], 1e3 * w.force_n[0], 1e3 * w.force_n[1], 1e3 * w.force_n[2]);
    }
    print!("{s}");
    Ok(())
}
