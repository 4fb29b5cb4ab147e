//! Plant: agent (pendulum) geometry and kinematics. This issue provides the kinematics the
//! allocation needs; the pendulum parameters and linear models come with the closed loop.

pub mod kinematics;
