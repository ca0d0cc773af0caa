//! The metrics-only twin of `sim run SCENARIO --out DIR`: the same run and the same
//! `metrics.json`, CSV traces and plots, but no `run.mcap` (no recorder). Timing both whole
//! processes side by side (e.g. `/usr/bin/time -v`) gives the recording's share of the run's
//! CPU time (issue 16, item 5):
//!
//! ```text
//! cargo build --release -p sim --bin sim --example metrics_only
//! /usr/bin/time -v target/release/sim run fig4_5 --out /tmp/a --quiet
//! /usr/bin/time -v target/release/examples/metrics_only fig4_5 /tmp/b
//! ```

use std::path::PathBuf;
use std::process::ExitCode;

use sim::scenario::Scenario;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [name, dir] = args.as_slice() else {
        eprintln!("usage: metrics_only SCENARIO OUT_DIR (a built-in name or a scenario TOML file)");
        return ExitCode::from(2);
    };
    let sc = match Scenario::load(name) {
        Ok(sc) => sc,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let seed = sc.seed;
    let written = sim::experiments::run(&sc, seed, &mut |_| {})
        .and_then(|res| res.write(&PathBuf::from(dir)).map(|f| (res, f)));
    match written {
        Ok((res, files)) => {
            print!("{}", res.summary());
            println!("  {} files in {dir} (no run.mcap)", files.len());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
