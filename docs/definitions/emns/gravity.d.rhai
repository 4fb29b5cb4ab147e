module "emns/gravity";

//! Gravity-offset calibration (reference/pendulum-notes.md §10): while the pendulums balance,
//! the true pendulum angle averages zero, so the mean measured pendulum angle per plane is
//! the tilt of the motion-capture frame. Store it and subtract it from both angles of the
//! plane (`agent.set_gravity_offset`).
//!
//! ```rhai
//! // setup: octomag-1x3d
//! import "emns/gravity" as gravity;
//! let a = rig().agent("a");
//! a.release();
//! let est = gravity::calibrate([a], #{ duration_s: 5.0 });  // #{ a: [φ, θ] }
//! gravity::save(est, "octomag-1x3d");
//! gravity::apply([a], est);
//! ```

/// Subtract the estimated offsets from the agents' measured angles from now on.
fn apply(agents: ?, est: ?) -> ?;

/// Average the measured pendulum angles of balancing agents over `duration_s` (default
/// 20 s, after `settle_s` = 2 s); returns #{ name: [φ_mean, θ_mean] } (rad).
fn calibrate(agents: ?, opts: ?) -> ?;

/// Load a stored estimate (refused for another setup/calibration unless `force`).
fn load(name: ?, force: ?) -> ?;

/// Store the estimate under `name`.
fn save(est: ?, name: ?) -> ?;
