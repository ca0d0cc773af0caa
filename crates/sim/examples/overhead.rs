//! Overhead of recording (MCAP writer thread) and live publishing (iceoryx2) on a run's wall
//! time, minimum of several runs each: `cargo run --release -p sim --example overhead [SCENARIO]`
//! (default `fig5_4`, the firmware against the full five-axis twin).

use std::time::Instant;

use sim::live::LivePublisher;
use sim::observe::Tee;
use sim::record::{RecordConfig, Recorder};
use sim::scenario::Scenario;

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
    let name = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "fig5_4".to_owned());
    let sc = Scenario::load(&name).unwrap();
    let dir = std::env::temp_dir().join(format!("sim-overhead-{}", std::process::id()));
    let path = dir.join("run.mcap");
    let plain = min_of(5, || {
        sim::run::run(&sc, 1, &mut |_| {}).unwrap();
    });
    let mut waits = 0;
    let rec = min_of(5, || {
        let mut r = Recorder::start(&path, &sc, 1, RecordConfig::default()).unwrap();
        sim::run::run_observed(&sc, 1, &mut |_| {}, &mut r).unwrap();
        waits = r.finish().unwrap().queue_full_waits;
    });
    let service = sim::live::default_service_name(&format!("overhead-{name}"));
    let both = min_of(5, || {
        let mut r = Recorder::start(&path, &sc, 1, RecordConfig::default()).unwrap();
        let mut l = LivePublisher::new(&service).unwrap();
        sim::run::run_observed(&sc, 1, &mut |_| {}, &mut Tee(vec![&mut r, &mut l])).unwrap();
        r.finish().unwrap();
    });
    let pct = |x: f64| 100.0 * (x / plain - 1.0);
    println!("{name}: plain {plain:.3} s");
    println!(
        "  + MCAP recording        {rec:.3} s ({:+.1} %, queue-full waits {waits})",
        pct(rec)
    );
    println!(
        "  + recording + iceoryx2  {both:.3} s ({:+.1} %)",
        pct(both)
    );
    std::fs::remove_dir_all(&dir).ok();
}
