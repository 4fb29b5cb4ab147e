//! Fuzz target `udp_decode`: the contract is [`emns_fuzz::udp_decode`] (fuzz/src/contracts.rs).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| emns_fuzz::udp_decode(data));
