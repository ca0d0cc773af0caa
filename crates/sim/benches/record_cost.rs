//! Cost of recording `run.mcap` per scenario kind (issue 16, item 5: ≤ 10 % of the run's CPU
//! time), as pairs per kind measured side by side in one run.
//!
//! Group `record_cost` (wall time):
//! * `record_cost/<kind>/<scenario>/metrics_only`: `sim::experiments::run`, no recorder.
//! * `record_cost/<kind>/<scenario>/recorded`: the same run with the recorder (encoding on
//!   the loop's thread, the file written by its `mcap-io` thread, every channel, the default
//!   uncompressed chunks), finished (summary written).
//!
//! These are wall times: the `mcap-io` thread runs beside the loop, so on an idle second core
//! its part is hidden.
//!
//! Group `record_cpu` (the process's CPU time, every thread: `CLOCK_PROCESS_CPUTIME_ID`),
//! what item 5 bounds: the `mcap-io` thread's CPU counts, wherever it ran.
//! * `record_cpu/<kind>/<scenario>/unrecorded`: `sim::outputs::run_to_dir_unrecorded` (what
//!   `sim run --no-record` does: the run, CSV, plots, `metrics.json`) into a new folder.
//! * `record_cpu/<kind>/<scenario>/recorded`: `sim::outputs::run_to_dir` (what `sim run`
//!   does: the same and `run.mcap`).
//!
//! Criterion times the two halves of a pair a few seconds apart, so a change of the machine's
//! speed between them shows in their ratio. After the groups, the bench therefore runs
//! `RECORD_CPU_PAIRS` (default 20; 1 in criterion's test mode) alternating
//! unrecorded/recorded pairs of each kind and prints one line per kind: the median of the
//! pairs' ratios and the ratio of their lowest quarters (`scripts/record_cpu.py` does the
//! same with whole processes).
//!
//! Kinds: `chapter4` = `fig4_5` (chapter-4 model, 0.125 ms controller = 8 kHz, 3 variants,
//! 48 000 state messages), `firmware_1dof` = `fig5_4` (§5.1 1-DOF through the firmware,
//! 4.9 ms), `firmware_3axis` = `fig5_5` (§5.2 three-axis, 1/120 s).
//! `cargo bench -p sim --bench record_cost -- --warm-up-time 1 --measurement-time 3`.

use criterion::{BatchSize, Criterion, criterion_group};
use sim::outputs::record::{RecordConfig, Recorder};
use sim::scenario::Scenario;

fn record_cost(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("sim-bench-record-{}", std::process::id()));
    let path = dir.join("run.mcap");
    let mut g = c.benchmark_group("record_cost");
    g.sample_size(10);
    for (kind, name) in KINDS {
        let sc = Scenario::load(name).unwrap();
        g.bench_function(format!("{kind}/{name}/metrics_only"), |b| {
            b.iter(|| sim::experiments::run(&sc, 1, &mut |_| {}).unwrap());
        });
        g.bench_function(format!("{kind}/{name}/recorded"), |b| {
            // each timed run writes a new file, as `sim run` does (the last run's file is
            // removed untimed: truncating tens of MB in the kernel is no part of recording)
            b.iter_batched(
                || std::fs::remove_file(&path).ok(),
                |_| {
                    let mut r = Recorder::start(&path, &sc, 1, RecordConfig::default()).unwrap();
                    sim::experiments::run_observed(&sc, 1, &mut |_| {}, &mut r).unwrap();
                    r.finish().unwrap()
                },
                BatchSize::PerIteration,
            );
        });
    }
    g.finish();
    std::fs::remove_dir_all(&dir).ok();
}

/// The scenario of each kind.
const KINDS: [(&str, &str); 3] = [
    ("chapter4", "fig4_5"),
    ("firmware_1dof", "fig5_4"),
    ("firmware_3axis", "fig5_5"),
];

/// The process's CPU time, every thread, ns (`CLOCK_PROCESS_CPUTIME_ID`).
fn process_cpu_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; the clock id is a constant of the OS.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &raw mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_PROCESS_CPUTIME_ID) failed");
    u64::try_from(ts.tv_sec).unwrap_or(0) * 1_000_000_000 + u64::try_from(ts.tv_nsec).unwrap_or(0)
}

/// Criterion's measurement of the process's CPU time (shown as a duration).
struct ProcessCpu;

/// The wall-time measurement, only for its duration formatter.
static WALL: criterion::measurement::WallTime = criterion::measurement::WallTime;

impl criterion::measurement::Measurement for ProcessCpu {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        process_cpu_ns()
    }
    fn end(&self, i: u64) -> u64 {
        process_cpu_ns().saturating_sub(i)
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }
    fn formatter(&self) -> &dyn criterion::measurement::ValueFormatter {
        criterion::measurement::Measurement::formatter(&WALL)
    }
}

/// One run of `sc` into `dir` (removed first, untimed), recorded or not: its CPU ns.
fn timed_run(sc: &Scenario, dir: &std::path::Path, recorded: bool) -> u64 {
    std::fs::remove_dir_all(dir).ok();
    let t0 = process_cpu_ns();
    let r = if recorded {
        sim::outputs::run_to_dir(sc, 1, dir, &mut |_| {}, &mut ())
    } else {
        sim::outputs::run_to_dir_unrecorded(sc, 1, dir, &mut |_| {}, &mut ())
    };
    let ns = process_cpu_ns() - t0;
    assert_eq!(r.unwrap().recording.is_some(), recorded);
    ns
}

fn record_cpu(c: &mut Criterion<ProcessCpu>) {
    let dir = std::env::temp_dir().join(format!("sim-bench-record-cpu-{}", std::process::id()));
    let mut g = c.benchmark_group("record_cpu");
    g.sample_size(10);
    for (kind, name) in KINDS {
        let sc = Scenario::load(name).unwrap();
        for (label, recorded) in [("unrecorded", false), ("recorded", true)] {
            g.bench_function(format!("{kind}/{name}/{label}"), |b| {
                b.iter_custom(|n| (0..n).map(|_| timed_run(&sc, &dir, recorded)).sum::<u64>());
            });
        }
    }
    g.finish();
    std::fs::remove_dir_all(&dir).ok();
}

/// The sum of the lowest quarter of `v` (sorted in place).
fn lowest_quarter(v: &mut [u64]) -> f64 {
    v.sort_unstable();
    v.iter().take(v.len().div_ceil(4)).sum::<u64>() as f64
}

/// `pairs` runs of each kind, unrecorded and recorded alternating (side by side, so a change
/// of the machine's speed hits both); prints the median ratio and the lowest quarter's.
fn interleaved(pairs: usize) {
    let dir = std::env::temp_dir().join(format!("sim-bench-record-pair-{}", std::process::id()));
    for (kind, name) in KINDS {
        let sc = Scenario::load(name).unwrap();
        let (mut off, mut on): (Vec<u64>, Vec<u64>) = (0..pairs)
            .map(|_| (timed_run(&sc, &dir, false), timed_run(&sc, &dir, true)))
            .unzip();
        let mut ratios: Vec<f64> = on
            .iter()
            .zip(&off)
            .map(|(a, b)| *a as f64 / *b as f64)
            .collect();
        ratios.sort_by(f64::total_cmp);
        println!(
            "record_cpu/{kind}/{name}: recorded / unrecorded CPU time over {pairs} alternating \
             pairs: median {:.3}, lowest quarter {:.3}",
            ratios[ratios.len() / 2],
            lowest_quarter(&mut on) / lowest_quarter(&mut off)
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

criterion_group!(benches, record_cost);

/// Pairs of the interleaved pass ([`interleaved`]): `RECORD_CPU_PAIRS`, default 20; 1 in
/// criterion's test mode (the CI's smoke run, `cargo test --benches`, which starts the bench
/// without `--bench`; or `cargo bench -- --test`).
fn pairs() -> usize {
    let args: Vec<String> = std::env::args().collect();
    if !args.iter().any(|a| a == "--bench") || args.iter().any(|a| a == "--test") {
        return 1;
    }
    std::env::var("RECORD_CPU_PAIRS")
        .ok()
        .and_then(|v| v.parse().ok())
        .filter(|&n| n > 0)
        .unwrap_or(20)
}

fn main() {
    benches();
    let mut c = Criterion::default()
        .with_measurement(ProcessCpu)
        .configure_from_args();
    record_cpu(&mut c);
    interleaved(pairs());
    Criterion::default().configure_from_args().final_summary();
}
