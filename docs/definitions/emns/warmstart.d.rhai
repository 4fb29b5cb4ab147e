module "emns/warmstart";

//! Integrator warm starts stored in the stores folder (`emns paths`), warmstart-<name>.toml, with date, setup
//! and calibration hash; loading a warm start recorded on another setup or calibration is
//! refused unless `force` is true.
//!
//! ```rhai
//! import "emns/warmstart" as warmstart;
//! let left = rig().agent("left");
//! let right = rig().agent("right");
//! warmstart::save([left, right], "octomag-2x3d");
//! let warm = warmstart::load("octomag-2x3d", false);   // #{ left: [a, b], right: [a, b] }
//! ```

/// Load a warm start (see `release::simultaneous`).
fn load(name: ?, force: ?) -> ?;

/// Store the agents' integrator values under `name`; returns the file path.
fn save(agents: ?, name: ?) -> ?;
