//! Bounded runs of the fuzz targets (`testkit::fuzz`) on stable: the committed seed corpus
//! (`fuzz/corpus/<target>/`) plus deterministic pseudo-random byte strings (proptest). Long
//! runs: `cargo +nightly fuzz run lm628_ports` (see `fuzz/README.md`).

use proptest::prelude::*;

#[test]
fn lm628_ports_seed_corpus() {
    for input in testkit::corpus::seeds("lm628_ports") {
        testkit::fuzz::lm628_ports(&input);
    }
}

#[test]
fn adc_driver_seed_corpus() {
    for input in testkit::corpus::seeds("adc_driver") {
        testkit::fuzz::adc_driver(&input);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(0x1995_0611), ..ProptestConfig::default() })]

    #[test]
    fn lm628_ports_random(data in proptest::collection::vec(any::<u8>(), 0..512)) {
        testkit::fuzz::lm628_ports(&data);
    }

    #[test]
    fn adc_driver_random(data in proptest::collection::vec(any::<u8>(), 0..64)) {
        testkit::fuzz::adc_driver(&data);
    }
}
