//! Bounded runs of the fuzz targets (`support/scenario_fuzz.rs`, `testkit::fuzz`) on stable: the committed seed corpus
//! (`fuzz/corpus/<target>/`), mutated built-in scenarios and deterministic pseudo-random
//! command streams (proptest). Long runs: `cargo +nightly fuzz run scenario` /
//! `firmware_commands` (see `fuzz/README.md`).

#[path = "support/scenario_fuzz.rs"]
mod scenario_fuzz;

use proptest::prelude::*;
use sim::scenario::BUILTIN;

#[test]
fn scenario_seed_corpus_and_every_builtin() {
    for input in testkit::corpus::seeds("scenario") {
        scenario_fuzz::scenario_text(&input);
    }
    for (_, text) in BUILTIN {
        scenario_fuzz::scenario_text(text.as_bytes());
        assert!(sim::scenario::Scenario::parse(text, "b", "b").is_ok());
    }
}

#[test]
fn firmware_commands_seed_corpus() {
    for input in testkit::corpus::seeds("firmware_commands") {
        testkit::fuzz::firmware_commands(&input);
    }
}

const TOKENS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "0",
    "-0.0",
    "1e-320",
    "\"x\"",
    "[]",
    "{}",
    "[1.0, 2.0]",
    "true",
    "-1",
    "99999999999999999999",
    "[[faults]]",
    "=",
    "\"sensor_spike\"",
];

const KINDS: &[&str] = &[
    "sensor_nan",
    "sensor_spike",
    "joint_blocked",
    "cycle_overrun",
    "stiffness_change",
    "setpoint_out_of_range",
    "nope",
    "",
];

/// A mutation of a built-in scenario text.
fn mutate(text: &str, op: u8, pos: usize, tok: usize, kind: usize, x: f64) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let i = pos % lines.len().max(1);
    let mut out: Vec<String> = lines.iter().map(|s| (*s).to_owned()).collect();
    match op % 6 {
        0 => {
            // replace the value of a `key = value` line
            if let Some((k, _)) = out[i].split_once('=') {
                out[i] = format!("{k}= {}", TOKENS[tok % TOKENS.len()]);
            }
        }
        1 => {
            out.remove(i);
        }
        2 => {
            let l = out[i].clone();
            out.insert(i, l);
        }
        3 => {
            let s = out.join("\n");
            let cut = pos.wrapping_mul(7) % s.len().max(1);
            let cut = (0..=cut)
                .rev()
                .find(|&c| s.is_char_boundary(c))
                .unwrap_or(0);
            return s[..cut].to_owned();
        }
        4 => out.insert(i, TOKENS[tok % TOKENS.len()].to_owned()),
        _ => out.push(format!(
            "[[faults]]\ntime_s = {x}\nkind = \"{}\"\nmotor = {}\nchannel = {}\n",
            KINDS[kind % KINDS.len()],
            (tok % 9) as i64 - 3,
            pos % 6
        )),
    }
    out.join("\n")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(0x1995_0611), ..ProptestConfig::default() })]

    #[test]
    fn mutated_scenarios_parse_or_fail_typed(
        which in 0..BUILTIN.len(),
        ops in proptest::collection::vec((any::<u8>(), any::<usize>(), any::<usize>(), any::<usize>(), -10.0..700.0f64), 1..4),
    ) {
        let mut text = BUILTIN[which].1.to_owned();
        for (op, pos, tok, kind, x) in ops {
            text = mutate(&text, op, pos, tok, kind, x);
        }
        scenario_fuzz::scenario_text(text.as_bytes());
    }

    #[test]
    fn random_bytes_are_not_a_scenario_but_no_panic(data in proptest::collection::vec(any::<u8>(), 0..256)) {
        scenario_fuzz::scenario_text(&data);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(0x1995_0611), ..ProptestConfig::default() })]

    #[test]
    fn random_commands_are_applied_or_rejected_and_nothing_is_nan(
        data in proptest::collection::vec(any::<u8>(), 0..400),
    ) {
        testkit::fuzz::firmware_commands(&data);
    }
}
