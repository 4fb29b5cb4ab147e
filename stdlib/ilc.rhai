//! Iterative learning control of a repeated trajectory: a feed-forward per agent and plane,
//! learned between trials from the recorded tracking error by the lifted, norm-optimal update
//! (computed natively on the script thread: `ilc_learner`, `learner.update`), while the agents
//! keep balancing and tracking on the feedback controller. A trial is one whole period of the
//! schedule run with one feed-forward; a new one takes effect at the next period's start.
//!
//! ```rhai
//! import "emns/ilc" as ilc;
//! import "emns/trajectories" as traj;
//! let agents = [rig().agent("left"), rig().agent("right")];
//! let circle = traj::circle(#{ amplitude: deg(1.0), freq_hz: 0.2 });
//! let res = ilc::learn(agents, circle, #{ period_s: 5.0, trials: 8 });
//! print(res.rms_alpha);                        // #{ left: [trial 0, 1, …], right: […] } (rad)
//! ilc::save(res, "circles-1deg");              // keyed by setup and calibration hash
//! ilc::replay(agents, circle, ilc::load("circles-1deg", false));
//! ```
//!
//! The update, per plane: `f ← Q (f + γ L e)`, `L = (GᵀG + ρ σ_max² I)⁻¹ Gᵀ`, with `G` the loop's
//! periodic response to the feed-forward (plane, drivers, delay, rates, integrator; derivation in
//! `control::ilc`). Options of `learn`: `period_s` (required: the schedule's period, a whole
//! number of ticks), `trials` (learning updates after the first trial, default 8), `gain` (γ,
//! default 1), `robustness` (ρ, default 1e-3), `q_cutoff_hz` (default 5 Hz; `()` none),
//! `warmup_periods` (periods run before the first trial, default 1: the schedule's start is a
//! transient that does not repeat),
//! `settle_periods` (periods run with a new feed-forward before its trial, default 1: the
//! lifted model is the loop's periodic steady state, and the change's transient — the
//! integrator's seconds — would be learned as if it repeated).
//!
//! Stop rules, per agent (its score is `√(rms_α² + rms_β²)` of a trial): **diverging** — a trial
//! over `diverging` (default 1.2) × the best so far: back to the best trial's feed-forward, no
//! more learning; **converged** — a trial improving on the one before by less than `converged`
//! (default 0.02, i.e. 2 %) of it: the best feed-forward stays, no more learning; **trials** —
//! the count is reached. `learn` returns `#{ period_s, trials, stop: #{ agent: rule },
//! rms_alpha: #{ agent: [per trial] }, rms_beta, best: #{ agent: trial }, agents: #{ agent:
//! #{ alpha, beta } } }` — `agents` the best feed-forwards, in force when it returns.

import "emns/util" as util;

/// A trial's score for the stop rules: `√(rms_α² + rms_β²)` (rad).
fn score(t) {
    sqrt(t.rms_alpha * t.rms_alpha + t.rms_beta * t.rms_beta)
}

/// Learn a feed-forward for `trajectory` on every agent of `agents` (options and stop rules
/// above); returns the learning record.
fn learn(agents, trajectory, opts) {
    if !("period_s" in opts) {
        throw "ilc::learn: give period_s, the trajectory's period in s (e.g. 5.0 for a 0.2-Hz circle)";
    }
    let period = opts.period_s;
    let trials = util::get(opts, "trials", 8);
    if type_of(trials) != "i64" {
        trials = trials.to_int();
    }
    let settle = util::get(opts, "settle_periods", 1);
    if type_of(settle) != "i64" {
        settle = settle.to_int();
    }
    let diverging = util::get(opts, "diverging", 1.2);
    let converged = util::get(opts, "converged", 0.02);
    let warmup = util::get(opts, "warmup_periods", 1);
    if type_of(warmup) != "i64" {
        warmup = warmup.to_int();
    }
    for a in agents {
        a.track_periodic(trajectory, period);
        // no feed-forward yet; the first trial after the schedule's start
        a.set_feedforward(#{ alpha: [], beta: [] }, warmup);
    }
    let learners = [];
    let rec = #{ period_s: period, trials: 0, stop: #{}, rms_alpha: #{}, rms_beta: #{}, best: #{}, agents: #{} };
    let ff = [];
    let best_score = [];
    let last_score = [];
    let learning = [];
    for a in agents {
        learners.push(ilc_learner(a, opts));
        ff.push(#{ alpha: [], beta: [] });
        best_score.push(1e300);
        last_score.push(1e300);
        learning.push(true);
        rec.rms_alpha[a.name] = [];
        rec.rms_beta[a.name] = [];
        rec.best[a.name] = 0;
        rec.agents[a.name] = #{ alpha: [], beta: [] };
    }
    for j in 0..=trials {
        rec.trials = j;
        let any = false;
        for i in 0..agents.len() {
            let a = agents[i];
            let t = a.trial();
            rec.rms_alpha[a.name].push(t.rms_alpha);
            rec.rms_beta[a.name].push(t.rms_beta);
            if !learning[i] {
                continue;
            }
            let s = score(t);
            if s < best_score[i] {
                best_score[i] = s;
                rec.best[a.name] = j;
                rec.agents[a.name] = ff[i];
            }
            if s > diverging * best_score[i] {
                rec.stop[a.name] = "diverging";
                learning[i] = false;
                a.set_feedforward(rec.agents[a.name]);
                continue;
            }
            if j > 0 && s > (1.0 - converged) * last_score[i] {
                rec.stop[a.name] = "converged";
                learning[i] = false;
                a.set_feedforward(rec.agents[a.name]);
                continue;
            }
            last_score[i] = s;
            if j == trials {
                rec.stop[a.name] = "trials";
                learning[i] = false;
                a.set_feedforward(rec.agents[a.name]);
                continue;
            }
            ff[i] = learners[i].update(ff[i], t);
            a.set_feedforward(ff[i], settle);
            any = true;
        }
        if !any {
            break;
        }
    }
    rec
}

/// Save the best feed-forwards of a learning record (or a loaded one) under `name`; returns
/// the file written.
fn save(rec, name) {
    let notes = "";
    if "trials" in rec {
        notes = `learned in ${rec.trials} trials; stop: ${rec.stop}; best trial: ${rec.best}`;
    }
    ilc_save(name, #{ period_s: rec.period_s, agents: rec.agents }, notes)
}

/// Load a learned feed-forward (refused from another setup or calibration unless `force`).
fn load(name, force) {
    ilc_load(name, force)
}

/// Track `trajectory` with a learned feed-forward (from `learn` or `load`) on `agents`: it is
/// in force from the first period; returns each agent's trial of the third period (the first two
/// settle the schedule's start and the integrator with the new feed-forward) as #{ agent: trial }.
fn replay(agents, trajectory, learned) {
    let out = #{};
    for a in agents {
        a.track_periodic(trajectory, learned.period_s);
        let ff = #{ alpha: [], beta: [] };
        if a.name in learned.agents {
            ff = learned.agents[a.name];
        }
        a.set_feedforward(ff, 2);
    }
    for a in agents {
        out[a.name] = a.trial();
    }
    out
}
