//! One numeric policy: the firmware compiled without `std` (tools/nostd-replay, its own
//! workspace) and the firmware of this workspace (std on everywhere, as inside the simulator)
//! compute the same bits for the scripted reference run of `testkit::reference` — against the
//! ideal plant, and replayed from a bus trace that the std build recorded (no plant: every
//! read served from the trace, every write checked against it).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use hal_isreg::trace::{BusAccess, encode_access};
use testkit::reference::{self, SEGMENT_CAPACITY};

/// Builds and runs tools/nostd-replay (debug profile, its own target folder) with `args`.
fn nostd_replay(args: &[&std::ffi::OsStr]) -> Output {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let manifest = root.join("tools/nostd-replay/Cargo.toml");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    Command::new(cargo)
        .args(["run", "--quiet", "--locked", "--manifest-path"])
        .arg(&manifest)
        .arg("--")
        .args(args)
        .env("CARGO_TARGET_DIR", root.join("tools/nostd-replay/target"))
        .env_remove("CARGO_BUILD_BUILD_DIR")
        .env_remove("RUSTFLAGS")
        .output()
        .expect("cargo runs")
}

/// The binary's output line `<digest hex> <records>`, asserting it succeeded.
fn nostd_digest(args: &[&std::ffi::OsStr]) -> String {
    let out = nostd_replay(args);
    assert!(
        out.status.success(),
        "nostd-replay failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).trim().to_owned()
}

fn line(d: &firmware::StateDigest) -> String {
    let hex: String = d.hex().iter().map(|&b| char::from(b)).collect();
    format!("{hex} {}", d.records())
}

/// The reference script's bus trace as the std build records it against the ideal plant
/// (concatenated segments, the byte layout of docs/bus-trace.md), with the run's digest.
fn recorded_trace() -> (Vec<u8>, firmware::StateDigest) {
    let mut log = vec![BusAccess::default(); SEGMENT_CAPACITY];
    let mut bytes = Vec::new();
    let digest = reference::record(&mut log, &mut |h, accesses| {
        bytes.extend_from_slice(&h.encode());
        for a in accesses {
            bytes.extend_from_slice(&encode_access(a));
        }
    })
    .expect("the script records");
    (bytes, digest)
}

fn write_trace(name: &str, bytes: &[u8]) -> PathBuf {
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::write(&path, bytes).expect("the trace is written");
    path
}

#[test]
fn the_no_std_build_computes_the_same_state_records_as_the_std_build() {
    let std_digest = reference::run().expect("the script runs");
    assert_eq!(std_digest.records(), reference::RECORDS);
    assert_eq!(nostd_digest(&[]), line(&std_digest), "no_std vs std digest");
}

#[test]
fn the_no_std_build_replays_the_std_builds_bus_trace_to_the_same_digest() {
    let (trace, recorded) = recorded_trace();
    assert_eq!(
        recorded,
        reference::run().unwrap(),
        "recording the bus changes nothing in the run"
    );
    let mut buf = vec![BusAccess::default(); SEGMENT_CAPACITY];
    let replayed = reference::replay(&trace, &mut buf).expect("the std build replays its trace");
    assert_eq!(replayed, recorded, "std replay of the trace vs the run");
    let path = write_trace("reference.trace", &trace);
    let nostd = nostd_digest(&["--replay".as_ref(), path.as_os_str()]);
    assert_eq!(
        nostd,
        line(&recorded),
        "no_std replay of the std build's trace"
    );
}

#[test]
fn the_no_std_replay_reports_a_changed_write_with_its_segment() {
    let (mut trace, _) = recorded_trace();
    // the first access of the last segment (a 1-DOF force-control cycle) is changed into a
    // write of another value than the firmware writes
    let (offset, segment) = last_segment(&trace);
    trace[offset + 20 + 2] = 1; // direction: write
    trace[offset + 20 + 3] ^= 0x5A;
    let path = write_trace("reference-changed.trace", &trace);
    let out = nostd_replay(&["--replay".as_ref(), path.as_os_str()]);
    assert_eq!(out.status.code(), Some(1), "a divergence exits 1");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&format!("segment {segment}: access 0: expected")),
        "{err}"
    );
}

/// Byte offset and number of the trace's last segment.
fn last_segment(trace: &[u8]) -> (usize, u32) {
    let (mut offset, mut segment) = (0, 0);
    loop {
        let (h, _) = hal_isreg::trace::decode_segment(&trace[offset..]).unwrap();
        let next = offset + 20 + 8 * h.count as usize;
        if next == trace.len() {
            return (offset, segment);
        }
        offset = next;
        segment += 1;
    }
}

#[test]
fn a_short_an_overlong_or_an_empty_trace_is_refused_with_where() {
    use testkit::drive::DriveError;
    use testkit::reference::ReferenceError;
    let (trace, _) = recorded_trace();
    let mut buf = vec![BusAccess::default(); SEGMENT_CAPACITY];
    let (last, _) = last_segment(&trace);
    let e = reference::replay(&trace[..trace.len() - 8], &mut buf).unwrap_err();
    assert!(
        matches!(e, ReferenceError::Drive(DriveError::Trace { offset, .. }) if offset == last),
        "{e}"
    );
    let mut longer = trace.clone();
    longer.extend_from_slice(&trace[last..]);
    let e = reference::replay(&longer, &mut buf).unwrap_err();
    assert_eq!(
        e,
        ReferenceError::Drive(DriveError::TrailingBytes {
            offset: trace.len()
        })
    );
    let e = reference::replay(&[], &mut buf).unwrap_err();
    assert_eq!(
        e,
        ReferenceError::Drive(DriveError::TraceEnded { segments: 0 })
    );
    assert_eq!(e.to_string(), "the trace ended after 0 segments");
}
