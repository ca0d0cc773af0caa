//! Counting global allocator: the hot paths (all step paths, encoder edges, serial port,
//! comparator, module) allocate nothing.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // Per-thread: only the measuring test's own allocations count (the harness and the other
    // tests run on other threads).
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn allocs() -> usize {
    ALLOCS.with(Cell::get)
}

// SAFETY: forwards to the system allocator, only counting calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            ALLOCS.with(|a| a.set(a.get() + 1));
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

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
    COUNTING.with(|c| c.set(true));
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
    COUNTING.with(|c| c.set(false));
    let after = allocs();
    assert_eq!(after - before, 0, "allocations in the hot path");
    assert_ne!(sink, 0);
}

#[test]
fn the_counter_sees_allocations() {
    let before = allocs();
    COUNTING.with(|c| c.set(true));
    let v: Vec<u64> = std::hint::black_box(vec![1, 2, 3]);
    COUNTING.with(|c| c.set(false));
    assert!(allocs() > before);
    drop(v);
}
