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

import "emns/util" as util;

/// Release one agent and let it settle for `settle_s` (default 2 s).
fn single(agent, opts) {
    agent.release();
    wait(util::get(opts, "settle_s", 2.0));
}

/// Enable the agent's integrator and wait until it has converged (criterion above);
/// returns the time it took (s).
fn converge(agent, opts) {
    let tol = util::get(opts, "tol", 2e-5);
    let max_s = util::get(opts, "integrator_s", 20.0);
    let min_s = util::get(opts, "min_s", 3.0);
    agent.integrator.enable();
    let t0 = rig().time();
    let prev = agent.integrator.value();
    loop {
        wait(1.0);
        let v = agent.integrator.value();
        let change = abs(v.alpha - prev.alpha) + abs(v.beta - prev.beta);
        prev = v;
        let elapsed = rig().time() - t0;
        if (elapsed >= min_s && change < tol) || elapsed >= max_s {
            return elapsed;
        }
    }
}

/// Release the agents one by one: release, integrator on until converged, freeze it, next.
/// Returns the convergence times.
fn sequential(agents, opts) {
    let times = [];
    for a in agents {
        a.release();
        wait(util::get(opts, "settle_s", 1.0));
        times.push(converge(a, opts));
        a.integrator.hold();
    }
    times
}

/// Release all agents at once with integrator values `warm` (#{ name: #{alpha, beta} } or
/// #{ name: [alpha, beta] }), held (frozen) from the start; settle for `settle_s`.
fn simultaneous(agents, warm, opts) {
    for a in agents {
        if a.name in warm {
            let w = warm[a.name];
            if type_of(w) == "array" { w = #{ alpha: w[0], beta: w[1] }; }
            a.integrator.set_value(w);
            a.integrator.hold();
        }
    }
    for a in agents { a.release(); }
    wait(util::get(opts, "settle_s", 2.0));
}
