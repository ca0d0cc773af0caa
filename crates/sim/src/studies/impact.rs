//! Impact compensation on the twin (beyond the thesis): calibration of the impact model from
//! impact runs, and the approach-speed series plain vs compensated.
//!
//! **Calibration** ([`calibrate`]): the plain §5.1 firmware scheme is run at two approach speeds
//! `v_lo < v_hi` that both keep contact. The force the adaptive law sees, `F = fR − e`, is
//! aligned at the contact sample of each run; the difference divided by `v_hi − v_lo` is the
//! speed-proportional part of the impact transient, per mm/s (the course to `fR` common to both
//! runs cancels). An ARX(2, 3, 0) model driven by a unit impulse at the sample after contact is
//! fitted to it by least squares ([`crate::studies::identify::estimate`]) → [`mrac::ImpactModel`].
//!
//! **Series** ([`speed_series`]): for each approach speed, the first variant of a
//! `firmware_1dof` scenario runs until 3 s after contact, plain and with the calibrated
//! compensator; per run the peak contact force, the time out of contact after the first touch
//! (a bounce) and the final force error are reported, and [`plot_series`] draws them.

use std::path::Path;

use mrac::{ImpactConfig, ImpactModel};
use serde::Serialize;
use twin::robot::RobotFile;

use crate::error::SimError;
use crate::experiments::trace::Row;
use crate::scenario::Scenario;
use crate::studies::identify::{ArxOrders, estimate};

/// One run of the approach-speed series.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ImpactRun {
    /// Approach speed, mm/s.
    pub speed_mm_s: f64,
    /// Whether the compensator was on.
    pub compensated: bool,
    /// Time of the first physical contact, s.
    pub contact_s: Option<f64>,
    /// Peak contact force (plant, unfiltered, at the cycle samples) after contact, N.
    pub peak_force_n: f64,
    /// Peak of the force the adaptive law saw (`fR − e`), N.
    pub peak_law_force_n: f64,
    /// Total time with zero contact force after the first contact, s (0 = contact kept).
    pub lost_s: f64,
    /// `|F − fR|` at the end of the run, N.
    pub final_error_n: f64,
}

impl ImpactRun {
    /// Contact was made and never lost.
    #[must_use]
    pub fn kept_contact(&self) -> bool {
        self.contact_s.is_some() && self.lost_s == 0.0
    }
}

/// Seconds simulated after the nominal contact time.
pub const AFTER_CONTACT_S: f64 = 3.0;

/// Runs the first variant of `sc` (a `firmware_1dof` scenario) at `speed_mm_s`, with
/// `impact` compensation (or plain), until [`AFTER_CONTACT_S`] after the nominal contact.
///
/// # Errors
/// Configuration or run errors of [`crate::experiments::firmware_1dof::run_variant`].
pub fn run_at_speed(
    sc: &Scenario,
    speed_mm_s: f64,
    impact: Option<ImpactConfig>,
    robot: &RobotFile,
    seed: u64,
) -> Result<(ImpactRun, Vec<Row>), SimError> {
    if !(speed_mm_s.is_finite() && speed_mm_s > 0.0) {
        return Err(SimError::Config {
            component: "impact",
            message: format!("approach speed {speed_mm_s} mm/s must be finite and > 0"),
        });
    }
    let mut sc = sc.clone();
    sc.impact = impact;
    sc.force_steps.clear();
    sc.duration_s = sc.surface_mm / speed_mm_s + AFTER_CONTACT_S;
    let mut v = sc
        .variants
        .first()
        .cloned()
        .ok_or_else(|| SimError::Config {
            component: "impact",
            message: "scenario has no variant".into(),
        })?;
    v.speed_mm_s = speed_mm_s;
    let rows = crate::experiments::firmware_1dof::run_variant(&sc, &v, robot, seed, &mut |_| {})?;
    let first = rows.iter().position(|r| r.force_n > 0.0);
    let dt = sc.controller_dt_s;
    let (mut peak, mut peak_law, mut lost) = (0.0_f64, 0.0_f64, 0_usize);
    if let Some(i0) = first {
        for r in &rows[i0..] {
            peak = peak.max(r.force_n);
            peak_law = peak_law.max(r.fr_n - r.e_n);
            if r.force_n <= 0.0 {
                lost += 1;
            }
        }
    }
    let last = rows.last().copied().unwrap_or_default();
    Ok((
        ImpactRun {
            speed_mm_s,
            compensated: impact.is_some(),
            contact_s: first.map(|i| rows[i].t_s),
            peak_force_n: peak,
            peak_law_force_n: peak_law,
            lost_s: lost as f64 * dt,
            final_error_n: (last.force_n - last.fr_n).abs(),
        },
        rows,
    ))
}

/// A calibrated impact model with its evidence.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// The fitted model.
    pub model: ImpactModel,
    /// The measured speed-proportional transient, N per mm/s, from the sample after contact.
    pub measured_per_mm_s: Vec<f64>,
    /// The model's impulse response over the same samples.
    pub model_per_mm_s: Vec<f64>,
    /// The two calibration speeds, mm/s.
    pub speeds_mm_s: (f64, f64),
}

/// Calibrates the impact model from plain runs at `v_lo` and `v_hi` (see the module docs),
/// over `window_s` after contact.
///
/// # Errors
/// Run errors, a run without contact, `v_lo ≥ v_hi`, or an identification error (reported as
/// [`SimError::Config`]); an unstable fit is rejected by [`ImpactConfig::new`] later.
pub fn calibrate(
    sc: &Scenario,
    v_lo: f64,
    v_hi: f64,
    window_s: f64,
    robot: &RobotFile,
    seed: u64,
) -> Result<Calibration, SimError> {
    let bad = |m: String| SimError::Config {
        component: "impact calibration",
        message: m,
    };
    if !(v_lo > 0.0 && v_hi > v_lo && v_hi.is_finite()) {
        return Err(bad(format!(
            "need 0 < v_lo < v_hi, got {v_lo}, {v_hi} mm/s"
        )));
    }
    let n = (window_s / sc.controller_dt_s).round() as usize;
    if !(window_s.is_finite() && n >= 10) {
        return Err(bad(format!("window {window_s} s must hold ≥ 10 cycles")));
    }
    let law_force = |v: f64| -> Result<Vec<f64>, SimError> {
        let (_, rows) = run_at_speed(sc, v, None, robot, seed)?;
        let c = rows
            .iter()
            .position(|r| r.in_contact)
            .ok_or_else(|| bad(format!("no contact at {v} mm/s")))?;
        let f: Vec<f64> = rows[c + 1..].iter().map(|r| r.fr_n - r.e_n).collect();
        if f.len() < n {
            return Err(bad(format!(
                "run at {v} mm/s ends {} cycles after contact",
                f.len()
            )));
        }
        Ok(f[..n].to_vec())
    };
    let (lo, hi) = (law_force(v_lo)?, law_force(v_hi)?);
    let d: Vec<f64> = hi
        .iter()
        .zip(&lo)
        .map(|(h, l)| (h - l) / (v_hi - v_lo))
        .collect();
    // the system is at rest before the impulse: two leading zeros are its initial conditions
    let mut u = vec![0.0; n + 2];
    u[2] = 1.0;
    let mut y = vec![0.0, 0.0];
    y.extend_from_slice(&d);
    let e = estimate(
        &u,
        &y,
        sc.controller_dt_s,
        ArxOrders {
            na: 2,
            nb: 3,
            nk: 0,
        },
    )
    .map_err(|e| bad(e.to_string()))?;
    let model = ImpactModel {
        b: [e.model.b[0], e.model.b[1], e.model.b[2]],
        a: [e.model.a[0], e.model.a[1]],
    };
    let model_per_mm_s = (0..n).map(|k| model.impulse(k)).collect();
    Ok(Calibration {
        model,
        measured_per_mm_s: d,
        model_per_mm_s,
        speeds_mm_s: (v_lo, v_hi),
    })
}

/// Runs every speed plain and compensated with `cfg`.
///
/// # Errors
/// Run errors.
pub fn speed_series(
    sc: &Scenario,
    speeds_mm_s: &[f64],
    cfg: ImpactConfig,
    robot: &RobotFile,
    seed: u64,
) -> Result<Vec<(ImpactRun, ImpactRun)>, SimError> {
    speeds_mm_s
        .iter()
        .map(|&v| {
            let plain = run_at_speed(sc, v, None, robot, seed)?.0;
            let comp = run_at_speed(sc, v, Some(cfg), robot, seed)?.0;
            Ok((plain, comp))
        })
        .collect()
}

/// Draws the series: peak contact force and time out of contact against approach speed,
/// plain vs compensated (PNG).
///
/// # Errors
/// [`SimError::Output`].
pub fn plot_series(series: &[(ImpactRun, ImpactRun)], path: &Path) -> Result<(), SimError> {
    use plotters::prelude::*;
    crate::outputs::plot::register_font();
    let draw = || -> Result<(), String> {
        let root = BitMapBackend::new(path, (crate::outputs::plot::W, 800)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (top, bottom) = root.split_vertically(400);
        let vmax = series.iter().map(|s| s.0.speed_mm_s).fold(0.0, f64::max) * 1.05;
        let vmin = series
            .iter()
            .map(|s| s.0.speed_mm_s)
            .fold(f64::INFINITY, f64::min)
            * 0.95;
        type Get = fn(&ImpactRun) -> f64;
        let panels: [(&DrawingArea<_, _>, &str, &str, Get); 2] = [
            (
                &top,
                "peak contact force after impact (plain vs impact-compensated)",
                "peak force, N",
                |r| r.peak_force_n,
            ),
            (
                &bottom,
                "time out of contact after the first touch (0 = contact kept)",
                "lost contact, s",
                |r| r.lost_s,
            ),
        ];
        for (area, caption, ylab, get) in panels {
            let hi = series
                .iter()
                .flat_map(|(p, c)| [get(p), get(c)])
                .fold(0.0, f64::max)
                .max(1e-3)
                * 1.1;
            let mut ch = ChartBuilder::on(area)
                .caption(caption, ("sans-serif", 20))
                .margin(12)
                .x_label_area_size(38)
                .y_label_area_size(70)
                .build_cartesian_2d(vmin..vmax, 0.0..hi)
                .map_err(|e| e.to_string())?;
            ch.configure_mesh()
                .x_desc("approach speed, mm/s")
                .y_desc(ylab)
                .draw()
                .map_err(|e| e.to_string())?;
            for (k, label) in [(0, "plain (thesis)"), (1, "impact-compensated")] {
                let c = crate::outputs::plot::color(k);
                let pts: Vec<(f64, f64)> = series
                    .iter()
                    .map(|(p, q)| {
                        let r = if k == 0 { p } else { q };
                        (r.speed_mm_s, get(r))
                    })
                    .collect();
                ch.draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
                    .map_err(|e| e.to_string())?
                    .label(label)
                    .legend(move |(x, y)| {
                        PathElement::new([(x, y), (x + 18, y)], c.stroke_width(2))
                    });
                ch.draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled())))
                    .map_err(|e| e.to_string())?;
            }
            ch.configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())
    };
    draw().map_err(|m| SimError::Output {
        path: path.to_owned(),
        message: m,
    })
}
