//! Fuzz target `allocate_json`: the contract is [`emns_fuzz::allocate_json`] (fuzz/src/contracts.rs).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| emns_fuzz::allocate_json(data));
