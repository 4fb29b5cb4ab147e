//! Magnetics: the MPEM field model (sources → field and gradient per ampere → `A(p)`),
//! point dipoles and dipole–dipole interaction, wrench maps `M(m)`, and the loaders of
//! MSRL MPEM YAML calibrations and of emns system files. Knows nothing about pendulums.

pub mod dipole;
pub mod error;
pub mod field_model;
pub mod folded;
pub mod mpem;
pub mod perturb;
pub mod system;
pub mod wrench;
pub mod yaml;

pub use error::CalibrationError;
pub use field_model::{ActuationMatrix, Coil, FieldModel};
pub use folded::FoldedField;
pub use mpem::{Family, FieldGradient, Source, MAX_COILS};
