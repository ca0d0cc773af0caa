#![no_main]
//! `cargo +nightly fuzz run firmware_commands`: see `testkit::fuzz::firmware_commands` for the invariants.
libfuzzer_sys::fuzz_target!(|data: &[u8]| testkit::fuzz::firmware_commands(data));
