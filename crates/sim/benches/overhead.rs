//! Overhead of recording (MCAP: state, log, 3-D channels) and of the live path
//! (iceoryx2 publishing + the command server polled every cycle) on a run's wall time.
//! Target (issue 9): recording + publishing ≤ 10 % over the plain run.
//!
//! * `overhead/<scenario>/plain`: `sim::experiments::run`, no observer.
//! * `overhead/<scenario>/record`: + `run.mcap` (encoded on the loop's thread, written by the
//!   recorder's `mcap-io` thread).
//! * `overhead/<scenario>/record_live`: + iceoryx2 publisher + command server (`sim run
//!   --live`), nobody listening.
//!
//! Scenarios: `fig5_5` (the §5.2 three-axis force control, 120 Hz, the five-axis plant) and
//! `fig5_4` (§5.1 1-DOF through the firmware, 4.9 ms cycle, five-axis plant, 20 s).
//! `cargo bench -p sim --bench overhead -- --warm-up-time 1 --measurement-time 3`; the ratio
//! is `record_live / plain` of the medians.

use criterion::{Criterion, criterion_group, criterion_main};
use sim::experiments::Tee;
use sim::live::LivePublisher;
use sim::live::{CommandServer, command_service_name};
use sim::outputs::record::{RecordConfig, Recorder};
use sim::scenario::Scenario;

fn overhead(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("sim-bench-overhead-{}", std::process::id()));
    let path = dir.join("run.mcap");
    let mut g = c.benchmark_group("overhead");
    g.sample_size(10);
    for name in ["fig5_5", "fig5_4"] {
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
        let service = sim::live::default_service_name(&format!("bench-overhead-{name}"));
        let mut live = LivePublisher::new(&service).unwrap();
        let mut cmds = CommandServer::new(&command_service_name(&service)).unwrap();
        g.bench_function(format!("{name}/record_live"), |b| {
            b.iter(|| {
                let mut r = Recorder::start(&path, &sc, 1, RecordConfig::default()).unwrap();
                let mut obs = Tee(vec![&mut r, &mut live, &mut cmds]);
                sim::experiments::run_observed(&sc, 1, &mut |_| {}, &mut obs).unwrap();
                drop(obs);
                r.finish().unwrap()
            });
        });
    }
    g.finish();
    std::fs::remove_dir_all(&dir).ok();
}

criterion_group!(benches, overhead);
criterion_main!(benches);
