//! emns: script experiments for electromagnetic navigation systems and run them on a
//! native control and current-allocation runtime. Layering (DESIGN §3): `magnetics` ←
//! `plant` ← `allocation` ← `cli`; a lower layer never imports a higher one.

pub mod allocation;
pub mod magnetics;
pub mod plant;
