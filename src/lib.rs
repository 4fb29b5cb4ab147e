//! emns: script experiments for electromagnetic navigation systems and run them on a
//! native control and current-allocation runtime.
//!
//! The floors, lowest first; a floor imports only floors below it, and the few arrows
//! between rooms of one floor are named in `docs/ARCHITECTURE.md` §2:
//!
//! | floor | modules | role |
//! |---|---|---|
//! | 0 | [`bundled`] | the files inside the binary; the one way loaders read a file |
//! | 1 | [`magnetics`] | MPEM field model, `A(p)`, point dipoles, calibration loading |
//! | 2 | [`plant`] | agent parameters, kinematics, linearised plane models |
//! | 3 | [`control`] | ZOH, DARE/LQR, the LQRI controller |
//! | 4 | [`allocation`] | torques/forces/fields → coil currents, saturation, feasibility |
//! | 5 | [`config`] | where files are found, systems/agents/setups by name, the setup |
//! | 6 | [`sim`] | the simulated rig (nonlinear dynamics under the true calibration) |
//! | 7 | [`runtime`] | the tick, backends, safety, preflight, telemetry |
//! | 8 | [`hw`], [`record`], [`tui`] | backends that leave the process, recordings, live view |
//! | 9 | [`script`] | the Rhai experiment language and its host API |
//! | 10 | [`study`], [`figure`] | paper reproduction, sweeps, weight study; PNG figures of recordings and maps |
//! | 11 | [`cli`] | the `emns` command: arguments, library calls, printing |

// Index loops mirror the matrix formulas of the paper; iterator chains would hide them.
#![allow(clippy::needless_range_loop)]
// Strategy blocks take the task, shapes, row offset and three output buffers by design
// (no allocation on the tick path); bundling them would only add a struct.
#![allow(clippy::too_many_arguments)]

pub mod allocation;
pub mod bundled;
pub mod cli;
pub mod config;
pub mod control;
pub mod figure;
pub mod hw;
pub mod magnetics;
pub mod plant;
pub mod record;
pub mod runtime;
pub mod script;
pub mod sim;
pub mod study;
#[cfg(test)]
mod testing;
pub mod tui;
