//! `sim run SCENARIO` (also `sim` alone: the default scenario) and `sim faults`.

use std::path::PathBuf;

use indicatif::{ProgressBar, ProgressStyle};

use crate::error::SimError;
use crate::scenario::Scenario;

/// Options of `sim run` beyond the scenario.
pub(super) struct RunOpts {
    pub(super) out: Option<PathBuf>,
    pub(super) seed: Option<u64>,
    pub(super) quiet: bool,
    pub(super) live: Option<String>,
    pub(super) realtime: Option<f64>,
    /// `--foxglove [HOST:PORT]` (empty: the default address)
    pub(super) foxglove: Option<String>,
    /// `--record-bus`: the firmware's port accesses into `run.mcap`
    pub(super) record_bus: bool,
    /// `--profile`: what `run.mcap` is written for
    pub(super) profile: crate::outputs::record::Profile,
    /// `--record-compression`: the chunk compression of `run.mcap`
    pub(super) record_compression: crate::outputs::record::ChunkCompression,
    /// `--no-record`: no `run.mcap`
    pub(super) no_record: bool,
}

/// Runs scenario `name` into its folder with the live observers `o` asks for (a scenario with
/// `[[faults]]` goes through the fault injector) and prints its summary.
pub(super) fn run(name: &str, o: RunOpts) -> Result<(), (SimError, u8)> {
    let sc = Scenario::load(name).map_err(|e| (e, 2))?;
    if !sc.faults.is_empty() {
        // a scenario with `[[faults]]` runs through the fault injector
        if let Some(flag) = campaign_ignores(&o) {
            let message = format!(
                "{flag} does not apply to `{}`: a scenario with [[faults]] runs the fault \
                 campaign (one recorded run.mcap per fault, no live observers)",
                sc.name
            );
            let e = SimError::Config {
                component: "sim run",
                message,
            };
            return Err((e, 2));
        }
        let out = o.out.or_else(|| Some(PathBuf::from("out").join(&sc.name)));
        return faults(Some(name), out, o.seed.unwrap_or(sc.seed));
    }
    if o.record_bus && o.profile == crate::outputs::record::Profile::Ros2 {
        let message = "--record-bus records into the foxglove profile only (not --profile ros2)";
        return Err((
            SimError::Config {
                component: "--profile",
                message: message.to_owned(),
            },
            2,
        ));
    }
    crate::experiments::RunBudget::of(&sc)
        .check()
        .map_err(|e| (e, 2))?;
    let seed = o.seed.unwrap_or(sc.seed);
    let dir = o.out.unwrap_or_else(|| PathBuf::from("out").join(&sc.name));
    crate::outputs::check_output_folder(&dir).map_err(|e| (e, 2))?;
    let mut pacer = o
        .realtime
        .map(super::args::realtime_factor)
        .transpose()?
        .map(crate::live::Pacer::new)
        .transpose()
        .map_err(|e| (e, 2))?;
    let mut commands = None;
    let mut live = match &o.live {
        Some(s) => {
            let name = if s.is_empty() {
                crate::live::default_service_name(&sc.name)
            } else {
                s.clone()
            };
            let cmd = crate::live::command_service_name(&name);
            commands = Some(crate::live::CommandServer::new(&cmd).map_err(|e| (e, 1))?);
            eprintln!("sim: publishing live on iceoryx2 service `{name}`, commands on `{cmd}`");
            Some(crate::live::LivePublisher::new(&name).map_err(|e| (e, 1))?)
        }
        None => None,
    };
    #[allow(unused_mut, unused_variables)]
    let mut fox = foxglove_server(o.foxglove.as_deref(), &sc)?;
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
    super::signals::install();
    let t0 = std::time::Instant::now();
    let mut extra = crate::experiments::Tee(Vec::new());
    if let Some(l) = live.as_mut() {
        extra.0.push(l);
    }
    if let Some(p) = pacer.as_mut() {
        extra.0.push(p);
    }
    if let Some(c) = commands.as_mut() {
        extra.0.push(c);
    }
    #[cfg(feature = "foxglove-live")]
    if let Some(f) = fox.as_mut() {
        extra.0.push(f);
    }
    let cfg = crate::outputs::record::RecordConfig {
        profile: o.profile,
        compression: o.record_compression,
        ..Default::default()
    };
    let mut progress = |f: f64| bar.set_position((f * 1000.0) as u64);
    let recorded = if o.no_record {
        crate::outputs::run_to_dir_unrecorded(&sc, seed, &dir, &mut progress, &mut extra)
    } else {
        let bus = o.record_bus;
        crate::outputs::run_to_dir_with(&sc, seed, &dir, &mut progress, &mut extra, bus, cfg)
    };
    bar.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    let crate::outputs::RecordedRun {
        result: res,
        files,
        recording: rec_stats,
        ends,
    } = recorded.map_err(|e| (e, 1))?;
    print!("{}", res.summary());
    match &rec_stats {
        Some(r) => println!("  {r}"),
        None => println!("  no run.mcap (--no-record)"),
    }
    if let Some(l) = &live {
        println!("  {}", l.stats());
    }
    if let Some(c) = &commands {
        println!("  {}", c.stats());
    }
    #[cfg(feature = "foxglove-live")]
    if let Some(f) = &fox {
        let s = f.stats();
        println!(
            "  foxglove on port {}: {} state messages; commands {} accepted, {} rejected",
            f.port(),
            s.state_messages,
            s.accepted,
            s.rejected
        );
    }
    for (i, t) in ends.stopped_at_s.iter().enumerate() {
        if let Some(t) = t {
            println!("  variant {i} ended by a stop command at t = {t:.4} s");
        }
    }
    let sim_s: f64 = res
        .variants
        .iter()
        .map(|v| v.rows.last().map_or(0.0, |r| r.t_s + sc.controller_dt_s))
        .sum();
    println!(
        "  simulated {sim_s:.1} s in {wall:.3} s ({:.0}× real time); {} files in {}",
        sim_s / wall.max(1e-9),
        files.len(),
        dir.display()
    );
    if let Some(t_s) = ends.interrupted_at_s {
        let what = format!(
            "at t = {} s simulated; {} of {} variants run; {}metrics.json marked \"interrupted\" in {}",
            crate::error::num6(t_s),
            res.variants.len(),
            sc.variants.len(),
            if rec_stats.is_some() {
                "run.mcap closed, "
            } else {
                ""
            },
            dir.display()
        );
        return Err((
            SimError::Interrupted { what },
            super::signals::EXIT_INTERRUPTED,
        ));
    }
    Ok(())
}

/// The first option of `o` a fault campaign would ignore (it records every fault's run in the
/// default profile and serves no live observer), or `None`.
fn campaign_ignores(o: &RunOpts) -> Option<&'static str> {
    use crate::outputs::record::{ChunkCompression, Profile};
    [
        (o.no_record, "--no-record"),
        (o.record_bus, "--record-bus"),
        (o.profile != Profile::Foxglove, "--profile"),
        (
            o.record_compression != ChunkCompression::None,
            "--record-compression",
        ),
        (o.live.is_some(), "--live"),
        (o.realtime.is_some(), "--realtime"),
        (o.foxglove.is_some(), "--foxglove"),
    ]
    .into_iter()
    .find_map(|(set, flag)| set.then_some(flag))
}

#[cfg(feature = "foxglove-live")]
type Fox = crate::outputs::foxglove_live::FoxgloveLive;
#[cfg(not(feature = "foxglove-live"))]
type Fox = ();

/// The live Foxglove server of `--foxglove [HOST:PORT]` (module `outputs::foxglove_live`).
fn foxglove_server(addr: Option<&str>, sc: &Scenario) -> Result<Option<Fox>, (SimError, u8)> {
    let Some(addr) = addr else { return Ok(None) };
    #[cfg(feature = "foxglove-live")]
    {
        use crate::outputs::foxglove_live::{FoxgloveLive, parse_addr};
        let (host, port) = parse_addr(addr).map_err(|e| (e, 2))?;
        let f = FoxgloveLive::start(&host, port, sc).map_err(|e| (e, 1))?;
        eprintln!("sim: serving Foxglove on ws://{host}:{}", f.port());
        Ok(Some(f))
    }
    #[cfg(not(feature = "foxglove-live"))]
    {
        let _ = sc;
        Err((
            SimError::Config {
                component: "foxglove",
                message: format!("--foxglove {addr}: this sim was built without `foxglove-live`"),
            },
            2,
        ))
    }
}

/// Runs the fault campaign (or the `[[faults]]` of `scenario`) into `out` and prints the
/// table; exit code 1 if a fault missed its specified reaction.
pub(super) fn faults(
    scenario: Option<&str>,
    out: Option<PathBuf>,
    seed: u64,
) -> Result<(), (SimError, u8)> {
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join("faults"));
    let exe = std::env::current_exe().ok();
    let (outcomes, dt) =
        crate::studies::faults::run_cli(scenario, seed, &dir, exe).map_err(|e| (e, 1))?;
    print!("{}", crate::studies::faults::report_markdown(&outcomes, dt));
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
