//! `sim`: the IRb 6 twin's simulator CLI.
//!
//! Exit codes: 0 success, 1 the run failed (simulation or output error), 2 bad usage or an
//! invalid scenario (clap uses 2 for usage errors too), 3 `sim command`: the run rejected the
//! command (the reason is printed).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use sim::SimError;
use sim::scenario::{BUILTIN, DEFAULT_SCENARIO, Scenario};

mod sweep_cli;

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
        /// Publish every cycle over iceoryx2 on SERVICE (default `irb6/<scenario>/<pid>`).
        #[arg(long, value_name = "SERVICE", num_args = 0..=1, default_missing_value = "")]
        live: Option<String>,
        /// Pace the run to FACTOR × wall time (default 1 = real time; without the flag: as
        /// fast as possible).
        #[arg(long, value_name = "FACTOR", num_args = 0..=1, default_missing_value = "1")]
        realtime: Option<f64>,
    },
    /// Sweep scenario fields over a grid or a random sample, in parallel; writes `sweep.csv`,
    /// `sweep.json`, `best.txt` and summary plots (see `sim::sweep`).
    Sweep(sweep_cli::SweepArgs),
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
    Identify(sim::studies::identify::cli::IdentifyArgs),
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
}

fn send_command(
    service: &str,
    timeout: f64,
    seq: u64,
    words: &[String],
) -> Result<(), (SimError, u8)> {
    let cmd = sim::command::parse_command(words, seq).map_err(|e| (e, 2))?;
    if !(timeout.is_finite() && timeout > 0.0) {
        let message = format!("--timeout {timeout} s must be finite and > 0");
        return Err((
            SimError::Config {
                component: "command",
                message,
            },
            2,
        ));
    }
    let name = sim::live::command_service_name(service);
    let client = sim::live::CommandClient::new(&name).map_err(|e| (e, 1))?;
    let r = client
        .send(cmd, std::time::Duration::from_secs_f64(timeout))
        .map_err(|e| (e, 1))?;
    println!("{}", r.message_str());
    println!(
        "status={} reason={} seq={} variant={} received_run_seq={} effective_run_seq={} effective_index={} value={} min={} max={}",
        if r.status == 0 {
            "accepted"
        } else {
            "rejected"
        },
        r.reason,
        r.seq,
        r.variant,
        r.received_run_seq,
        r.effective_run_seq,
        r.effective_index,
        r.value,
        r.min,
        r.max
    );
    drop(client);
    if r.status == 0 {
        Ok(())
    } else {
        let message = format!("rejected (reason {}): {}", r.reason, r.message_str());
        Err((
            SimError::Config {
                component: "command",
                message,
            },
            3,
        ))
    }
}

/// Options of `sim run` beyond the scenario.
struct RunOpts {
    out: Option<PathBuf>,
    seed: Option<u64>,
    quiet: bool,
    live: Option<String>,
    realtime: Option<f64>,
}

fn monitor(
    service: &str,
    count: Option<u64>,
    idle_exit: Option<f64>,
    all: bool,
) -> Result<(), (SimError, u8)> {
    let idle = match idle_exit {
        Some(s) if s.is_finite() && s >= 0.0 => Some(std::time::Duration::from_secs_f64(s)),
        Some(s) => {
            return Err((
                SimError::Config {
                    component: "monitor",
                    message: format!("--idle-exit {s} s must be finite and >= 0"),
                },
                2,
            ));
        }
        None => None,
    };
    let sub = sim::live::LiveSubscriber::new(service).map_err(|e| (e, 1))?;
    eprintln!("sim monitor: listening on `{service}`");
    println!(
        "{:>6} {:>9} {:>2} {:>4} {:>9} {:>9} {:>9} {:>9} {:>9} {:>10} {:>10}",
        "var", "t_s", "md", "cont", "Fz_n", "Fr_n", "e_n", "em_n", "f_mm", "kp_mm/N", "kd_mm_s/N"
    );
    let (mut n, mut gaps, mut last_seq, mut last_print) =
        (0_u64, 0_u64, None::<u64>, None::<std::time::Instant>);
    let mut each = |r: &sim::live::Irb6StateRecordV1| {
        n += 1;
        if last_seq.is_some_and(|s| r.run_seq != s + 1) {
            gaps += 1;
        }
        last_seq = Some(r.run_seq);
        let due = last_print.is_none_or(|t| t.elapsed().as_secs_f64() >= 0.2);
        if all || due {
            last_print = Some(std::time::Instant::now());
            println!(
                "{:>6} {:>9.4} {:>2} {:>4} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>10.3e} {:>10.3e}",
                r.variant,
                r.time_s,
                r.mode,
                u8::from(r.flags & firmware::flags::CONTACT_Z != 0),
                r.force_filtered_n[2],
                r.force_ref_n[2],
                r.e_n[2],
                r.em_n[2],
                r.f_mm[2],
                r.kp_mm_per_n[2],
                r.kd_mm_s_per_n[2]
            );
        }
        count.is_some_and(|c| n >= c)
    };
    sub.run(idle, std::time::Duration::from_millis(1), &mut each)
        .map_err(|e| (e, 1))?;
    println!("received {n} records ({gaps} sequence gaps)");
    Ok(())
}

fn run(name: &str, o: RunOpts) -> Result<(), (SimError, u8)> {
    let sc = Scenario::load(name).map_err(|e| (e, 2))?;
    if !sc.faults.is_empty() {
        // a scenario with `[[faults]]` runs through the fault injector
        let out = o.out.or_else(|| Some(PathBuf::from("out").join(&sc.name)));
        return faults(Some(name), out, o.seed.unwrap_or(sc.seed));
    }
    let seed = o.seed.unwrap_or(sc.seed);
    let dir = o.out.unwrap_or_else(|| PathBuf::from("out").join(&sc.name));
    let mut pacer = o
        .realtime
        .map(sim::live::Pacer::new)
        .transpose()
        .map_err(|e| (e, 2))?;
    let mut commands = None;
    let mut live = match &o.live {
        Some(s) => {
            let name = if s.is_empty() {
                sim::live::default_service_name(&sc.name)
            } else {
                s.clone()
            };
            let cmd = sim::live::command_service_name(&name);
            commands = Some(sim::live::CommandServer::new(&cmd).map_err(|e| (e, 1))?);
            eprintln!("sim: publishing live on iceoryx2 service `{name}`, commands on `{cmd}`");
            Some(sim::live::LivePublisher::new(&name).map_err(|e| (e, 1))?)
        }
        None => None,
    };
    let bar = if o.quiet {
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
    let mut extra = sim::experiments::Tee(Vec::new());
    if let Some(l) = live.as_mut() {
        extra.0.push(l);
    }
    if let Some(p) = pacer.as_mut() {
        extra.0.push(p);
    }
    if let Some(c) = commands.as_mut() {
        extra.0.push(c);
    }
    let recorded = sim::outputs::run_to_dir(
        &sc,
        seed,
        &dir,
        &mut |f| bar.set_position((f * 1000.0) as u64),
        &mut extra,
    );
    bar.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    let sim::outputs::RecordedRun {
        result: res,
        files,
        recording: rec_stats,
    } = recorded.map_err(|e| (e, 1))?;
    print!("{}", res.summary());
    println!("  {rec_stats}");
    if let Some(l) = &live {
        println!("  {}", l.stats());
    }
    if let Some(c) = &commands {
        println!("  {}", c.stats());
    }
    let sim_s = sc.duration_s * sc.variants.len() as f64;
    println!(
        "  simulated {sim_s:.1} s in {wall:.3} s ({:.0}× real time); {} files in {}",
        sim_s / wall.max(1e-9),
        files.len(),
        dir.display()
    );
    Ok(())
}

fn faults(scenario: Option<&str>, out: Option<PathBuf>, seed: u64) -> Result<(), (SimError, u8)> {
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join("faults"));
    let exe = std::env::current_exe().ok();
    let (outcomes, dt) =
        sim::studies::faults::run_cli(scenario, seed, &dir, exe).map_err(|e| (e, 1))?;
    print!("{}", sim::studies::faults::report_markdown(&outcomes, dt));
    let failed = outcomes.iter().filter(|o| !o.pass).count();
    println!(
        "{} faults, {failed} not as specified; table in {}",
        outcomes.len(),
        dir.display()
    );
    if failed > 0 {
        return Err((
            SimError::Diverged {
                t_s: 0.0,
                message: format!("{failed} fault(s) did not meet their specified reaction"),
            },
            1,
        ));
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None => run(
            DEFAULT_SCENARIO,
            RunOpts {
                out: None,
                seed: None,
                quiet: false,
                live: None,
                realtime: None,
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
        }) => run(
            &scenario,
            RunOpts {
                out,
                seed,
                quiet,
                live,
                realtime,
            },
        ),
        Some(Command::Sweep(a)) => sweep_cli::sweep(a),
        Some(Command::Report { root, check }) => sweep_cli::report(&root, check),
        Some(Command::Monitor {
            service,
            count,
            idle_exit,
            all,
        }) => monitor(&service, count, idle_exit, all),
        Some(Command::Identify(args)) => sim::studies::identify::cli::run(&args),
        Some(Command::Cmd {
            service,
            timeout,
            seq,
            words,
        }) => send_command(&service, timeout, seq, &words),
        Some(Command::Urdf) => {
            print!(
                "{}",
                twin::urdf::urdf(&sim::outputs::scene3d::firmware_robot())
            );
            Ok(())
        }
        Some(Command::Faults {
            scenario,
            out,
            seed,
        }) => faults(scenario.as_deref(), out, seed),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err((e, code)) => {
            eprintln!("sim: error: {e}");
            ExitCode::from(code)
        }
    }
}
