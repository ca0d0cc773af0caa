//! Load-robust real-time factors (minimum wall time of several runs; the criterion medians on
//! a shared 2-core machine include other processes' load):
//! `cargo run --release -p sim --example rtf`.

use std::time::Instant;

use sim::scenario::Scenario;
use twin::drive::{P_ONLY, init_channels, move_to};
use twin::robot::RobotFile;
use twin::{Twin, TwinConfig};

fn min_of(n: usize, mut f: impl FnMut()) -> f64 {
    (0..n)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let robot = RobotFile::irb6().unwrap();
    let mut cfg = TwinConfig::new().unwrap();
    cfg.motor0_deg = [0.0, 0.0, -300.0, 0.0, 0.0];
    let w = min_of(7, || {
        let mut t = Twin::new(&cfg).unwrap();
        init_channels(t.bus_mut(), 5, P_ONLY).unwrap();
        for ch in 0..5 {
            move_to(t.bus_mut(), ch, 3000 * (ch as i32 + 1), 900.0, 9000.0).unwrap();
        }
        let t0 = t.bus().now_ns();
        t.advance_to_ns(t0 + 10_000_000_000).unwrap();
    });
    println!(
        "five-axis twin, 10 s: {:.1} ms → {:.0}× real time",
        w * 1e3,
        10.0 / w
    );
    let sc = Scenario::load("fig4_5").unwrap();
    let v = sc.variants[1].clone();
    let w = min_of(7, || {
        sim::experiments::chapter4_model::run_variant(&sc, &v, &robot, 1, &mut |_| {}).unwrap();
    });
    println!(
        "chapter-4 1-DOF (joint model), 2 s: {:.1} ms → {:.0}× real time",
        w * 1e3,
        2.0 / w
    );
    let sc = Scenario::load("fig5_4").unwrap();
    let v = sc.variants[1].clone();
    let w = min_of(5, || {
        sim::experiments::firmware_1dof::run_variant(&sc, &v, &robot, 1, &mut |_| {}).unwrap();
    });
    println!(
        "§5.1 firmware + twin 1-DOF, 20 s: {:.1} ms → {:.0}× real time",
        w * 1e3,
        20.0 / w
    );
}
