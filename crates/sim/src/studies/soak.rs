//! Soak: the circle of Figs. 5.8–5.9 on the 3° tilted table, with the JR3 noise of the twin
//! (20 mV rms), repeated for a long simulated time (the path sweeps as many turns as fit), in
//! a **streaming** loop: nothing per cycle is kept, only per-window statistics (one
//! [`SoakWindow`] per `window_s`), so memory stays flat for any length.
//!
//! What it checks ([`SoakReport`]): no fault, no non-finite value, the adaptive parameters
//! (`kp`, `kd`, `f` of the z axis, the force error) bounded and not drifting from window to
//! window; the caller measures memory (RSS from `/proc/self/statm`, allocation counts).
//! `tests/soak.rs` runs 90 s by default and the full hour with
//! `cargo test --release -p sim --test soak -- --ignored`, each twice: with the thesis's
//! law (kp, kd drift linearly, `docs/errata/sim.md` §14) and with the σ-modification
//! [`ROBUST`] (kp, kd bounded), via [`soak_with`].

use crate::error::SimError;
use crate::experiments::rig::fw_err;
use crate::scenario::{AdaptiveRobustness, Scenario};
use crate::studies::faults::Base;

/// The robust setting of the soak: leakage σ = 0.1 1/s on the `kp`, `kd` integrals (none on
/// `f`, so no steady force bias), no extra bounds. `1/σ = 10 s` is 100× the force
/// transient's time constant `1/(ζω) = 0.1 s` of fig5_8 and longer than its 9 s run, so the
/// figure barely changes, while the drift `ṙ ≈ 6.3e-7 mm/N per s` of the thesis law settles
/// at `≈ ṙ/σ ≈ 6e-6 mm/N` within a few `1/σ` (`docs/errata/sim.md` §14).
pub const ROBUST: AdaptiveRobustness = AdaptiveRobustness {
    leakage: mrac::Leakage::gains_only(0.1),
    integrator_bounds: [mrac::Bounds::UNBOUNDED; 3],
};

/// Statistics of one window of the soak.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SoakWindow {
    /// Experiment time at the window's end, s.
    pub t_end_s: f64,
    /// Largest |kp| of the z axis in the window, mm/N.
    pub kp_max_abs_mm_per_n: f64,
    /// Largest |kd| of the z axis, mm·s/N.
    pub kd_max_abs_mm_s_per_n: f64,
    /// Range of the adaptive position `f` of the z axis, mm: (min, max).
    pub f_range_mm: (f64, f64),
    /// RMS of the filtered force error `F_z − fR_z`, N.
    pub force_error_rms_n: f64,
    /// Largest |F_z − fR_z|, N.
    pub force_error_max_abs_n: f64,
    /// Largest |DAC|, V.
    pub dac_max_abs_v: f64,
    /// Cycles with the path running.
    pub path_cycles: usize,
    /// Resident set size at the window's end, KiB (`None` off Linux).
    pub rss_kib: Option<u64>,
}

/// The whole soak.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SoakReport {
    /// Simulated experiment time, s.
    pub simulated_s: f64,
    /// Cycles run.
    pub cycles: usize,
    /// Faults the firmware logged.
    pub faults: u64,
    /// Cycles with a non-finite record value or DAC voltage.
    pub nan_cycles: usize,
    /// Per-window statistics.
    pub windows: Vec<SoakWindow>,
}

/// Resident set size of this process, KiB (Linux `/proc/self/statm`; `None` elsewhere).
/// Allocates nothing (a stack buffer), so it may run inside an allocation-counted loop.
#[must_use]
pub fn rss_kib() -> Option<u64> {
    use std::io::Read as _;
    let mut f = std::fs::File::open("/proc/self/statm").ok()?;
    let mut buf = [0u8; 128];
    let n = f.read(&mut buf).ok()?;
    let text = std::str::from_utf8(buf.get(..n)?).ok()?;
    let pages: u64 = text.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4)
}

/// `fig5_8` with the circle repeated for `duration_s` (its path sweep set to the turns that
/// fit after the path delay) and the run length set to it.
///
/// # Errors
/// If the built-in scenario lacks its task or circle (cannot happen for `fig5_8`).
pub fn soak_scenario(duration_s: f64) -> Result<Scenario, SimError> {
    let mut sc = Scenario::load("fig5_8")?;
    let mut task = sc.task.ok_or_else(|| fw_err("fig5_8 has no task"))?;
    let Some(firmware::Path::Circle {
        center_offset_mm,
        speed_mm_s,
        ..
    }) = task.path
    else {
        return Err(fw_err("fig5_8 has no circle"));
    };
    let r = center_offset_mm[0].hypot(center_offset_mm[1]);
    let turns_s = (duration_s - task.path_delay_s - 2.0).max(1.0);
    task.path = Some(firmware::Path::Circle {
        center_offset_mm,
        sweep_rad: speed_mm_s * turns_s / r,
        speed_mm_s,
    });
    sc.task = Some(task);
    sc.duration_s = duration_s;
    Ok(sc)
}

/// Runs the soak for `duration_s` simulated, one window per `window_s`; `on_window` sees
/// each window as it closes (progress, memory probes). The per-cycle loop allocates nothing.
///
/// # Errors
/// Set-up or plant errors.
pub fn soak(
    duration_s: f64,
    window_s: f64,
    seed: u64,
    on_window: &mut dyn FnMut(&SoakWindow),
) -> Result<SoakReport, SimError> {
    soak_with(
        duration_s,
        window_s,
        seed,
        AdaptiveRobustness::default(),
        on_window,
    )
}

/// [`soak`] with the adaptive laws' robustness setting (leakage, integrator bounds)
/// replaced by `robustness` (`AdaptiveRobustness::default()`: the thesis law).
///
/// # Errors
/// Set-up or plant errors.
pub fn soak_with(
    duration_s: f64,
    window_s: f64,
    seed: u64,
    robustness: AdaptiveRobustness,
    on_window: &mut dyn FnMut(&SoakWindow),
) -> Result<SoakReport, SimError> {
    let mut sc = soak_scenario(duration_s)?;
    sc.robustness = robustness;
    let dt = sc.controller_dt_s;
    let mut b = Base::setup(&sc, seed)?;
    let n = (duration_s / dt).round() as usize;
    let per_window = ((window_s / dt).round() as usize).max(1);
    let mut rep = SoakReport {
        windows: Vec::with_capacity(n / per_window + 1),
        ..SoakReport::default()
    };
    let mut w = SoakWindow {
        f_range_mm: (f64::INFINITY, f64::NEG_INFINITY),
        ..SoakWindow::default()
    };
    let (mut sq, mut cnt) = (0.0, 0usize);
    for k in 0..n {
        let (rec, _) = b.step()?;
        let finite = rec.kp_mm_per_n.iter().all(|v| v.is_finite())
            && rec.kd_mm_s_per_n.iter().all(|v| v.is_finite())
            && rec.xc_mm.iter().all(|v| v.is_finite())
            && rec.force_filtered_n.iter().all(|v| v.is_finite());
        let mut dac_max = 0.0_f64;
        let mut dac_ok = true;
        for ch in 0..5 {
            let v = b.twin().bus().dac_output_v(ch).unwrap_or(0.0);
            dac_ok &= v.is_finite();
            dac_max = dac_max.max(v.abs());
        }
        if !(finite && dac_ok) {
            rep.nan_cycles += 1;
        }
        w.kp_max_abs_mm_per_n = w.kp_max_abs_mm_per_n.max(rec.kp_mm_per_n[2].abs());
        w.kd_max_abs_mm_s_per_n = w.kd_max_abs_mm_s_per_n.max(rec.kd_mm_s_per_n[2].abs());
        w.f_range_mm = (
            w.f_range_mm.0.min(rec.f_mm[2]),
            w.f_range_mm.1.max(rec.f_mm[2]),
        );
        w.dac_max_abs_v = w.dac_max_abs_v.max(dac_max);
        if rec.flags & firmware::flags::PATH_RUNNING != 0 {
            w.path_cycles += 1;
            let e = rec.force_filtered_n[2] - rec.force_ref_n[2];
            sq += e * e;
            cnt += 1;
            w.force_error_max_abs_n = w.force_error_max_abs_n.max(e.abs());
        }
        if (k + 1) % per_window == 0 || k + 1 == n {
            w.t_end_s = (k + 1) as f64 * dt;
            w.force_error_rms_n = if cnt > 0 {
                (sq / cnt as f64).sqrt()
            } else {
                0.0
            };
            w.rss_kib = rss_kib();
            on_window(&w);
            rep.windows.push(w);
            w = SoakWindow {
                f_range_mm: (f64::INFINITY, f64::NEG_INFINITY),
                ..SoakWindow::default()
            };
            (sq, cnt) = (0.0, 0);
        }
    }
    rep.simulated_s = n as f64 * dt;
    rep.cycles = n;
    rep.faults = b.firmware().fault_log().total();
    Ok(rep)
}
