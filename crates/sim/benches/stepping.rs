//! Speed of the stepping API (`sim::experiments::stepping::Stepper`, the core of the Python
//! `irb6.sim.ContactEnv`): one step = one 4.9 ms firmware cycle of the §5.1 1-DOF scenario
//! (`fig5_2`: the real firmware in its external mode, the emulated PC and the five-axis plant
//! at 50 µs). Targets (issue 18): ≥ 20 000 steps/s on one core, i.e. ≥ 100× real time
//! (20 000 × 4.9 ms = 98 s of twin per second).
//!
//! * `stepping/fig5_2/1000_steps`: 1 000 steps of an approach (0.1 mm per cycle) from a
//!   started episode (the reset is outside the timing); steps/s = 1000 / time, real-time
//!   ratio = steps/s × 0.0049 s.
//! * `stepping/fig5_2/reset`: one `Stepper::reset` (twin and firmware start-up).
//! * `stepping/fig5_5/1000_steps`: the same on the 3-axis stepper (`Stepper3`, §5.2 `fig5_5`:
//!   one step = one 8.33 ms cycle, `XC` in base axes by velocity control; the duration set to
//!   10 s), an approach of 0.004 mm per cycle (4 mm: it stays off the table, 5 mm below);
//!   real-time ratio = steps/s × 0.00833 s.
//!
//! `cargo bench -p sim --bench stepping -- --warm-up-time 1 --measurement-time 5`.

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use sim::experiments::stepping::Stepper;
use sim::experiments::stepping3::Stepper3;
use sim::scenario::Scenario;

const STEPS: u64 = 1000;

fn stepping(c: &mut Criterion) {
    let sc = Scenario::load("fig5_2").unwrap();
    let mut g = c.benchmark_group("stepping");
    g.sample_size(20);
    g.throughput(Throughput::Elements(STEPS));
    g.bench_function("fig5_2/1000_steps", |b| {
        b.iter_batched(
            || Stepper::reset(&sc, 0, 7, 0.5).unwrap(),
            |(mut st, mut o)| {
                for _ in 0..STEPS {
                    o = st.step(o.xc_mm + 0.1).unwrap().observation;
                }
                o
            },
            BatchSize::PerIteration,
        );
    });
    g.throughput(Throughput::Elements(1));
    g.bench_function("fig5_2/reset", |b| {
        b.iter(|| Stepper::reset(&sc, 0, 7, 0.5).unwrap());
    });
    let mut sc3 = Scenario::load("fig5_5").unwrap();
    sc3.duration_s = 10.0; // 1 200 cycles: room for the 1 000 steps
    g.throughput(Throughput::Elements(STEPS));
    g.bench_function("fig5_5/1000_steps", |b| {
        b.iter_batched(
            || Stepper3::reset(&sc3, 0, 7, 0.5).unwrap(),
            |(mut st, mut o)| {
                for _ in 0..STEPS {
                    let x = o.xc_mm;
                    o = st.step([x[0], x[1], x[2] - 0.004]).unwrap().observation;
                }
                o
            },
            BatchSize::PerIteration,
        );
    });
    g.finish();
}

criterion_group!(benches, stepping);
criterion_main!(benches);
