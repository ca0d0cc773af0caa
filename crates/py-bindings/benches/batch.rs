//! Batched kinematics through the binding's batch engine (`par_rows` over all cores, the
//! same row kernels the Python methods call), per configuration:
//! FK + J over 10^6 configurations (`Robot.fk_jacobian`) and `Robot.resolve_velocity`.
//! Targets (issue 10): <= 150 ns and <= 300 ns per configuration.
//!
//! `cargo bench -p py-bindings -- --warm-up-time 1 --measurement-time 3`. The numpy side
//! (conversion, allocation of the result arrays) is timed by `tools/bench_batch.py`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use irb6_py::kin::{fk_jacobian_row, velocity_row};
use irb6_py::par::par_rows;
use kinematics::{Irb6, VelocityConfig};
use std::hint::black_box;

const N: usize = 1_000_000;

fn configurations(n: usize) -> Vec<f64> {
    // Deterministic spread inside the joint ranges (and off the linkage dead points).
    let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let lo = [-2.8, -0.5, -0.25, -1.4, -3.0];
    let hi = [2.8, 0.6, 0.6, 1.4, 3.0];
    (0..n * 5)
        .map(|i| {
            let k = i % 5;
            lo[k] + (hi[k] - lo[k]) * next()
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let robot = Irb6::DEFAULT;
    let q = configurations(N);
    let mut t = vec![0.0; N * 16];
    let mut j = vec![0.0; N * 30];
    let mut g = c.benchmark_group("batch_1e6");
    g.sample_size(10);
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("fk_jacobian", |b| {
        b.iter(|| {
            par_rows(
                N,
                [(black_box(&q), 5, 5)],
                [(&mut t, 16), (&mut j, 30)],
                |[q], [t, j]| fk_jacobian_row(&robot, q, t, j),
            )
            .is_ok()
        });
    });
    let du = [10.0, -5.0, 20.0, 0.01, 0.02, -0.01];
    let cfg = VelocityConfig::DEFAULT;
    let (mut dq, mut m) = (vec![0.0; N * 5], vec![0.0; N * 5]);
    let (mut det, mut mu, mut damp) = (vec![0.0; N], vec![0.0; N], vec![0.0; N]);
    g.bench_function("resolve_velocity", |b| {
        b.iter(|| {
            par_rows(
                N,
                [(black_box(&q), 5, 5), (&du, 6, 0)],
                [
                    (&mut dq, 5),
                    (&mut m, 5),
                    (&mut det, 1),
                    (&mut mu, 1),
                    (&mut damp, 1),
                ],
                |[q, du], outs| velocity_row(&robot, &cfg, true, q, du, outs),
            )
            .is_ok()
        });
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
