module "emns/ilc";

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

/// Learn a feed-forward for `trajectory` on every agent of `agents` (options and stop rules
/// above); returns the learning record.
fn learn(agents: ?, trajectory: ?, opts: ?) -> ?;

/// Load a learned feed-forward (refused from another setup or calibration unless `force`).
fn load(name: ?, force: ?) -> ?;

/// Track `trajectory` with a learned feed-forward (from `learn` or `load`) on `agents`: it is
/// in force from the first period; returns each agent's trial of the third period (the first two
/// settle the schedule's start and the integrator with the new feed-forward) as #{ agent: trial }.
fn replay(agents: ?, trajectory: ?, learned: ?) -> ?;

/// Save the best feed-forwards of a learning record (or a loaded one) under `name`; returns
/// the file written.
fn save(rec: ?, name: ?) -> ?;

/// A trial's score for the stop rules: `√(rms_α² + rms_β²)` (rad).
fn score(t: ?) -> ?;
