//! Load-robust timing: minimum over many short batches (ns per update).
use mrac::*;
use std::hint::black_box;
use std::time::Instant;

fn settled(cfg: AxisConfig, dt: f64) -> (AxisController, f64) {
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

fn min_batch(mut f: impl FnMut(u32)) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..2000 {
        let t = Instant::now();
        for k in 0..200u32 {
            f(k);
        }
        best = best.min(t.elapsed().as_nanos() as f64 / 200.0);
    }
    best
}

fn main() {
    let dt = 1.0 / 120.0;
    let (mut a, f) = settled(AxisConfig::thesis_sec4(), dt);
    let t1 = min_batch(|k| {
        black_box(a.step(black_box(f + f64::from(k & 7) * 1e-3), black_box(dt)));
    });
    let mut cfg = AxisConfig::thesis_sec5_2();
    cfg.force_filter = Butterworth::lowpass(3, 5.0, 120.0).unwrap();
    let (z, fz) = settled(cfg, dt);
    let mut c3 =
        CartesianForceController::new([cfg; 3], [0.0, 0.0, 29.0], CartesianContact::PerAxis)
            .unwrap();
    *c3.axis_mut(Axis::Z) = z;
    let t3 = min_batch(|k| {
        let n = f64::from(k & 7) * 1e-3;
        black_box(c3.step(black_box([n, -n, fz + n]), black_box(dt)));
    });
    let mut bw = Butterworth::lowpass(3, 5.0, 120.0).unwrap();
    let tb = min_batch(|k| {
        black_box(bw.step(black_box(f64::from(k & 7))));
    });
    println!("min-batch: axis {t1:.1} ns, 3-axis {t3:.1} ns, butterworth {tb:.1} ns");
}
