//! `sim sweep`: the command-line front of [`crate::studies::sweep`].

use std::path::PathBuf;

use crate::error::SimError;
use crate::studies::sweep::{Goal, Mode, SweepSpec, parse_param_flag};
use indicatif::{ProgressBar, ProgressStyle};

/// Arguments of `sim sweep`.
#[derive(clap::Args)]
pub(crate) struct SweepArgs {
    /// Base scenario (built-in name or TOML path); optional with `--spec`.
    scenario: Option<String>,
    /// A sweep spec TOML file (scenario, `[[param]]`, mode, metric, goal); flags add to /
    /// override it.
    #[arg(long)]
    spec: Option<PathBuf>,
    /// `PATH=VALUES`: `firmware.lm628_kp=8,16,32`, `surface.stiffness_n_per_mm=linspace(10,60,6)`,
    /// `controller.zeta=logspace(0.5,2,4)`, `approach.speed_mm_s=uniform(10,60)` (random mode),
    /// `loguniform(lo,hi)`. Repeatable.
    #[arg(long = "param", value_name = "PATH=VALUES")]
    params: Vec<String>,
    /// Random mode: this many points instead of the grid.
    #[arg(long, value_name = "N")]
    random: Option<usize>,
    /// Seed of the random sample (default 1).
    #[arg(long, value_name = "SEED")]
    sample_seed: Option<u64>,
    /// Metric to rank by (a `sweep.csv` column, default `overshoot_pct`).
    #[arg(long)]
    metric: Option<String>,
    /// Smaller metric is better (default).
    #[arg(long, conflicts_with = "maximize")]
    minimize: bool,
    /// Larger metric is better.
    #[arg(long)]
    maximize: bool,
    /// Run only this variant (index) of the scenario.
    #[arg(long)]
    variant: Option<usize>,
    /// Noise seed of every run (default: the scenario's `seed`).
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Output folder (default `out/sweep_<scenario>/`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Do not draw a progress bar.
    #[arg(long)]
    quiet: bool,
    /// Allow more than 10 000 points (the sweep is refused above its limit, naming its size).
    #[arg(long, value_name = "N")]
    max_points: Option<usize>,
}

fn usage(field: &str, reason: &str) -> (SimError, u8) {
    (
        SimError::Sweep {
            file: "command line".into(),
            field: field.into(),
            reason: reason.into(),
        },
        2,
    )
}

/// Runs `sim sweep`.
pub(super) fn sweep(a: SweepArgs) -> Result<(), (SimError, u8)> {
    let mut spec = match (&a.spec, &a.scenario) {
        (Some(p), _) => SweepSpec::load(p).map_err(|e| (e, 2))?,
        (None, Some(s)) => SweepSpec::new(s),
        (None, None) => return Err(usage("scenario", "give a scenario or --spec FILE")),
    };
    if let (Some(_), Some(s)) = (&a.spec, &a.scenario) {
        spec.scenario.clone_from(s);
    }
    for p in &a.params {
        spec.params.push(parse_param_flag(p).map_err(|e| (e, 2))?);
    }
    if let Some(n) = a.random {
        let seed = a.sample_seed.unwrap_or(match spec.mode {
            Mode::Random { seed, .. } => seed,
            Mode::Grid => 1,
        });
        spec.mode = Mode::Random { samples: n, seed };
    } else if let (Some(s), Mode::Random { samples, .. }) = (a.sample_seed, spec.mode) {
        spec.mode = Mode::Random { samples, seed: s };
    }
    if let Some(m) = a.metric {
        spec.metric = m;
    }
    if a.maximize {
        spec.goal = Goal::Maximize;
    } else if a.minimize {
        spec.goal = Goal::Minimize;
    }
    if a.variant.is_some() {
        spec.variant = a.variant;
    }
    if a.seed.is_some() {
        spec.seed = a.seed;
    }
    if let Some(m) = a.max_points {
        spec.max_points = m;
    }
    let jobs = a
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from))
        .max(1);
    let total = spec.points().map_err(|e| (e, 2))?.len();
    let bar = if a.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(total as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("sweep [{bar:40}] {pos}/{len} runs {elapsed} (eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    super::signals::install();
    let t0 = std::time::Instant::now();
    let res = spec.run(jobs, &|done, _| bar.set_position(done as u64));
    bar.finish_and_clear();
    let res = res.map_err(|e| (e, 2))?;
    let wall = t0.elapsed().as_secs_f64();
    let dir = a
        .out
        .unwrap_or_else(|| PathBuf::from("out").join(format!("sweep_{}", res.scenario_name)));
    let files = res.write(&dir).map_err(|e| (e, 1))?;
    let failed = res.rows.iter().filter(|r| r.error.is_some()).count();
    println!(
        "sim sweep {}: {total} points, {} rows ({failed} failed) in {wall:.2} s on {jobs} threads ({:.1} points/s)",
        res.scenario_name,
        res.rows.len(),
        total as f64 / wall.max(1e-9)
    );
    println!("  {}", res.best_text());
    println!("  {} files in {}", files.len(), dir.display());
    if crate::experiments::interrupt::requested() {
        let done = res.rows.iter().filter(|r| r.error.is_none()).count();
        let what = format!(
            "(SIGINT/SIGTERM) after {done} finished runs of {total} points: their rows are in {}; the runs in flight were abandoned (error rows), the rest not started",
            dir.display()
        );
        return Err((
            SimError::Interrupted { what },
            super::signals::EXIT_INTERRUPTED,
        ));
    }
    if failed == res.rows.len() {
        let first = res
            .rows
            .iter()
            .find_map(|r| r.error.clone())
            .unwrap_or_default();
        return Err((
            SimError::Sweep {
                file: "command line".into(),
                field: "param".into(),
                reason: format!("every one of the {failed} runs failed; the first: {first}"),
            },
            1,
        ));
    }
    Ok(())
}
