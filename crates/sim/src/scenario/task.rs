//! The `[task]` table of a `firmware_3axis` scenario (§5.2: reference force, path, gains, the
//! PID baseline) and the adaptive laws' robustness settings of `[controller]`.

use std::ops::Range;

use super::check::{Ctx, list6, pos};
use super::raw::{RawController, RawTask};
use super::{AdaptiveRobustness, Task3};
use crate::error::SimError;

/// The validated `[task]` table.
pub(super) fn parse_task(cx: &Ctx<'_>, t: &RawTask) -> Result<Task3, SimError> {
    let bad = |span: Range<usize>, field: &str, value: String, unit, reason| SimError::Invalid {
        file: cx.file.to_owned(),
        line: cx.line(&span),
        field: format!("task.{field}"),
        value,
        unit,
        reason,
    };
    let r = t.reference_n.get_ref().0;
    if !r.iter().all(|x| x.is_finite() && x.abs() <= 220.0) {
        return Err(bad(
            t.reference_n.span(),
            "reference_n",
            list6(&r),
            "N",
            "components must be finite and within the JR3 range ±220 N",
        ));
    }
    let speed = match &t.path_speed_mm_s {
        Some(v) => Some(cx.check(
            v,
            "task.path_speed_mm_s",
            "mm/s",
            |x| x > 0.0 && x <= 500.0,
            "must be in (0, 500] mm/s",
        )?),
        None => None,
    };
    let path = match (&t.line_mm, &t.circle_center_offset_mm) {
        (Some(_), Some(c)) => {
            return Err(bad(
                c.span(),
                "circle_center_offset_mm",
                list6(&c.get_ref().0),
                "mm",
                "give either line_mm or a circle, not both",
            ));
        }
        (Some(l), None) => {
            let d = l.get_ref().0;
            if !d.iter().all(|x| x.is_finite() && x.abs() <= 500.0) {
                return Err(bad(
                    l.span(),
                    "line_mm",
                    list6(&d),
                    "mm",
                    "components must be finite and within ±500 mm",
                ));
            }
            Some(firmware::Path::Line {
                delta_mm: d,
                speed_mm_s: speed.unwrap_or(100.0),
            })
        }
        (None, Some(c)) => {
            let o = c.get_ref().0;
            if !o.iter().all(|x| x.is_finite() && x.abs() <= 300.0) || o[0].hypot(o[1]) < 1.0 {
                return Err(bad(
                    c.span(),
                    "circle_center_offset_mm",
                    list6(&o),
                    "mm",
                    "must be finite, within ±300 mm, radius ≥ 1 mm",
                ));
            }
            let sweep = match &t.circle_sweep_deg {
                Some(v) => cx.check(
                    v,
                    "task.circle_sweep_deg",
                    "deg",
                    |x| x != 0.0 && x.abs() <= 3600.0,
                    "must be non-zero and within ±3600°",
                )?,
                None => 360.0,
            };
            Some(firmware::Path::Circle {
                center_offset_mm: o,
                sweep_rad: sweep.to_radians(),
                speed_mm_s: speed.unwrap_or(30.0),
            })
        }
        (None, None) => None,
    };
    let delay = match &t.path_delay_s {
        Some(v) => cx.check(v, "task.path_delay_s", "s", |x| x >= 0.0, "must be ≥ 0")?,
        None => 1.0,
    };
    let gains = match &t.gains {
        Some(g) => {
            let a = g.get_ref().0;
            if !a.iter().all(|x| x.is_finite() && *x > 0.0) {
                return Err(bad(
                    g.span(),
                    "gains",
                    list6(&a),
                    "[a1, a2, b1, b2, c1, c2, wp, wd]",
                    "all gains must be finite and > 0",
                ));
            }
            mrac::MracGains {
                a1: a[0],
                a2: a[1],
                b1: a[2],
                b2: a[3],
                c1: a[4],
                c2: a[5],
                wp: a[6],
                wd: a[7],
            }
        }
        None => mrac::MracGains::THESIS_SEC5_2,
    };
    let lateral = match &t.lateral_impedance {
        Some(v) => cx.check3(v, "task.lateral_impedance")?,
        None => [1.0, 6.32, 10.0],
    };
    let pid = match &t.pid {
        Some(v) => {
            let a = v.get_ref().0;
            if !a.iter().all(|x| x.is_finite() && *x >= 0.0) || a[3] <= 0.0 {
                return Err(bad(
                    v.span(),
                    "pid",
                    list6(&a),
                    "[mm/N, mm/(N·s), mm·s/N, mm, s]",
                    "gains must be finite and ≥ 0, the output limit > 0",
                ));
            }
            a
        }
        None => [0.05, 0.5, 0.0, 50.0, 0.0],
    };
    let thr = match &t.pid_contact_threshold_n {
        Some(v) => cx.check(v, "task.pid_contact_threshold_n", "N", pos, "must be > 0")?,
        None => 1.0,
    };
    Ok(Task3 {
        reference_n: r,
        path,
        path_delay_s: delay,
        gains,
        lateral_impedance: lateral,
        pid,
        pid_contact_threshold_n: thr,
    })
}

/// `[controller] leakage_per_s = [σ_f, σ_kp, σ_kd]` (finite, ≥ 0, ≤ 1000 1/s) and
/// `integrator_limits = [f mm, kp mm/N, kd mm·s/N]` (> 0, `inf` allowed).
pub(super) fn parse_robustness(
    cx: &Ctx<'_>,
    c: &RawController,
) -> Result<AdaptiveRobustness, SimError> {
    let mut r = AdaptiveRobustness::default();
    if let Some(v) = &c.leakage_per_s {
        let a = v.get_ref().0;
        if !a
            .iter()
            .all(|x| x.is_finite() && (0.0..=1000.0).contains(x))
        {
            return Err(SimError::Invalid {
                file: cx.file.to_owned(),
                line: cx.line(&v.span()),
                field: "controller.leakage_per_s".to_owned(),
                value: list6(&a),
                unit: "[1/s, 1/s, 1/s] (f, kp, kd)",
                reason: "leakage rates must be finite and in [0, 1000] 1/s",
            });
        }
        r.leakage = mrac::Leakage {
            f_per_s: a[0],
            kp_per_s: a[1],
            kd_per_s: a[2],
        };
    }
    if let Some(v) = &c.integrator_limits {
        let a = v.get_ref().0;
        if !a.iter().all(|x| !x.is_nan() && *x > 0.0) {
            return Err(SimError::Invalid {
                file: cx.file.to_owned(),
                line: cx.line(&v.span()),
                field: "controller.integrator_limits".to_owned(),
                value: list6(&a),
                unit: "[mm, mm/N, mm·s/N] (f, kp, kd)",
                reason: "integrator limits must be > 0 (inf: unbounded)",
            });
        }
        r.integrator_bounds = a.map(mrac::Bounds::symmetric);
    }
    Ok(r)
}
