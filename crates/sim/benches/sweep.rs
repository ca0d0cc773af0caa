//! Sweep throughput (runs per second) on all cores, through `sim::studies::sweep` as `sim sweep` runs
//! it (no recording, no traces written, no plots: metrics only).
//!
//! * `sweep_1dof_6s`: 8 runs of a 6 s §5.1 firmware run (fig5_2's first variant with the table
//!   50 mm below the start so contact comes at 2.5 s; the shipped 1-DOF scenarios are 14–20 s),
//!   impedance `k` over 8 values. Target ≥ 50 runs/s on the 2-core machine.
//! * `sweep_3axis_fig5_5`: 4 runs of fig5_5 (4.5 s, §5.2 three-axis firmware), path speed
//!   over 4 values.
//!
//! Criterion reports `thrpt` in elements/s = runs/s.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use sim::studies::sweep::{ParamValues, SweepSpec};

fn jobs() -> usize {
    std::thread::available_parallelism().map_or(1, usize::from)
}

/// The 6 s 1-DOF sweep of the benchmark (also used by the README figure).
fn one_dof_spec(n: usize) -> SweepSpec {
    let mut s = SweepSpec::new("fig5_2");
    s.variant = Some(0);
    s.add("duration_s", ParamValues::parse("6.0").unwrap());
    s.add("surface.position_mm", ParamValues::parse("50.0").unwrap());
    s.add(
        "controller.impedance.2",
        ParamValues::parse(&format!("linspace(3, 10, {n})")).unwrap(),
    );
    s
}

fn sweeps(c: &mut Criterion) {
    let mut g = c.benchmark_group("sweep");
    g.sample_size(10);
    let n = 8;
    let spec = one_dof_spec(n);
    let first = spec.run(jobs(), &|_, _| {}).unwrap();
    assert!(first.rows.iter().all(|r| r.error.is_none()));
    assert!(
        first
            .rows
            .iter()
            .all(|r| r.metric("contact_time_s").is_some_and(|t| t < 3.0))
    );
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("sweep_1dof_6s", |b| {
        b.iter(|| spec.run(jobs(), &|_, _| {}).unwrap());
    });
    let mut s3 = SweepSpec::new("fig5_5");
    s3.add(
        "task.path_speed_mm_s",
        ParamValues::parse("50, 75, 100, 125").unwrap(),
    );
    s3.metric = "three_axis.mean_force_sliding_n[1]".into();
    g.throughput(Throughput::Elements(4));
    g.bench_function("sweep_3axis_fig5_5", |b| {
        b.iter(|| s3.run(jobs(), &|_, _| {}).unwrap());
    });
    g.finish();
}

criterion_group!(benches, sweeps);
criterion_main!(benches);
