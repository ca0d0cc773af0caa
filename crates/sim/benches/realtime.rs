//! Real-time factor benchmarks: the 1-DOF chapter-4 scenario (joint model, 2 s simulated).
//! Real-time factor = simulated seconds / median wall seconds.

use criterion::{Criterion, criterion_group, criterion_main};
use sim::robot::RobotFile;
use sim::scenario::Scenario;

fn one_dof(c: &mut Criterion) {
    let sc = Scenario::load("fig4_5").unwrap();
    let robot = RobotFile::irb6().unwrap();
    let v = sc.variants[1].clone(); // joint model, 20 mm/s
    c.bench_function("chapter4_fig4_5_joint_model_2s", |b| {
        b.iter(|| sim::chapter4::run_variant(&sc, &v, &robot, 1, &mut |_| {}).unwrap());
    });
}

criterion_group!(benches, one_dof);
criterion_main!(benches);
