//! Prints `<digest hex> <records>` of the scripted reference run (`testkit::reference`) with
//! the firmware built without `std` in the core crates (see `Cargo.toml`):
//!
//! - `nostd-replay`: the script against the ideal plant on the emulated bus
//!   (`testkit::reference::run`);
//! - `nostd-replay --replay TRACE`: the script against a recorded bus trace instead of the
//!   plant (`testkit::reference::replay`: concatenated segments in the byte layout of
//!   `docs/bus-trace.md`, as `testkit::reference::record` writes them) — no plant, no devices.
//!
//! Exit 1 with the reason if the script fails or the firmware leaves the trace; exit 2 for a
//! bad command line or an unreadable trace.

use std::process::ExitCode;

use hal_isreg::trace::BusAccess;
use testkit::reference::{self, SEGMENT_CAPACITY};

fn print(r: Result<firmware::StateDigest, reference::ReferenceError>) -> ExitCode {
    match r {
        Ok(d) => {
            let hex: String = d.hex().iter().map(|&b| char::from(b)).collect();
            println!("{hex} {}", d.records());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("nostd-replay: {e}");
            ExitCode::FAILURE
        }
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.as_slice() {
        [] => print(reference::run()),
        [flag, path] if flag == "--replay" => match std::fs::read(path) {
            Ok(trace) => {
                let mut buf = vec![BusAccess::default(); SEGMENT_CAPACITY];
                print(reference::replay(&trace, &mut buf))
            }
            Err(e) => {
                eprintln!("nostd-replay: cannot read bus trace {path}: {e}");
                ExitCode::from(2)
            }
        },
        _ => {
            eprintln!("usage: nostd-replay [--replay TRACE]");
            ExitCode::from(2)
        }
    }
}
