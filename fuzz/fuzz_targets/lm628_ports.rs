#![no_main]
//! `cargo +nightly fuzz run lm628_ports`: see `testkit::fuzz::lm628_ports` for the invariants.
libfuzzer_sys::fuzz_target!(|data: &[u8]| testkit::fuzz::lm628_ports(data));
