//! Bounded runs of the fuzz targets (`hal_isreg::fuzz`) on stable: the committed seed corpus
//! (`fuzz/corpus/<target>/`) plus deterministic pseudo-random byte strings (proptest). Long
//! runs: `cargo +nightly fuzz run lm628_ports` (see `fuzz/README.md`).

use proptest::prelude::*;

fn corpus(target: &str) -> Vec<Vec<u8>> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/corpus")
        .join(target);
    let mut v: Vec<Vec<u8>> = std::fs::read_dir(&dir)
        .map(|d| {
            d.flatten()
                .map(|e| std::fs::read(e.path()).unwrap())
                .collect()
        })
        .unwrap_or_default();
    assert!(!v.is_empty(), "seed corpus {} is empty", dir.display());
    v.sort();
    v
}

#[test]
fn lm628_ports_seed_corpus() {
    for input in corpus("lm628_ports") {
        hal_isreg::fuzz::lm628_ports(&input);
    }
}

#[test]
fn adc_driver_seed_corpus() {
    for input in corpus("adc_driver") {
        hal_isreg::fuzz::adc_driver(&input);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(0x1995_0611), ..ProptestConfig::default() })]

    #[test]
    fn lm628_ports_random(data in proptest::collection::vec(any::<u8>(), 0..512)) {
        hal_isreg::fuzz::lm628_ports(&data);
    }

    #[test]
    fn adc_driver_random(data in proptest::collection::vec(any::<u8>(), 0..64)) {
        hal_isreg::fuzz::adc_driver(&data);
    }
}
