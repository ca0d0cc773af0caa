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

/// One controller cycle of a §5.2 three-axis run (firmware convention: forces the tool exerts
/// on the environment in base axes, pressing down is `F_z < 0`; positions in base axes).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Row3 {
    /// Time, s.
    pub t_s: f64,
    /// Contact force of the plant (noise-free), N.
    pub force_n: [f64; 3],
    /// Filtered force the firmware used, N.
    pub force_filtered_n: [f64; 3],
    /// Reference force, N.
    pub fr_n: [f64; 3],
    /// Tool point of the plant (the simulated arm, elastic transmissions and sag included), mm
    /// — not the firmware's forward kinematics of its read-back joints (`StateRecord::x_mm`).
    pub plant_x_mm: [f64; 3],
    /// Desired (commanded) point: approach ramp, then the path, mm.
    pub x_desired_mm: [f64; 3],
    /// Control trajectory `XC` sent to the pseudo-inverse, mm.
    pub xc_mm: [f64; 3],
    /// Whether the firmware's path was running.
    pub path_running: bool,
    /// Contact flag of the firmware.
    pub in_contact: bool,
}

/// CSV header matching [`to_csv3`].
pub const CSV3_HEADER: &str = "t_s,fx_n,fy_n,fz_n,fx_filtered_n,fy_filtered_n,fz_filtered_n,frx_n,fry_n,frz_n,plant_x_mm,plant_y_mm,plant_z_mm,xd_mm,yd_mm,zd_mm,xc_mm,yc_mm,zc_mm,path_running,in_contact";

/// A three-axis trace as CSV text (full `f64` precision).
#[must_use]
pub fn to_csv3(rows: &[Row3]) -> String {
    let mut s = String::with_capacity(rows.len() * 300 + 300);
    s.push_str(CSV3_HEADER);
    s.push('\n');
    for r in rows {
        let mut first = true;
        for v in [
            r.t_s,
            r.force_n[0],
            r.force_n[1],
            r.force_n[2],
            r.force_filtered_n[0],
            r.force_filtered_n[1],
            r.force_filtered_n[2],
            r.fr_n[0],
            r.fr_n[1],
            r.fr_n[2],
            r.plant_x_mm[0],
            r.plant_x_mm[1],
            r.plant_x_mm[2],
            r.x_desired_mm[0],
            r.x_desired_mm[1],
            r.x_desired_mm[2],
            r.xc_mm[0],
            r.xc_mm[1],
            r.xc_mm[2],
        ] {
            if !first {
                s.push(',');
            }
            first = false;
            let _ = write!(s, "{v}");
        }
        let _ = writeln!(
            s,
            ",{},{}",
            u8::from(r.path_running),
            u8::from(r.in_contact)
        );
    }
    s
}
