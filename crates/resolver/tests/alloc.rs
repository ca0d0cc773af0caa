//! Counting global allocator: the hot paths (all step paths, encoder edges, serial port,
//! comparator, module) allocate nothing.

use testkit::alloc::allocations_here as allocs;

// per thread: only the measuring test's own allocations count (the harness and the other
// tests run on other threads)
#[global_allocator]
static GLOBAL: testkit::alloc::Counting = testkit::alloc::Counting;

use resolver::{Ad2s90, Ad2s90Params, ModuleParams, ResolverModule, ResolverParams, SignalPath};

#[test]
fn hot_paths_do_not_allocate() {
    let params = ModuleParams {
        resolver: ResolverParams {
            amplitude_mismatch: 0.01,
            noise_rms_v: 0.01,
            ..ResolverParams::default()
        },
        path: SignalPath::Envelope,
        ..ModuleParams::default()
    };
    let mut m = ResolverModule::new(params, 0.0).unwrap();
    let mut c = Ad2s90::locked_at(Ad2s90Params::default(), 0.0).unwrap();
    let mut sink = 0i64;
    let before = allocs();
    for k in 1..=20_000u32 {
        let th = 0.002 * f64::from(k) + 1e-7 * f64::from(k * k);
        let out = m.step(th, 50e-6).unwrap();
        sink += i64::from(out.converter.counts_delta);
        let out = m.step_carrier(th, 5e-6).unwrap();
        sink += i64::from(out.converter.angle_12bit);
        let o = c.step(th * 40.0, 50e-6).unwrap(); // saturating, too
        sink += i64::from(o.counts_delta);
        for e in c.last_edges() {
            sink += e.count;
        }
        m.serial_set_cs(false);
        m.serial_set_sclk(false);
        m.serial_set_sclk(true);
        m.serial_set_cs(true);
        m.reset_comparator();
    }
    let after = allocs();
    assert_eq!(after - before, 0, "allocations in the hot path");
    assert_ne!(sink, 0);
}

#[test]
fn the_counter_sees_allocations() {
    let before = allocs();
    let v: Vec<u64> = std::hint::black_box(vec![1, 2, 3]);
    assert!(allocs() > before);
    drop(v);
}
