//! The configuration floor (below `sim`, `hw`, `script` and `study`): where files are found
//! (`paths`: flag > environment > checkout > bundled), systems, agents and setups resolved by
//! name (`discovery`), the setup a run is built on (`setup`) and its two field models
//! (`models`). It loads and validates;
//! it never runs anything.

pub mod discovery;
pub mod models;
pub mod paths;
pub mod setup;
