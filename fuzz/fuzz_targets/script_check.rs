//! Fuzz target `script_check`: the contract is [`emns_fuzz::script_check`] (fuzz/src/contracts.rs).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| emns_fuzz::script_check(data));
