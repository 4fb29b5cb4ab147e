//! emns: script experiments for electromagnetic navigation systems and run them on a
//! native control and current-allocation runtime. Layering (DESIGN §3): `magnetics` ←
//! `plant` ← `allocation` ← `cli`; a lower layer never imports a higher one.

// Index loops mirror the matrix formulas of the paper; iterator chains would hide them.
#![allow(clippy::needless_range_loop)]
// Strategy blocks take the task, shapes, row offset and three output buffers by design
// (no allocation on the tick path); bundling them would only add a struct.
#![allow(clippy::too_many_arguments)]

pub mod allocation;
pub mod cli;
pub mod control;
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
