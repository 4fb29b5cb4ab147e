//! The simulated rig (ARCHITECTURE §6): nonlinear 3D multi-agent dynamics, magnetic wrench from
//! the true calibration at the actual coil currents, coil drivers, motion capture,
//! disturbances, moving bases and hand-held release; a guard against the calibration's
//! singular sources. Shares no code with the controller's
//! linear model.

pub mod dual;
pub mod dynamics;
pub mod rig;
pub mod singular;
