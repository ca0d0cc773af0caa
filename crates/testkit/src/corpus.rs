//! The committed fuzz seed corpora (`fuzz/corpus/<target>/`), for the bounded runs on stable.

use std::path::PathBuf;

/// The repository's `fuzz/corpus` folder.
#[must_use]
pub fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus")
}

/// Every input of `target`'s seed corpus, sorted (deterministic order).
///
/// # Panics
/// If the folder is missing, empty or unreadable: a bounded run must never pass vacuously.
#[must_use]
pub fn seeds(target: &str) -> Vec<Vec<u8>> {
    let dir = dir().join(target);
    let mut v: Vec<Vec<u8>> = std::fs::read_dir(&dir)
        .map(|d| {
            d.flatten()
                .map(|e| {
                    std::fs::read(e.path())
                        .unwrap_or_else(|err| panic!("{}: {err}", e.path().display()))
                })
                .collect()
        })
        .unwrap_or_default();
    assert!(!v.is_empty(), "seed corpus {} is empty", dir.display());
    v.sort();
    v
}
