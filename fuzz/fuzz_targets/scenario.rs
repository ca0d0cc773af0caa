#![no_main]
//! `cargo +nightly fuzz run scenario`: see `sim::fuzz::scenario_text` for the invariants.
libfuzzer_sys::fuzz_target!(|data: &[u8]| sim::fuzz::scenario_text(data));
