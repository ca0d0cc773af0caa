//! The `sim` command line: one file per command, each a thin front over the library (the
//! binary `src/main.rs` only calls [`main`]).
//!
//! | command | file | runs |
//! |---|---|---|
//! | `sim [run] SCENARIO` | `run.rs` | `crate::outputs::run_to_dir_with` (`run_to_dir_unrecorded` with `--no-record`) with the live observers |
//! | `sim list`, `sim urdf` | `mod.rs` | the built-in scenarios, `twin::urdf::urdf` |
//! | `sim sweep` | `sweep.rs` | `crate::studies::sweep` |
//! | `sim report` | `report.rs` | `crate::studies::report` |
//! | `sim monitor` | `monitor.rs` | `crate::live::LiveSubscriber` |
//! | `sim command` | `command.rs` | `crate::live::CommandClient` |
//! | `sim identify` | `identify.rs` | `crate::studies::identify` |
//! | `sim faults` | `run.rs` | `crate::studies::faults::run_cli` |
//! | `sim replay` | `replay.rs` | `crate::replay` |
//!
//! Exit codes: 0 success, 1 the run failed (simulation or output error), 2 bad usage or an
//! invalid scenario (clap uses 2 for usage errors too), 3 `sim command`: the run rejected the
//! command (the reason is printed).
//!
//! A new command: a variant of `Command` here (its doc comment is its help text), a file
//! with its function, one arm in [`main`].

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::scenario::{BUILTIN, DEFAULT_SCENARIO, Scenario};

mod args;
mod command;
mod identify;
mod monitor;
mod replay;
mod report;
mod run;
mod signals;
mod sweep;

/// The ASEA IRb 6 digital twin: runs the thesis's experiments and writes metrics, traces and
/// plots. Without a command it runs the default scenario (`fig5_4`: the firmware against the
/// emulated PC and the full plant) into `out/fig5_4/`.
#[derive(Parser)]
#[command(name = "sim", version, about, long_about = None)]
pub(crate) struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
pub(crate) enum Command {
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
        /// Publish every cycle over iceoryx2 on SERVICE (default `irb6/<scenario>/<pid>`).
        #[arg(long, value_name = "SERVICE", num_args = 0..=1, default_missing_value = "")]
        live: Option<String>,
        /// Pace the run to FACTOR × wall time (default 1 = real time; without the flag: as
        /// fast as possible).
        #[arg(long, value_name = "FACTOR", num_args = 0..=1, default_missing_value = "1")]
        realtime: Option<f64>,
        /// Serve the run live to Foxglove over WebSocket on HOST:PORT (default
        /// 127.0.0.1:8765): channels, simulation time, command services, parameters. The
        /// channels are always the foxglove profile's (Foxglove's own schemas), whatever
        /// `--profile` makes `run.mcap`.
        #[arg(long, value_name = "HOST:PORT", num_args = 0..=1, default_missing_value = "")]
        foxglove: Option<String>,
        /// Record the firmware's every port access in `run.mcap` (`/irb6/v<i>/bus`, for
        /// `sim replay`; firmware scenarios).
        #[arg(long)]
        record_bus: bool,
        /// What `run.mcap` is written for: `foxglove` (protobuf `irb6.*` and `foxglove.*`
        /// channels) or `ros2` (`ros2msg`/`cdr`: /tf, /joint_states, /jr3/wrench, /rosout, …).
        #[arg(long, value_enum, default_value_t = crate::outputs::record::Profile::Foxglove)]
        profile: crate::outputs::record::Profile,
        /// How the chunks of `run.mcap` are compressed: `none` (the cheapest to write), `lz4`
        /// or `zstd` (smaller files; one compressor call per chunk).
        #[arg(long, value_enum, default_value_t = crate::outputs::record::ChunkCompression::None)]
        record_compression: crate::outputs::record::ChunkCompression,
        /// Write no `run.mcap`: the same run, `metrics.json`, CSV traces and plots (sweeps by
        /// hand; the comparison run of `scripts/record_cpu.py`, which times the recording).
        #[arg(long, conflicts_with_all = ["record_bus", "profile", "record_compression"])]
        no_record: bool,
    },
    /// Sweep scenario fields over a grid or a random sample, in parallel; writes `sweep.csv`,
    /// `sweep.json`, `best.txt` and summary plots (see `sim::sweep`).
    Sweep(sweep::SweepArgs),
    /// Run every thesis-figure scenario and write `REPRODUCTION.md` + `docs/figures/*.png`
    /// (verdicts computed by `sim::report`); `--check` only compares the Markdown.
    Report {
        /// Repository root to write into.
        #[arg(long, default_value = ".")]
        root: PathBuf,
        /// Do not write; exit 1 if `ROOT/REPRODUCTION.md` differs from a fresh report.
        #[arg(long)]
        check: bool,
    },
    /// Print the live values of a running `sim run --live` (iceoryx2 subscriber).
    Monitor {
        /// The service name the run printed (`irb6/<scenario>/<pid>`).
        service: String,
        /// Stop after this many records (default: run until stopped or idle).
        #[arg(long)]
        count: Option<u64>,
        /// Stop after this many seconds without a record.
        #[arg(long, value_name = "SECONDS")]
        idle_exit: Option<f64>,
        /// Print every record instead of ~5 lines per second.
        #[arg(long)]
        all: bool,
    },
    /// ARX identification (least squares) of a joint's position/velocity loop from a twin
    /// step/chirp experiment or a CSV log (`time_s,input,output`); writes identify.json,
    /// identify.png and data.csv.
    Identify(identify::IdentifyArgs),
    /// Send a command to a running `sim run --live` (iceoryx2 request-response on
    /// `<SERVICE>/cmd`): `set-force F_N`, `set-force-axes FX FY FZ`, `set-impedance AXIS M B K`,
    /// `set-gains AXIS a1 a2 b1 b2 c1 c2 wp wd zeta omega`, `stop [smooth|abrupt|motor-off]`.
    /// Exit code 0 accepted, 3 rejected (the reason is printed), 1 no run / no reply.
    #[command(name = "command")]
    Cmd {
        /// The live service name the run printed (`irb6/<scenario>/<pid>`).
        service: String,
        /// Seconds to wait for the reply.
        #[arg(long, default_value_t = 10.0)]
        timeout: f64,
        /// The request's sequence number (echoed in the reply).
        #[arg(long, default_value_t = 1)]
        seq: u64,
        /// The command and its values.
        #[arg(required = true, num_args = 1.., allow_hyphen_values = true, trailing_var_arg = true)]
        words: Vec<String>,
    },
    /// Print the URDF of the IRb 6 (the firmware's robot description; `sim urdf >
    /// assets/irb6.urdf`).
    Urdf,
    /// Fault-injection campaign: every fault kind on fig5_8 (or the `[[faults]]` of
    /// SCENARIO), report table in OUT/faults.md and OUT/faults.csv, one run.mcap per fault.
    Faults {
        /// A scenario with `[[faults]]` tables (default: the built-in campaign on fig5_8).
        #[arg(long)]
        scenario: Option<String>,
        /// Output folder (default `out/faults/`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Seed of the noise streams.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Re-run the firmware of a `sim run --record-bus` recording against its recorded bus
    /// reads, without the plant, and check its writes and state records bit for bit. Exit 0
    /// identical, 1 at the first divergence (cycle, time, port, expected, actual, the state
    /// fields that differ), 2 bad input.
    Replay(replay::ReplayArgs),
}

/// The `sim` program: parses the command line, runs the command, prints an error and returns
/// the exit code (0 ok, 1 run failed, 2 bad usage or invalid scenario, 3 command rejected).
#[must_use]
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None => run::run(
            DEFAULT_SCENARIO,
            run::RunOpts {
                out: None,
                seed: None,
                quiet: false,
                live: None,
                realtime: None,
                foxglove: None,
                record_bus: false,
                profile: crate::outputs::record::Profile::Foxglove,
                record_compression: crate::outputs::record::ChunkCompression::None,
                no_record: false,
            },
        ),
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
            live,
            realtime,
            foxglove,
            record_bus,
            profile,
            record_compression,
            no_record,
        }) => run::run(
            &scenario,
            run::RunOpts {
                out,
                seed,
                quiet,
                live,
                realtime,
                foxglove,
                record_bus,
                profile,
                record_compression,
                no_record,
            },
        ),
        Some(Command::Sweep(a)) => sweep::sweep(a),
        Some(Command::Report { root, check }) => report::report(&root, check),
        Some(Command::Monitor {
            service,
            count,
            idle_exit,
            all,
        }) => monitor::monitor(&service, count, idle_exit, all),
        Some(Command::Identify(args)) => identify::run(&args),
        Some(Command::Cmd {
            service,
            timeout,
            seq,
            words,
        }) => command::send_command(&service, timeout, seq, &words),
        Some(Command::Urdf) => crate::outputs::scene3d::robot_urdf()
            .map(|u| print!("{u}"))
            .map_err(|e| (crate::error::SimError::from(e), 1)),
        Some(Command::Faults {
            scenario,
            out,
            seed,
        }) => run::faults(scenario.as_deref(), out, seed),
        Some(Command::Replay(args)) => replay::replay(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err((e, code)) => {
            eprintln!("sim: error: {e}");
            ExitCode::from(code)
        }
    }
}
