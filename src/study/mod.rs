//! Studies that compose the simulated rig, allocation and runtime (DESIGN §3 `study`):
//! headless closed-loop runs with a judged outcome ([`simrun`]) and the LQR weight study
//! ([`weights`]). Contains no physics of its own.

pub mod simrun;
pub mod weights;
