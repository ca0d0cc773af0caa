#![no_main]
//! `cargo +nightly fuzz run firmware_commands`: see `sim::fuzz::firmware_commands`.
libfuzzer_sys::fuzz_target!(|data: &[u8]| sim::fuzz::firmware_commands(data));
