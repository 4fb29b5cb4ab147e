//! Studies that compose the simulated rig, allocation and runtime (DESIGN §3 `study`):
//! headless closed-loop runs with a judged outcome ([`simrun`]), the LQR weight study
//! ([`weights`]) and the numbers of the paper reproduction report ([`reproduce`]).
//! Contains no physics of its own.

pub mod reproduce;
pub mod simrun;
pub mod weights;
