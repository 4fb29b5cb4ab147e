//! Fuzz target `host_api`: the contract is [`emns_fuzz::host_api`] (fuzz/src/contracts.rs).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| emns_fuzz::host_api(data));
