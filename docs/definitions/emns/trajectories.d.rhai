module "emns/trajectories";

//! Setpoint schedules for agents (evaluated natively at the control rate).
//! Angles in rad (use deg()), frequencies in Hz, durations in s.
//!
//! ```rhai
//! import "emns/trajectories" as traj;
//! rig().agent("left").track(traj::circle(#{ amplitude: deg(3.0), freq_hz: 0.25 }));
//! rig().agent("right").track(traj::circle(#{ amplitude: deg(3.0), freq_hz: 0.5, direction: "cw" }));
//! ```

/// Circle of `amplitude` at `freq_hz`, `direction` "ccw" (default) or "cw", `phase` (rad),
/// optional centre `center_alpha`, `center_beta`.
fn circle(opts: ?) -> ?;

/// Hold fixed angles.
fn hold(alpha: ?, beta: ?) -> ?;

/// Lissajous `amp_alpha`, `amp_beta`, `freq_alpha_hz`, `freq_beta_hz`, `phase`.
fn lissajous(opts: ?) -> ?;

/// Linear ramp over `duration_s`, then hold.
fn ramp(opts: ?) -> ?;

/// Segments `[[trajectory, duration_s], …]`; the last one continues.
fn sequence(segments: ?) -> ?;

/// Step from #{from_alpha, from_beta} to #{to_alpha, to_beta} at `at_s`.
fn step(opts: ?) -> ?;
