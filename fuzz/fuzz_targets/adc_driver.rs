#![no_main]
//! `cargo +nightly fuzz run adc_driver`: see `hal_isreg::fuzz::adc_driver` for the invariants.
libfuzzer_sys::fuzz_target!(|data: &[u8]| hal_isreg::fuzz::adc_driver(data));
