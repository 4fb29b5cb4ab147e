//! Control: ZOH discretisation (in plant::linear), DARE/LQR design, and the LQRI controller.

pub mod dare;
pub mod design;
pub mod lqri;
