//! Control: ZOH discretisation (in plant::linear), DARE/LQR design, the LQRI controller and
//! its delay compensation (the state predictor), iterative learning control (the lifted
//! norm-optimal update of a learned feed-forward).

pub mod dare;
pub mod design;
pub mod ilc;
pub mod lqri;
pub mod predictor;
