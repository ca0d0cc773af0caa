//! `sim`: the IRb 6 twin's simulator CLI.
//!
//! Exit codes: 0 success, 1 the run failed (simulation or output error), 2 bad usage or an
//! invalid scenario (clap uses 2 for usage errors too).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use sim::SimError;
use sim::scenario::{BUILTIN, DEFAULT_SCENARIO, Scenario};

/// The ASEA IRb 6 digital twin: runs the thesis's experiments and writes metrics, traces and
/// plots. Without a command it runs the default scenario (`fig5_4`: the firmware against the
/// emulated PC and the full plant) into `out/fig5_4/`.
#[derive(Parser)]
#[command(name = "sim", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// List the built-in scenarios.
    List,
    /// Run a scenario (a built-in name or a TOML file) and write its outputs.
    Run {
        /// Built-in scenario name (see `sim list`) or a path to a scenario TOML file.
        scenario: String,
        /// Output folder (default: `out/<scenario>/`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Seed of the noise streams (default: the scenario's `seed`, else 1).
        #[arg(long)]
        seed: Option<u64>,
        /// Do not draw a progress bar.
        #[arg(long)]
        quiet: bool,
    },
}

fn run(
    name: &str,
    out: Option<PathBuf>,
    seed: Option<u64>,
    quiet: bool,
) -> Result<(), (SimError, u8)> {
    let sc = Scenario::load(name).map_err(|e| (e, 2))?;
    let seed = seed.unwrap_or(sc.seed);
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(1000)
    };
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {percent:>3}% {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_message(sc.name.clone());
    let t0 = std::time::Instant::now();
    let res = sim::run::run(&sc, seed, &mut |f| bar.set_position((f * 1000.0) as u64))
        .map_err(|e| (e, 1))?;
    bar.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&sc.name));
    let files = res.write(&dir).map_err(|e| (e, 1))?;
    print!("{}", res.summary());
    let sim_s = sc.duration_s * sc.variants.len() as f64;
    println!(
        "  simulated {sim_s:.1} s in {wall:.3} s ({:.0}× real time); {} files in {}",
        sim_s / wall.max(1e-9),
        files.len(),
        dir.display()
    );
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None => run(DEFAULT_SCENARIO, None, None, false),
        Some(Command::List) => {
            for (name, text) in BUILTIN {
                let title = Scenario::parse(text, name, name)
                    .map_or_else(|e| format!("(invalid: {e})"), |s| s.title);
                println!("{name:10} {title}");
            }
            Ok(())
        }
        Some(Command::Run {
            scenario,
            out,
            seed,
            quiet,
        }) => run(&scenario, out, seed, quiet),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err((e, code)) => {
            eprintln!("sim: error: {e}");
            ExitCode::from(code)
        }
    }
}
