//! Control: ZOH discretisation (in plant::linear), DARE/LQR design, the LQRI controller and
//! its delay compensation (the state predictor).

pub mod dare;
pub mod design;
pub mod lqri;
pub mod predictor;
