//! `sim replay RUN.mcap`: the firmware of a `sim run --record-bus` recording against its
//! recorded bus reads (`crate::replay`).

use std::path::PathBuf;

use clap::Args;

use crate::error::SimError;
use crate::scenario::{MAX_RECORDING_BYTES, MAX_SCENARIO_BYTES, Scenario};

/// Arguments of `sim replay`.
#[derive(Args, Debug)]
pub(crate) struct ReplayArgs {
    /// The recording (`run.mcap` of `sim run --record-bus`).
    #[arg(required_unless_present = "trace")]
    recording: Option<PathBuf>,
    /// Replay a CSV bus trace instead (`docs/bus-trace.md`; e.g. from a real PC): the writes
    /// are checked (a CSV trace has no state records).
    #[arg(long, value_name = "FILE", conflicts_with = "recording")]
    trace: Option<PathBuf>,
    /// Write the recording's bus trace as CSV to FILE (and replay as usual).
    #[arg(long, value_name = "FILE")]
    export_csv: Option<PathBuf>,
    /// The scenario the recording ran (default: the built-in named in the recording; a TOML
    /// path for a scenario file).
    #[arg(long)]
    scenario: Option<String>,
    /// What-if (OPEN LOOP): change a scenario field by dotted path, e.g.
    /// `--set controller.impedance=[1.0,5.0,3.0]` (repeatable); the changed firmware runs
    /// against the recorded reads and the comparison is written to `--out`.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<String>,
    /// What-if (OPEN LOOP): a TOML file of scenario changes (tables and keys as in a scenario
    /// file, e.g. `[controller]` `impedance = [1.0, 5.0, 3.0]`), applied before `--set`.
    #[arg(long, value_name = "FILE")]
    firmware_config: Option<PathBuf>,
    /// Folder of the what-if comparison (default: `what_if/` next to the recording).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// The recording or the CSV trace of `args`, and its path.
fn load(args: &ReplayArgs) -> Result<(crate::replay::Recording, PathBuf), SimError> {
    if let Some(p) = &args.trace {
        let text = crate::scenario::read_text_file(p, "bus trace", MAX_RECORDING_BYTES)?;
        return Ok((
            crate::replay::trace_from_csv(&text, &p.display().to_string())?,
            p.clone(),
        ));
    }
    let p = args.recording.clone().unwrap_or_default();
    Ok((crate::replay::read_recording(&p)?, p))
}

/// `key = value` leaves of a TOML table as dotted paths.
fn flatten(prefix: &str, t: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in t {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(sub) => flatten(&path, sub, out),
            other => out.push((path, other.clone())),
        }
    }
}

/// The changes of `--firmware-config` and `--set`, in order.
fn changes(args: &ReplayArgs) -> Result<Vec<(String, toml::Value)>, SimError> {
    let mut out = Vec::new();
    if let Some(p) = &args.firmware_config {
        let text = crate::scenario::read_text_file(p, "firmware config", MAX_SCENARIO_BYTES)?;
        let t: toml::Table = toml::from_str(&text).map_err(|e| SimError::Parse {
            file: p.display().to_string(),
            line: e
                .span()
                .map_or(0, |s| text[..s.start].lines().count().max(1)),
            column: 0,
            message: e.message().to_owned(),
        })?;
        flatten("", &t, &mut out);
    }
    for s in &args.set {
        let (k, v) = s.split_once('=').ok_or_else(|| SimError::Change {
            file: "--set".to_owned(),
            path: s.clone(),
            reason: "expected PATH=VALUE".to_owned(),
        })?;
        out.push((
            k.trim().to_owned(),
            crate::scenario::edit::parse_value(v.trim()),
        ));
    }
    Ok(out)
}

/// The what-if replay: the changed scenario's firmware open loop, its comparison written.
fn what_if(
    args: &ReplayArgs,
    (rec, source): (&crate::replay::Recording, &std::path::Path),
    name: &str,
    changes: &[(String, toml::Value)],
) -> Result<(), (SimError, u8)> {
    let src = crate::scenario::edit::ScenarioSource::load(name).map_err(|e| (e, 2))?;
    let (sc, _) = src.with_changes(changes).map_err(|e| (e, 2))?;
    let w = crate::replay::what_if(rec, &sc).map_err(|e| (e, 2))?;
    let dir = args.out.clone().unwrap_or_else(|| {
        source
            .parent()
            .map_or_else(|| PathBuf::from("what_if"), |p| p.join("what_if"))
    });
    let described: Vec<String> = changes.iter().map(|(k, v)| format!("{k}={v}")).collect();
    let files = crate::replay::write_what_if(&w, &described.join(" "), &dir).map_err(|e| (e, 1))?;
    println!(
        "OPEN-LOOP what-if replay ({} cycles; the plant did not react):",
        w.cycles.len()
    );
    for (v, c, t) in w.first_differences() {
        println!("  variant {v}: commands first differ at cycle {c} (t = {t:.4} s)");
    }
    for (v, c, what) in &w.misaligned {
        println!("  variant {v}: reads left the recording at cycle {c}: {what}");
    }
    println!("  {} files in {}", files.len(), dir.display());
    Ok(())
}

/// Replays `args.recording`; prints the verdict. Exit 1 at a divergence, 2 for bad input.
pub(super) fn replay(args: &ReplayArgs) -> Result<(), (SimError, u8)> {
    let t0 = std::time::Instant::now();
    let (rec, source) = load(args).map_err(|e| (e, 2))?;
    if let Some(p) = &args.export_csv {
        std::fs::write(p, crate::replay::trace_to_csv(&rec)).map_err(|e| {
            (
                SimError::Output {
                    path: p.clone(),
                    message: e.to_string(),
                },
                1,
            )
        })?;
        println!("bus trace written as CSV to {}", p.display());
    }
    let name = args.scenario.as_deref().unwrap_or(&rec.scenario);
    let changes = changes(args).map_err(|e| (e, 2))?;
    if !changes.is_empty() {
        return what_if(args, (&rec, &source), name, &changes);
    }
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
