//! Fuzz invariants of the scenario parser (test support, outside the library's surface):
//! arbitrary bytes give a typed error or a valid scenario, never a panic. Included by
//! `tests/fuzz_bounded.rs` (bounded runs, stable, CI) and by the cargo-fuzz target
//! `fuzz/fuzz_targets/scenario.rs` (long runs, nightly) with `#[path]`.

use sim::SimError;
use sim::scenario::Scenario;

/// Scenario text (lossy UTF-8): a typed error or a valid scenario, never a panic.
///
/// Invariants: an error names a line inside the text (`Parse`/`Invalid`) and says something;
/// a scenario has a finite positive duration, a controller period in its range, at least one
/// variant and every fault inside the run.
///
/// # Panics
/// When an invariant breaks.
pub fn scenario_text(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    let lines = text.lines().count().max(1) + 1;
    match Scenario::parse(&text, "fuzz.toml", "fuzz") {
        Ok(sc) => {
            assert!(sc.duration_s.is_finite() && sc.duration_s > 0.0);
            assert!((1e-5..=0.05).contains(&sc.controller_dt_s));
            assert!(!sc.variants.is_empty());
            assert!(
                sc.faults
                    .iter()
                    .all(|f| f.time_s >= 0.0 && f.time_s < sc.duration_s)
            );
        }
        Err(e) => {
            assert!(!e.to_string().is_empty());
            match e {
                SimError::Parse { line, .. } | SimError::Invalid { line, .. } => {
                    assert!((1..=lines).contains(&line), "line {line} of {lines}");
                }
                _ => {}
            }
        }
    }
}
