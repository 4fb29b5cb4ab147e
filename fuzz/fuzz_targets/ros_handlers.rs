//! Fuzz target `ros_handlers`: the contract is [`emns_fuzz::ros_handlers`] (fuzz/src/contracts.rs).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| emns_fuzz::ros_handlers(data));
