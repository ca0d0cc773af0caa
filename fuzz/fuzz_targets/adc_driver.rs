#![no_main]
//! `cargo +nightly fuzz run adc_driver`: see `testkit::fuzz::adc_driver` for the invariants.
libfuzzer_sys::fuzz_target!(|data: &[u8]| testkit::fuzz::adc_driver(data));
