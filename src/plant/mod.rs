//! Plant: agent (pendulum) parameters, kinematics, and the linearised decoupled models.

pub mod agent;
pub mod kinematics;
pub mod linear;
