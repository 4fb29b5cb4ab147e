//! Fuzz target `mpem_yaml`: the contract is [`emns_fuzz::mpem_yaml`] (fuzz/src/contracts.rs).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| emns_fuzz::mpem_yaml(data));
