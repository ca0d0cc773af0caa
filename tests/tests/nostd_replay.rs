//! One numeric policy: the firmware compiled without `std` (tools/nostd-replay, its own
//! workspace) and the firmware of this workspace (std on everywhere, as inside the simulator)
//! compute the same bits for the scripted reference run of `testkit::reference`.

use std::path::Path;
use std::process::Command;

/// Builds and runs tools/nostd-replay (debug profile, its own target folder), returns its
/// output line `<digest hex> <records>`.
fn nostd_digest() -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let manifest = root.join("tools/nostd-replay/Cargo.toml");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    let out = Command::new(cargo)
        .args(["run", "--quiet", "--locked", "--manifest-path"])
        .arg(&manifest)
        .env("CARGO_TARGET_DIR", root.join("tools/nostd-replay/target"))
        .env_remove("CARGO_BUILD_BUILD_DIR")
        .env_remove("RUSTFLAGS")
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "nostd-replay failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).trim().to_owned()
}

#[test]
fn the_no_std_build_computes_the_same_state_records_as_the_std_build() {
    let std_digest = testkit::reference::run().expect("the script runs");
    let hex: String = std_digest.hex().iter().map(|&b| char::from(b)).collect();
    let here = format!("{hex} {}", std_digest.records());
    assert_eq!(std_digest.records(), testkit::reference::RECORDS);
    assert_eq!(nostd_digest(), here, "no_std digest vs std digest");
}
