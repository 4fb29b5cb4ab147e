module "emns/release";

//! Releasing pendulums from the hand (the paper's practical considerations, appendix).
//!
//! ```rhai
//! import "emns/release" as release;
//! let rig = rig();
//! release::single(rig.agent("left"), #{ settle_s: 1.0 });
//! release::sequential([rig.agent("right")], #{ integrator_s: 20.0 });
//! ```
//!
//! Convergence criterion of `sequential`: the agent's integrator output (both planes) changes
//! by less than `tol` (default 2e-5 in the paradigm's unit: N·m or rad) over one second, and
//! at least `min_s` (default 3 s) have passed; at most `integrator_s` (default 20 s).

/// Enable the agent's integrator and wait until it has converged (criterion above);
/// returns the time it took (s).
fn converge(agent: ?, opts: ?) -> ?;

/// Release the agents one by one: release, integrator on until converged, freeze it, next.
/// Returns the convergence times.
fn sequential(agents: ?, opts: ?) -> ?;

/// Release all agents at once with integrator values `warm` (#{ name: #{alpha, beta} } or
/// #{ name: [alpha, beta] }), held (frozen) from the start; settle for `settle_s`.
fn simultaneous(agents: ?, warm: ?, opts: ?) -> ?;

/// Release one agent and let it settle for `settle_s` (default 2 s).
fn single(agent: ?, opts: ?) -> ?;
