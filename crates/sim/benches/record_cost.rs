//! Cost of recording `run.mcap` per scenario kind (issue 16, item 5: ≤ 10 % of the run).
//!
//! * `record_cost/<scenario>/plain`: `sim::experiments::run`, no observer.
//! * `record_cost/<scenario>/record`: + the recorder (writer thread, every channel).
//!
//! One scenario per kind: `fig4_5` (chapter-4 model, 0.125 ms controller = 8 kHz, 3
//! variants), `fig5_4` (§5.1 1-DOF through the firmware, 4.9 ms), `fig5_5` (§5.2 three-axis,
//! 1/120 s). `cargo bench -p sim --bench record_cost -- --warm-up-time 1 --measurement-time 3`;
//! the cost is `record / plain − 1` of the medians.

use criterion::{Criterion, criterion_group, criterion_main};
use sim::outputs::record::{RecordConfig, Recorder};
use sim::scenario::Scenario;

fn record_cost(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("sim-bench-record-{}", std::process::id()));
    let path = dir.join("run.mcap");
    let mut g = c.benchmark_group("record_cost");
    g.sample_size(10);
    for name in ["fig4_5", "fig5_4", "fig5_5"] {
        let sc = Scenario::load(name).unwrap();
        g.bench_function(format!("{name}/plain"), |b| {
            b.iter(|| sim::experiments::run(&sc, 1, &mut |_| {}).unwrap());
        });
        g.bench_function(format!("{name}/record"), |b| {
            b.iter(|| {
                let mut r = Recorder::start(&path, &sc, 1, RecordConfig::default()).unwrap();
                sim::experiments::run_observed(&sc, 1, &mut |_| {}, &mut r).unwrap();
                r.finish().unwrap()
            });
        });
    }
    g.finish();
    std::fs::remove_dir_all(&dir).ok();
}

criterion_group!(benches, record_cost);
criterion_main!(benches);
