//! Soak of the circle on the tilted table (fig5_8 repeated, JR3 noise on): no fault, no NaN,
//! the force error and `f` bounded, the (unbounded, linear) drift of kp/kd pinned, memory flat (no allocation in the
//! steady-state loop, RSS flat). 90 s simulated by default; the full hour:
//! `cargo test --release -p sim --test soak -- --ignored --nocapture`.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

use sim::soak::{SoakReport, soak};

/// Counts every allocation of the process (the soak runs on the test's thread only).
struct Counting;
static ALLOCS: AtomicU64 = AtomicU64::new(0);

// Forwards to the system allocator and counts allocations.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(p, l) }
    }
}

#[global_allocator]
static A: Counting = Counting;

/// Runs the soak; returns the report and the allocations counted in each window (from the
/// window's start to its end, the window callback's own work excluded).
fn run(duration_s: f64, window_s: f64) -> (SoakReport, Vec<u64>) {
    let mut allocs = Vec::with_capacity(200);
    let mut last = ALLOCS.load(Ordering::Relaxed);
    let rep = soak(duration_s, window_s, 7, &mut |w| {
        let now = ALLOCS.load(Ordering::Relaxed);
        allocs.push(now - last);
        println!(
            "t {:7.1} s  kp {:.3e}  kd {:.3e}  f [{:.2}, {:.2}] mm  e_rms {:.3} N  e_max {:.2} N  dac {:.2} V  rss {:?} KiB",
            w.t_end_s,
            w.kp_max_abs_mm_per_n,
            w.kd_max_abs_mm_s_per_n,
            w.f_range_mm.0,
            w.f_range_mm.1,
            w.force_error_rms_n,
            w.force_error_max_abs_n,
            w.dac_max_abs_v,
            w.rss_kib
        );
        last = ALLOCS.load(Ordering::Relaxed);
    })
    .unwrap();
    (rep, allocs)
}

fn check(rep: &SoakReport, allocs: &[u64]) {
    assert_eq!(rep.faults, 0, "no fault");
    assert_eq!(rep.nan_cycles, 0, "no NaN");
    let w = &rep.windows;
    assert!(w.len() >= 3);
    // the path runs all along after the first window
    for x in &w[1..w.len() - 1] {
        assert!(x.path_cycles > 0, "{x:?}");
    }
    // the force error, f and the DACs stay within the first full window's band
    let r = &w[1];
    for x in &w[2..] {
        assert!(
            x.force_error_rms_n <= 1.5 * r.force_error_rms_n + 0.2,
            "force error {x:?}"
        );
        assert!(
            x.force_error_max_abs_n <= 1.5 * r.force_error_max_abs_n + 1.0,
            "{x:?}"
        );
        assert!(x.f_range_mm.0 >= r.f_range_mm.0 - 1.0 && x.f_range_mm.1 <= r.f_range_mm.1 + 1.0);
        assert!(x.dac_max_abs_v < 1.0);
    }
    // kp and kd are NOT bounded: they drift linearly with the noise (docs/errata/sim.md §11,
    // ≈ 6.3e-7 mm/N per s and ≈ 4.5e-9 mm·s/N per s over the hour). Pinned: the drift does not
    // exceed these rates (×2), i.e. does not accelerate.
    let last = &w[w.len() - 1];
    let span = last.t_end_s - r.t_end_s;
    assert!(
        last.kp_max_abs_mm_per_n <= r.kp_max_abs_mm_per_n + 1.1e-6 * span,
        "kp {last:?}"
    );
    assert!(
        last.kd_max_abs_mm_s_per_n <= r.kd_max_abs_mm_s_per_n + 1.5e-8 * span,
        "kd {last:?}"
    );
    // memory flat: nothing allocated per cycle once running (the first window holds the
    // set-up), RSS does not grow
    assert!(
        allocs[1..].iter().all(|&a| a == 0),
        "allocations per window {allocs:?}"
    );
    if let (Some(a), Some(b)) = (w[1].rss_kib, w[w.len() - 1].rss_kib) {
        assert!(b <= a + 1024, "RSS grew from {a} to {b} KiB");
    }
}

#[test]
fn soak_90_s_of_circles_stays_bounded_and_flat() {
    let (rep, allocs) = run(90.0, 15.0);
    check(&rep, &allocs);
}

#[test]
#[ignore = "one hour simulated: cargo test --release -p sim --test soak -- --ignored --nocapture"]
fn soak_one_hour() {
    let t0 = std::time::Instant::now();
    let (rep, allocs) = run(3600.0, 300.0);
    println!(
        "one hour simulated in {:.1} s wall, {} cycles, {} faults",
        t0.elapsed().as_secs_f64(),
        rep.cycles,
        rep.faults
    );
    check(&rep, &allocs);
}
