//! Fuzz target `mcap_reader`: the contract is [`emns_fuzz::mcap_reader`] (fuzz/src/contracts.rs).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| emns_fuzz::mcap_reader(data));
