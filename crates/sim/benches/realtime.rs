//! Real-time factor benchmarks.
//!
//! * `chapter4_fig4_5_joint_model_2s`: the 1-DOF chapter-4 scenario (joint model, 2 s, at the
//!   converged 0.125 ms controller / 25 µs joint-model steps).
//! * `fig5_4_firmware_twin_20s`: the §5.1 1-DOF experiment, the real firmware (4.9 ms cycle)
//!   against the emulated PC and the full five-axis plant, 20 s.
//! * `twin_five_axes_10s`: the emulated PC + plant, all five axes moving (LM628 position
//!   moves through the power stages, motors, elastic transmissions, resolver modules and
//!   encoder counts; mechanics, contact and JR3 at 2 kHz), 10 s simulated.
//!
//! Real-time factor = simulated seconds / median wall seconds.

use criterion::{Criterion, criterion_group, criterion_main};
use sim::scenario::Scenario;
use twin::drive::{P_ONLY, init_channels, move_to};
use twin::robot::RobotFile;
use twin::{Twin, TwinConfig};

fn one_dof(c: &mut Criterion) {
    let sc = Scenario::load("fig4_5").unwrap();
    let robot = RobotFile::irb6().unwrap();
    let v = sc.variants[1].clone(); // joint model, 20 mm/s
    c.bench_function("chapter4_fig4_5_joint_model_2s", |b| {
        b.iter(|| {
            sim::experiments::chapter4_model::run_variant(&sc, &v, &robot, 1, &mut |_| {}).unwrap()
        });
    });
}

fn five_axes(c: &mut Criterion) {
    let mut cfg = TwinConfig::new().unwrap();
    cfg.motor0_deg = [0.0, 0.0, -300.0, 0.0, 0.0];
    let mut g = c.benchmark_group("twin");
    g.sample_size(10);
    g.bench_function("twin_five_axes_10s", |b| {
        b.iter(|| {
            let mut t = Twin::new(&cfg).unwrap();
            init_channels(t.bus_mut(), 5, P_ONLY).unwrap();
            for ch in 0..5 {
                move_to(t.bus_mut(), ch, 3000 * (ch as i32 + 1), 900.0, 9000.0).unwrap();
            }
            let t0 = t.bus().now_ns();
            t.advance_to_ns(t0 + 10_000_000_000).unwrap();
            t.state()
        });
    });
    g.finish();
}

fn firmware_one_dof(c: &mut Criterion) {
    let sc = Scenario::load("fig5_4").unwrap();
    let robot = RobotFile::irb6().unwrap();
    let v = sc.variants[1].clone(); // 40 mm/s, Fr steps, 20 s
    let mut g = c.benchmark_group("firmware");
    g.sample_size(10);
    g.bench_function("fig5_4_firmware_twin_20s", |b| {
        b.iter(|| {
            sim::experiments::firmware_1dof::run_variant(&sc, &v, &robot, 1, &mut |_| {}).unwrap()
        });
    });
    g.finish();
}

criterion_group!(benches, one_dof, five_axes, firmware_one_dof);
criterion_main!(benches);
