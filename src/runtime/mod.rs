//! Runtime: the tick loop (one code path on every backend), the `Backend` trait with the
//! simulated rig as its first implementation, the controller half of the tick, the safety
//! monitor, and the command set that is the only way into a running loop (`command`).
//! Never calls Rhai, never allocates or blocks in the tick.

pub mod backend;
pub mod command;
pub mod controller;
pub mod driver;
pub mod engine;
pub mod peaks;
pub mod phase;
pub mod plan;
pub mod preflight;
pub mod realtime;
pub mod safety;
pub mod sample;
pub mod telemetry;
pub mod thermal;
