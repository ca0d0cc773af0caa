#![no_main]
//! `cargo +nightly fuzz run lm628_ports`: see `hal_isreg::fuzz::lm628_ports` for the invariants.
libfuzzer_sys::fuzz_target!(|data: &[u8]| hal_isreg::fuzz::lm628_ports(data));
