//! Studies that compose the simulated rig, allocation and runtime (DESIGN §3 `study`):
//! headless closed-loop runs with a judged outcome ([`simrun`]), the LQR weight study
//! ([`weights`]), the preflight-trust study ([`trust`]) and the paper reproduction report
//! ([`reproduce`]). Contains no physics of its own.

pub mod reproduce;
pub mod simrun;
pub mod trust;
pub mod weights;
