//! `sim replay RUN.mcap`: the firmware of a `sim run --record-bus` recording against its
//! recorded bus reads (`crate::replay`).

use std::path::PathBuf;

use clap::Args;

use crate::error::SimError;
use crate::scenario::Scenario;

/// Arguments of `sim replay`.
#[derive(Args, Debug)]
pub(crate) struct ReplayArgs {
    /// The recording (`run.mcap` of `sim run --record-bus`).
    recording: PathBuf,
    /// The scenario the recording ran (default: the built-in named in the recording; a TOML
    /// path for a scenario file).
    #[arg(long)]
    scenario: Option<String>,
}

/// Replays `args.recording`; prints the verdict. Exit 1 at a divergence, 2 for bad input.
pub(super) fn replay(args: &ReplayArgs) -> Result<(), (SimError, u8)> {
    let t0 = std::time::Instant::now();
    let rec = crate::replay::read_recording(&args.recording).map_err(|e| (e, 2))?;
    let name = args.scenario.as_deref().unwrap_or(&rec.scenario);
    let sc = Scenario::load(name).map_err(|e| (e, 2))?;
    let verdict = crate::replay::replay(&rec, &sc).map_err(|e| (e, 2))?;
    let wall = t0.elapsed().as_secs_f64();
    println!(
        "replayed {} segments, {} bus accesses, {} state records of `{}` in {wall:.3} s \
         (firmware only, no plant)",
        verdict.segments, verdict.accesses, verdict.records, sc.name
    );
    for (i, (hex, n)) in verdict.digests.iter().enumerate() {
        println!("  variant {i}: state digest {hex} over {n} records");
    }
    match &verdict.divergence {
        None => {
            println!("identical: every write and every state record as recorded");
            Ok(())
        }
        Some(d) => Err((
            SimError::Diverged {
                t_s: d.time_s,
                message: format!("replay diverged: {d}"),
            },
            1,
        )),
    }
}
