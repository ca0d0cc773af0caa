#![no_main]
//! `cargo +nightly fuzz run scenario`: see `crates/sim/tests/support/scenario_fuzz.rs` for the
//! invariants (the same file the bounded CI runs include).
#[path = "../../crates/sim/tests/support/scenario_fuzz.rs"]
mod scenario_fuzz;
libfuzzer_sys::fuzz_target!(|data: &[u8]| scenario_fuzz::scenario_text(data));
