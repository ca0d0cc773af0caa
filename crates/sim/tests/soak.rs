//! Soak of the circle on the tilted table (fig5_8 repeated, JR3 noise on): no fault, no NaN,
//! the force error and `f` bounded, memory flat (no allocation in the steady-state loop, RSS
//! flat), each run twice: (a) the thesis law — the (unbounded, linear) drift of kp/kd pinned —
//! and (b) the σ-modification `sim::studies::soak::ROBUST` — kp/kd bounded (the last third of the
//! windows no higher than the middle third, and below `r̄/σ` plus the early value).
//! 90 s simulated by default; the full hour:
//! `cargo test --release -p sim --test soak -- --ignored --nocapture`.

use sim::scenario::AdaptiveRobustness;
use sim::studies::soak::{ROBUST, SoakReport, soak_with};

// counts every allocation of the process (the soak runs on the test's thread only)
#[global_allocator]
static GLOBAL: testkit::alloc::Counting = testkit::alloc::Counting;

/// Runs the soak; returns the report and the allocations counted in each window (from the
/// window's start to its end, the window callback's own work excluded).
fn run(duration_s: f64, window_s: f64, robust: AdaptiveRobustness) -> (SoakReport, Vec<usize>) {
    let mut allocs = Vec::with_capacity(200);
    let mut last = testkit::alloc::allocations_in_process();
    println!("leakage {:?}", robust.leakage);
    let rep = soak_with(duration_s, window_s, 7, robust, &mut |w| {
        let now = testkit::alloc::allocations_in_process();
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
        last = testkit::alloc::allocations_in_process();
    })
    .unwrap();
    (rep, allocs)
}

/// Largest ever drift rate of the thesis law allowed below (×≈2 the measured hour's rate).
const KP_DRIFT_MAX: f64 = 1.1e-6;
const KD_DRIFT_MAX: f64 = 1.5e-8;

fn check(rep: &SoakReport, allocs: &[usize]) {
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

/// (a) The thesis law: kp and kd are NOT bounded, they drift linearly with the noise
/// (docs/errata/sim.md §14, ≈ 6.3e-7 mm/N per s and ≈ 4.5e-9 mm·s/N per s over the hour).
/// Pinned: they do grow, but not faster than these rates (×2), i.e. do not accelerate.
fn check_thesis_drift(rep: &SoakReport) {
    let w = &rep.windows;
    let (r, last) = (&w[1], &w[w.len() - 1]);
    let span = last.t_end_s - r.t_end_s;
    assert!(
        last.kp_max_abs_mm_per_n <= r.kp_max_abs_mm_per_n + KP_DRIFT_MAX * span,
        "kp {last:?}"
    );
    assert!(
        last.kd_max_abs_mm_s_per_n <= r.kd_max_abs_mm_s_per_n + KD_DRIFT_MAX * span,
        "kd {last:?}"
    );
    assert!(
        last.kp_max_abs_mm_per_n > 1.5 * r.kp_max_abs_mm_per_n,
        "the drift: {w:?}"
    );
}

fn max_of(
    w: &[sim::studies::soak::SoakWindow],
    f: impl Fn(&sim::studies::soak::SoakWindow) -> f64,
) -> f64 {
    w.iter().map(f).fold(0.0, f64::max)
}

/// (b) With leakage σ: kp, kd bounded. The last third of the windows with the path running
/// all along is no higher than the middle third (+5 %), and below the analytic bound: the integral of `dI/dt = r − σI` stays
/// within `r̄/σ` of the drift-free value, `r̄` the thesis law's drift rate bound, on top of
/// the thesis run's own early value (which includes the proportional terms). The thesis's
/// last value is far above.
fn check_bounded(rep: &SoakReport, thesis: &SoakReport) {
    // the first window holds the approach and impact, the last the end of the path
    let w = &rep.windows[1..rep.windows.len() - 1];
    let n = w.len();
    let (mid, last) = (&w[n / 3..2 * n / 3], &w[2 * n / 3..]);
    let sigma_kp = ROBUST.leakage.kp_per_s;
    let sigma_kd = ROBUST.leakage.kd_per_s;
    let t1 = &thesis.windows[1];
    let t_last = &thesis.windows[thesis.windows.len() - 1];
    for (name, get, drift, sigma, early, thesis_last) in [
        (
            "kp",
            (|x: &sim::studies::soak::SoakWindow| x.kp_max_abs_mm_per_n) as fn(&_) -> f64,
            KP_DRIFT_MAX,
            sigma_kp,
            t1.kp_max_abs_mm_per_n,
            t_last.kp_max_abs_mm_per_n,
        ),
        (
            "kd",
            |x: &sim::studies::soak::SoakWindow| x.kd_max_abs_mm_s_per_n,
            KD_DRIFT_MAX,
            sigma_kd,
            t1.kd_max_abs_mm_s_per_n,
            t_last.kd_max_abs_mm_s_per_n,
        ),
    ] {
        let (m, l) = (max_of(mid, get), max_of(last, get));
        assert!(
            l <= 1.05 * m,
            "{name}: last third {l:e} > middle third {m:e}"
        );
        let bound = early + drift / sigma;
        assert!(
            l <= bound,
            "{name}: {l:e} above the analytic bound {bound:e}"
        );
        println!(
            "{name}: middle third {m:.3e}, last third {l:.3e}, bound {bound:.3e}, thesis law's last {thesis_last:.3e}"
        );
        assert!(
            l < thesis_last,
            "{name}: leakage does not lower it: {l:e} vs {thesis_last:e}"
        );
    }
}

#[test]
fn soak_90_s_of_circles_stays_bounded_and_flat() {
    let (thesis, allocs) = run(90.0, 10.0, AdaptiveRobustness::default());
    check(&thesis, &allocs);
    check_thesis_drift(&thesis);
    let (robust, allocs) = run(90.0, 10.0, ROBUST);
    check(&robust, &allocs);
    check_bounded(&robust, &thesis);
}

#[test]
#[ignore = "one hour simulated: cargo test --release -p sim --test soak -- --ignored --nocapture"]
fn soak_one_hour() {
    let t0 = std::time::Instant::now();
    let (rep, allocs) = run(3600.0, 300.0, AdaptiveRobustness::default());
    println!(
        "thesis law: one hour simulated in {:.1} s wall, {} cycles, {} faults",
        t0.elapsed().as_secs_f64(),
        rep.cycles,
        rep.faults
    );
    check(&rep, &allocs);
    check_thesis_drift(&rep);
    let t0 = std::time::Instant::now();
    let (robust, allocs) = run(3600.0, 300.0, ROBUST);
    println!(
        "σ-modification: one hour simulated in {:.1} s wall, {} cycles, {} faults",
        t0.elapsed().as_secs_f64(),
        robust.cycles,
        robust.faults
    );
    check(&robust, &allocs);
    check_bounded(&robust, &rep);
}
