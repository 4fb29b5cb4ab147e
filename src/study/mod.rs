//! Studies that compose the simulated rig, allocation and runtime (ARCHITECTURE §2 `study`):
//! the allocation calculator of `emns allocate` and Python ([`allocate`]),
//! headless closed-loop runs with a judged outcome ([`simrun`]) and `emns simulate`'s run with
//! its outputs ([`simulate`]), the LQR weight study
//! ([`weights`]), the numbers of the paper reproduction report ([`reproduce`]) and the
//! studies of `emns sweep`: plans ([`plan`]), runs ([`sweep`]), their table ([`table`]) and
//! their cells over two axes ([`heatmap`]);
//! feasibility-margin maps and their shards ([`workspace_map`]); the benchmarks of `emns
//! bench` ([`bench`], [`bench_rt`]). Contains no physics of its own.

pub mod allocate;
pub mod bench;
pub mod bench_rt;
pub mod heatmap;
pub mod plan;
pub mod report;
pub mod reproduce;
pub mod simrun;
pub mod simulate;
pub mod sweep;
pub mod table;
pub mod weights;
pub mod workspace_map;
