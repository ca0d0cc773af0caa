//! Benchmarks: one axis update, and the 3-axis update including three Butterworth filters.
//! Run: `cargo bench -p mrac -- --warm-up-time 1 --measurement-time 3`.

use criterion::{Criterion, criterion_group, criterion_main};
use mrac::{
    AxisConfig, AxisController, Butterworth, CartesianContact, CartesianForceController,
    Discretisation,
};
use std::hint::black_box;

/// Bring an axis into steady contact with a 64 N/mm spring so the benchmark measures the
/// contact path (reference model + adaptation + impedance filter).
fn settled_axis(cfg: AxisConfig, dt: f64) -> (AxisController, f64) {
    let mut a = AxisController::new(cfg, 29.0).unwrap();
    let mut x = 29.0;
    for n in 0..4000 {
        let f = if x > 30.0 { 64.0 * (x - 30.0) } else { 0.0 };
        x = a
            .step_tracking(f, 29.0 + 20.0 * dt * f64::from(n), dt)
            .xc_mm;
    }
    (a, 64.0 * (x - 30.0))
}

fn benches(c: &mut Criterion) {
    let dt = 1.0 / 120.0;
    for (name, method) in [
        ("axis_update_euler", Discretisation::Euler),
        ("axis_update_exact_zoh", Discretisation::ExactZoh),
    ] {
        let mut cfg = AxisConfig::thesis_sec4();
        cfg.impedance_method = method;
        cfg.reference_method = method;
        let (mut a, f) = settled_axis(cfg, dt);
        let mut k = 0u32;
        c.bench_function(name, |b| {
            b.iter(|| {
                k = k.wrapping_add(1);
                let noise = f64::from(k & 7) * 1e-3;
                black_box(a.step(black_box(f + noise), black_box(dt)))
            });
        });
    }

    let mut cfg = AxisConfig::thesis_sec5_2();
    cfg.force_filter = Butterworth::lowpass(3, 5.0, 120.0).unwrap();
    let (z, fz) = settled_axis(cfg, dt);
    let mut c3 =
        CartesianForceController::new([cfg; 3], [0.0, 0.0, 29.0], CartesianContact::PerAxis)
            .unwrap();
    *c3.axis_mut(mrac::Axis::Z) = z;
    let mut k = 0u32;
    c.bench_function("cartesian_3axis_update_with_butterworth", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let noise = f64::from(k & 7) * 1e-3;
            black_box(c3.step(black_box([noise, -noise, fz + noise]), black_box(dt)))
        });
    });
}

criterion_group!(mrac_benches, benches);
criterion_main!(mrac_benches);
