//! The panels the run plots are made of: time series of the 1-DOF trace per variant, one
//! axis of the three-axis trace.

use plotters::prelude::*;

use super::style::color;
use crate::experiments::RunResult;
use crate::experiments::trace::{Row, Row3};

pub(super) type Getter = fn(&Row) -> f64;

pub(super) struct Series {
    pub(super) label: String,
    pub(super) get: Getter,
    pub(super) color: RGBColor,
    pub(super) width: u32,
}

/// The padded y range of `series`.
fn range(run: &RunResult, series: &[(usize, Getter)]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &(vi, g) in series {
        for r in &run.variants[vi].rows {
            let y = g(r);
            if y.is_finite() {
                lo = lo.min(y);
                hi = hi.max(y);
            }
        }
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.06).max(1e-9);
    (lo - pad, hi + pad)
}

/// One panel of a 1-DOF plot: `series` over time, the y range from their data.
pub(super) fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    run: &RunResult,
    caption: &str,
    y_label: &str,
    series: &[(usize, Series)],
    legend: SeriesLabelPosition,
) -> Result<(), String> {
    let t_max = run.scenario.duration_s;
    let gets: Vec<(usize, Getter)> = series.iter().map(|(v, s)| (*v, s.get)).collect();
    let (lo, hi) = range(run, &gets);
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(38)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..t_max, lo..hi)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(y_label)
        .label_style(("sans-serif", 14))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| e.to_string())?;
    for (vi, s) in series {
        let rows = &run.variants[*vi].rows;
        let step = (rows.len() / 4000).max(1);
        let c = s.color;
        let w = s.width;
        chart
            .draw_series(LineSeries::new(
                rows.iter().step_by(step).map(|r| (r.t_s, (s.get)(r))),
                c.stroke_width(w),
            ))
            .map_err(|e| e.to_string())?
            .label(s.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(w)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(legend)
        .draw()
        .map_err(|e| e.to_string())?;
    Ok(())
}

/// A light tint of `c` (reference curves).
pub(super) fn light(c: RGBColor) -> RGBColor {
    RGBColor(
        ((u16::from(c.0) + 2 * 255) / 3) as u8,
        ((u16::from(c.1) + 2 * 255) / 3) as u8,
        ((u16::from(c.2) + 2 * 255) / 3) as u8,
    )
}

/// The series `(name, getter, primary)` of every variant (light reference curves first).
pub(super) fn per_variant(run: &RunResult, parts: &[(&str, Getter, bool)]) -> Vec<(usize, Series)> {
    let mut v = Vec::new();
    for (i, r) in run.variants.iter().enumerate() {
        for &(name, g, primary) in parts {
            let c = color(i);
            v.push((
                i,
                Series {
                    label: if run.variants.len() > 1 {
                        format!("{name} — {}", r.variant.label)
                    } else {
                        name.to_owned()
                    },
                    get: g,
                    color: if primary { c } else { light(c) },
                    width: if primary { 2 } else { 3 },
                },
            ));
        }
    }
    // draw the light (reference) curves first
    v.sort_by_key(|(_, s)| s.width == 2);
    v
}

pub(super) type Getter3 = fn(&Row3, usize) -> f64;

/// Role of a three-axis series: 0 reference (light), 1 measured (full colour), 2 secondary
/// (full colour of the next palette entry, thin).
pub(super) type Role = u8;

/// One panel of a three-axis plot: axis `k` of every variant, `(name, getter, primary)`.
pub(super) fn panel3<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    run: &RunResult,
    caption: &str,
    y_label: &str,
    k: usize,
    parts: &[(&str, Getter3, Role)],
) -> Result<(), String> {
    let t_max = run.scenario.duration_s;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in &run.variants {
        for r in &v.axes {
            for &(_, g, _) in parts {
                let y = g(r, k);
                if y.is_finite() {
                    lo = lo.min(y);
                    hi = hi.max(y);
                }
            }
        }
    }
    if !(lo.is_finite() && hi.is_finite()) {
        (lo, hi) = (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.06).max(0.5);
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(34)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..t_max, (lo - pad)..(hi + pad))
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(y_label)
        .label_style(("sans-serif", 14))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| e.to_string())?;
    // references (light) first
    for role in [0, 2, 1] {
        for (i, v) in run.variants.iter().enumerate() {
            for &(name, g, p) in parts {
                if p != role {
                    continue;
                }
                let (c, w) = match p {
                    0 => (light(color(i)), 3),
                    1 => (color(i), 2),
                    _ => (color(i + 2), 1),
                };
                let step = (v.axes.len() / 4000).max(1);
                let label = if run.variants.len() > 1 {
                    format!("{name} — {}", v.variant.label)
                } else {
                    name.to_owned()
                };
                chart
                    .draw_series(LineSeries::new(
                        v.axes
                            .iter()
                            .step_by(step)
                            .map(|r| (r.t_s, g(r, k)))
                            .filter(|p| p.1.is_finite()),
                        c.stroke_width(w),
                    ))
                    .map_err(|e| e.to_string())?
                    .label(label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(w))
                    });
            }
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| e.to_string())?;
    Ok(())
}
