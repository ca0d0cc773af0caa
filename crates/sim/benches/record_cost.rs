//! Cost of recording `run.mcap` per scenario kind (issue 16, item 5: ≤ 10 % of the run), as
//! one pair per kind measured side by side in one run:
//!
//! * `record_cost/<kind>/<scenario>/metrics_only`: `sim::experiments::run`, no recorder.
//! * `record_cost/<kind>/<scenario>/recorded`: the same run with the recorder (writer thread,
//!   every channel, the default uncompressed chunks), finished (summary written).
//!
//! Kinds: `chapter4` = `fig4_5` (chapter-4 model, 0.125 ms controller = 8 kHz, 3 variants,
//! 48 000 state messages), `firmware_1dof` = `fig5_4` (§5.1 1-DOF through the firmware,
//! 4.9 ms), `firmware_3axis` = `fig5_5` (§5.2 three-axis, 1/120 s).
//! `cargo bench -p sim --bench record_cost -- --warm-up-time 1 --measurement-time 3`; the
//! cost is `recorded / metrics_only` of the medians. These are wall times: the writer thread
//! runs beside the loop, so on an idle second core they show the loop's own slow-down; the
//! whole-process CPU ratio (`/usr/bin/time` of `sim run` against the `metrics_only` example)
//! counts the writer's CPU too.

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use sim::outputs::record::{RecordConfig, Recorder};
use sim::scenario::Scenario;

fn record_cost(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("sim-bench-record-{}", std::process::id()));
    let path = dir.join("run.mcap");
    let mut g = c.benchmark_group("record_cost");
    g.sample_size(10);
    for (kind, name) in [
        ("chapter4", "fig4_5"),
        ("firmware_1dof", "fig5_4"),
        ("firmware_3axis", "fig5_5"),
    ] {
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

criterion_group!(benches, record_cost);
criterion_main!(benches);
