//! Prints `<digest hex> <records>` of `testkit::reference::run()` built without `std` in the
//! core crates (see `Cargo.toml`); exit 1 with the reason if the script fails.

use std::process::ExitCode;

fn main() -> ExitCode {
    match testkit::reference::run() {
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
