//! Benchmarks: one converter step (envelope and ideal-angle paths) and five converters at
//! 20 kHz for 10 s of simulated time (targets: ≤ 20 ns per step, ≤ 20 ms for the 10 s run).

use core::f64::consts::TAU;
use criterion::{Criterion, criterion_group, criterion_main};
use resolver::{Ad2s90, Ad2s90Params, Envelope};
use std::hint::black_box;

const DT: f64 = 50e-6;

fn one_step(c: &mut Criterion) {
    // Inputs: a shaft turning at 6 rev per 4096 steps (29.3 rev/s), precomputed and periodic,
    // so only the converter is timed and the input sequence wraps around seamlessly.
    let n = 4096;
    let rps = 6.0 / (n as f64 * DT);
    let thetas: Vec<f64> = (0..n).map(|k| TAU * rps * DT * k as f64).collect();
    let envs: Vec<Envelope> = thetas
        .iter()
        .map(|th| Envelope {
            sin_v: 2.4 * th.sin(),
            cos_v: 2.4 * th.cos(),
        })
        .collect();

    let mut conv = Ad2s90::locked_at(Ad2s90Params::default(), 0.0).expect("params");
    for e in &envs {
        conv.step_envelope(*e, DT).expect("step"); // lock onto the motion first
    }
    let mut k = 0usize;
    c.bench_function("ad2s90_step_envelope", |b| {
        b.iter(|| {
            k = (k + 1) & (n - 1);
            black_box(conv.step_envelope(black_box(envs[k]), DT).expect("step"))
        });
    });

    let mut conv = Ad2s90::locked_at(Ad2s90Params::default(), 0.0).expect("params");
    let mut k = 0usize;
    let mut turns = 0.0;
    for &t in &thetas {
        conv.step(t, DT).expect("step");
    }
    turns += TAU * 6.0;
    c.bench_function("ad2s90_step_angle", |b| {
        b.iter(|| {
            k = (k + 1) & (n - 1);
            if k == 0 {
                turns += TAU * 6.0;
            }
            black_box(conv.step(black_box(turns + thetas[k]), DT).expect("step"))
        });
    });
}

fn five_converters(c: &mut Criterion) {
    let mut g = c.benchmark_group("five_converters_20khz_10s");
    g.sample_size(10);
    g.bench_function("angle_path", |b| {
        b.iter(|| {
            let mut convs = [Ad2s90::locked_at(Ad2s90Params::default(), 0.0).expect("params"); 5];
            let mut sum = 0i64;
            for k in 1..=200_000u32 {
                let t = f64::from(k) * DT;
                for (i, cv) in convs.iter_mut().enumerate() {
                    let th = TAU * (5.0 + i as f64) * t;
                    sum += i64::from(cv.step(th, DT).expect("step").counts_delta);
                }
            }
            black_box(sum)
        });
    });
    g.bench_function("envelope_path", |b| {
        b.iter(|| {
            let mut convs = [Ad2s90::locked_at(Ad2s90Params::default(), 0.0).expect("params"); 5];
            let mut sum = 0i64;
            // Rotating phasors instead of trig per sample keep the inputs cheap.
            let mut ph = [(0.0f64, 1.0f64); 5];
            let rot: [(f64, f64); 5] =
                core::array::from_fn(|i| (TAU * (5.0 + i as f64) * DT).sin_cos());
            for _ in 0..200_000u32 {
                for (i, cv) in convs.iter_mut().enumerate() {
                    let (s, co) = ph[i];
                    let (rs, rc) = rot[i];
                    ph[i] = (s * rc + co * rs, co * rc - s * rs);
                    let env = Envelope {
                        sin_v: 2.4 * ph[i].0,
                        cos_v: 2.4 * ph[i].1,
                    };
                    sum += i64::from(cv.step_envelope(env, DT).expect("step").counts_delta);
                }
            }
            black_box(sum)
        });
    });
    g.finish();
}

criterion_group!(benches, one_step, five_converters);
criterion_main!(benches);
