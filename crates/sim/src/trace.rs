//! Per-sample traces of a run (one row per controller cycle) and their CSV form.

use std::fmt::Write as _;

/// One controller cycle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Row {
    /// Time, s.
    pub t_s: f64,
    /// Reference force `Fr`, N.
    pub fr_n: f64,
    /// Measured contact force (what the controller read, before its filter), N.
    pub force_n: f64,
    /// Filtered force used by the controller, N.
    pub force_filtered_n: f64,
    /// Prescribed force course `Fr − em`, N.
    pub fr_minus_em_n: f64,
    /// Force error `e`, N.
    pub e_n: f64,
    /// Reference-model output `em`, N.
    pub em_n: f64,
    /// `ė`, N/s.
    pub e_dot_n_s: f64,
    /// `ėm`, N/s.
    pub em_dot_n_s: f64,
    /// Adaptive `f`, mm.
    pub f_mm: f64,
    /// Adaptive `kp`, mm/N.
    pub kp_mm_per_n: f64,
    /// Adaptive `kd`, mm·s/N.
    pub kd_mm_s_per_n: f64,
    /// Adaptive reference `Xr` (3.8), mm.
    pub xr_mm: f64,
    /// Control trajectory `Xc`, mm.
    pub xc_mm: f64,
    /// Actual position `Xm`, mm.
    pub xm_mm: f64,
    /// Contact flag of the controller.
    pub in_contact: bool,
}

/// CSV header matching [`to_csv`].
pub const CSV_HEADER: &str = "t_s,fr_n,force_n,force_filtered_n,fr_minus_em_n,e_n,em_n,e_dot_n_s,em_dot_n_s,f_mm,kp_mm_per_n,kd_mm_s_per_n,xr_mm,xc_mm,xm_mm,in_contact";

/// The trace as CSV text (full `f64` precision, so a CSV round trip is exact).
#[must_use]
pub fn to_csv(rows: &[Row]) -> String {
    let mut s = String::with_capacity(rows.len() * 200 + 200);
    s.push_str(CSV_HEADER);
    s.push('\n');
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.t_s,
            r.fr_n,
            r.force_n,
            r.force_filtered_n,
            r.fr_minus_em_n,
            r.e_n,
            r.em_n,
            r.e_dot_n_s,
            r.em_dot_n_s,
            r.f_mm,
            r.kp_mm_per_n,
            r.kd_mm_s_per_n,
            r.xr_mm,
            r.xc_mm,
            r.xm_mm,
            u8::from(r.in_contact)
        );
    }
    s
}
