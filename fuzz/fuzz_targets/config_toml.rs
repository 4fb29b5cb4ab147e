//! Fuzz target `config_toml`: the contract is [`emns_fuzz::config_toml`] (fuzz/src/contracts.rs).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| emns_fuzz::config_toml(data));
