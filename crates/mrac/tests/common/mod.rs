//! Shared test helpers: an ideal position loop (`X = XC`) against an in-test spring surface.
#![allow(dead_code)]

use mrac::{AxisController, AxisState};

/// In-test environment (3.2): `F = kE (X − xE)` while `X > xE`, else 0.
#[derive(Clone, Copy, Debug)]
pub struct Spring {
    pub k_e_n_per_mm: f64,
    pub x_e_mm: f64,
}

impl Spring {
    pub fn force_n(&self, x_mm: f64) -> f64 {
        if x_mm > self.x_e_mm {
            self.k_e_n_per_mm * (x_mm - self.x_e_mm)
        } else {
            0.0
        }
    }
}

/// Result of a closed-loop run.
#[derive(Clone, Copy, Debug)]
pub struct Run {
    pub last: AxisState,
    /// RMS of `e − em` over the contact phase, N.
    pub rms_e_minus_em_n: f64,
    /// Smallest position reached after contact was made, mm.
    pub min_x_after_contact_mm: f64,
    /// Whether the force ever fell to zero after contact was made (contact lost).
    pub lost_contact: bool,
    /// Time of first contact, s.
    pub t_contact_s: f64,
}

/// Approach from `x_start_mm` at `speed_mm_s` (the free-motion trajectory f(0)), ideal position
/// loop, for `t_end_s`. `on_step(t, &mut axis)` may change references online.
pub fn run_ideal(
    axis: &mut AxisController,
    env: Spring,
    x_start_mm: f64,
    speed_mm_s: f64,
    dt_s: f64,
    t_end_s: f64,
    mut on_step: impl FnMut(f64, &mut AxisController),
) -> Run {
    let mut x = x_start_mm;
    let steps = (t_end_s / dt_s).round() as u64;
    let mut sum_sq = 0.0;
    let mut count = 0u64;
    let mut min_x = f64::INFINITY;
    let mut lost = false;
    let mut t_contact = f64::NAN;
    let mut last = axis.state();
    for n in 0..steps {
        let t = n as f64 * dt_s;
        on_step(t, axis);
        let f = env.force_n(x);
        let s = axis.step_tracking(f, x_start_mm + speed_mm_s * t, dt_s);
        x = s.xc_mm; // ideal position loop X = XC
        if s.in_contact {
            if t_contact.is_nan() {
                t_contact = t;
            }
            let d = s.e_n - s.em_n;
            sum_sq += d * d;
            count += 1;
            min_x = min_x.min(x);
            if f == 0.0 {
                lost = true;
            }
        }
        last = s;
    }
    Run {
        last,
        rms_e_minus_em_n: (sum_sq / count.max(1) as f64).sqrt(),
        min_x_after_contact_mm: min_x,
        lost_contact: lost,
        t_contact_s: t_contact,
    }
}
