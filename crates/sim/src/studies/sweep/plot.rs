//! Summary plots of a sweep (plotters, the font and colours of [`crate::outputs::plot`]): one numeric
//! parameter → the metric over it (one line per variant); two → a heat map of the metric over
//! both (grid: cells; random: coloured dots), one per variant. Other sweeps get no plot.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::table::SweepResult;
use crate::error::SimError;
use crate::outputs::plot::{color, register_font};

const W: u32 = 900;
const H: u32 = 600;

fn slug(s: &str) -> String {
    let o: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    o.trim_matches('_').to_owned()
}

/// Draws the summary plots into `dir` and returns the files.
///
/// # Errors
/// [`SimError::Output`] if drawing or encoding fails.
pub fn draw(res: &SweepResult, dir: &Path) -> Result<Vec<PathBuf>, SimError> {
    // the parameters that take more than one value (a constant override is no axis)
    let vary: Vec<usize> = (0..res.spec.params.len())
        .filter(|&k| {
            res.rows
                .iter()
                .any(|r| r.values.get(k) != res.rows[0].values.get(k))
        })
        .collect();
    let np = vary.len();
    let numeric = |k: usize| {
        res.rows
            .iter()
            .all(|r| SweepResult::param_f64(r, vary[k]).is_some())
    };
    let metric = &res.spec.metric;
    let mut files = Vec::new();
    let out = |p: &Path, e: String| SimError::Output {
        path: p.to_path_buf(),
        message: e,
    };
    if np == 1 && numeric(0) {
        let p = dir.join(format!("sweep_{}.png", slug(metric)));
        line(res, vary[0], &p).map_err(|e| out(&p, e))?;
        files.push(p);
    } else if np == 2 && numeric(0) && numeric(1) {
        let vars = res.variants();
        for (i, v) in vars.iter().enumerate() {
            let p = if vars.len() == 1 {
                dir.join(format!("sweep_{}.png", slug(metric)))
            } else {
                dir.join(format!("sweep_{}_{i}_{}.png", slug(metric), slug(v)))
            };
            heat(res, v, (vary[0], vary[1]), &p).map_err(|e| out(&p, e))?;
            files.push(p);
        }
    }
    Ok(files)
}

fn bounds(xs: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in xs.filter(|x| x.is_finite()) {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.06).max(1e-9 * (1.0 + hi.abs()));
    (lo - pad, hi + pad)
}

fn line(res: &SweepResult, kx: usize, path: &Path) -> Result<(), String> {
    register_font();
    let m = &res.spec.metric;
    let root = BitMapBackend::new(path, (W, H)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let pts = |v: &str| -> Vec<(f64, f64)> {
        res.rows
            .iter()
            .filter(|r| r.variant == v)
            .filter_map(|r| Some((SweepResult::param_f64(r, kx)?, r.metric(m)?)))
            .filter(|(_, y)| y.is_finite())
            .collect()
    };
    let vars = res.variants();
    let all: Vec<(f64, f64)> = vars.iter().flat_map(|v| pts(v)).collect();
    let (x0, x1) = bounds(all.iter().map(|p| p.0));
    let (y0, y1) = bounds(all.iter().map(|p| p.1));
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "{}: {m} over {}",
                res.scenario_name, res.spec.params[kx].path
            ),
            ("sans-serif", 20),
        )
        .margin(14)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(res.spec.params[kx].path.as_str())
        .y_desc(m.as_str())
        .label_style(("sans-serif", 14))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| e.to_string())?;
    for (i, v) in vars.iter().enumerate() {
        let mut p = pts(v);
        p.sort_by(|a, b| a.0.total_cmp(&b.0));
        let c = color(i);
        chart
            .draw_series(LineSeries::new(p.clone(), c.stroke_width(2)))
            .map_err(|e| e.to_string())?
            .label(v.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        chart
            .draw_series(p.into_iter().map(|q| Circle::new(q, 4, c.filled())))
            .map_err(|e| e.to_string())?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

/// Blue (0) → yellow (1), a viridis-like ramp.
fn ramp(t: f64) -> RGBColor {
    const C: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * 4.0;
    let i = (x.floor() as usize).min(3);
    let f = x - i as f64;
    let a = C[i];
    let b = C[i + 1];
    RGBColor(
        (a.0 + f * (b.0 - a.0)) as u8,
        (a.1 + f * (b.1 - a.1)) as u8,
        (a.2 + f * (b.2 - a.2)) as u8,
    )
}

fn heat(
    res: &SweepResult,
    variant: &str,
    (kx, ky): (usize, usize),
    path: &Path,
) -> Result<(), String> {
    register_font();
    let m = &res.spec.metric;
    let rows: Vec<(f64, f64, f64)> = res
        .rows
        .iter()
        .filter(|r| r.variant == variant)
        .filter_map(|r| {
            Some((
                SweepResult::param_f64(r, kx)?,
                SweepResult::param_f64(r, ky)?,
                r.metric(m).unwrap_or(f64::NAN),
            ))
        })
        .collect();
    let grid = matches!(res.spec.mode, super::spec::Mode::Grid);
    let (zlo, zhi) = {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for z in rows.iter().map(|r| r.2).filter(|z| z.is_finite()) {
            lo = lo.min(z);
            hi = hi.max(z);
        }
        if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) }
    };
    let t = |z: f64| {
        if zhi > zlo {
            (z - zlo) / (zhi - zlo)
        } else {
            0.5
        }
    };
    let root = BitMapBackend::new(path, (W, H)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (main, bar) = root.split_horizontally(W - 110);
    let title = format!(
        "{}{}: {m}",
        res.scenario_name,
        if variant.is_empty() {
            String::new()
        } else {
            format!(" [{variant}]")
        }
    );
    let (px, py) = (&res.spec.params[kx].path, &res.spec.params[ky].path);
    if grid {
        heat_grid(&main, &rows, title, (px, py), &t)?;
    } else {
        heat_scatter(&main, &rows, title, (px, py), &t)?;
    }
    colour_bar(&bar, zlo, zhi)?;
    root.present().map_err(|e| e.to_string())
}

/// A grid sweep's heat map: one cell per grid point, on the index lattice, labelled with the
/// values; `t` maps the metric to the colour ramp.
fn heat_grid<DB: DrawingBackend>(
    main: &DrawingArea<DB, plotters::coord::Shift>,
    rows: &[(f64, f64, f64)],
    title: String,
    (px, py): (&String, &String),
    t: &dyn Fn(f64) -> f64,
) -> Result<(), String> {
    // one cell per grid point, on the index lattice, labelled with the values
    let mut xs: Vec<f64> = rows.iter().map(|r| r.0).collect();
    let mut ys: Vec<f64> = rows.iter().map(|r| r.1).collect();
    for v in [&mut xs, &mut ys] {
        v.sort_by(f64::total_cmp);
        v.dedup();
    }
    let (nx, ny) = (xs.len().max(1), ys.len().max(1));
    let xl = xs.clone();
    let yl = ys.clone();
    let mut chart = ChartBuilder::on(main)
        .caption(title, ("sans-serif", 20))
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(80)
        .build_cartesian_2d(-0.5..(nx as f64 - 0.5), -0.5..(ny as f64 - 0.5))
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(px.as_str())
        .y_desc(py.as_str())
        .x_labels(nx)
        .y_labels(ny)
        .x_label_formatter(&|x| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 {
                xl.get(i as usize)
                    .map_or_else(String::new, |v| format!("{v}"))
            } else {
                String::new()
            }
        })
        .y_label_formatter(&|y| {
            let i = y.round();
            if (y - i).abs() < 1e-6 && i >= 0.0 {
                yl.get(i as usize)
                    .map_or_else(String::new, |v| format!("{v}"))
            } else {
                String::new()
            }
        })
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| e.to_string())?;
    let pos = |v: &[f64], x: f64| v.iter().position(|a| *a == x).unwrap_or(0) as f64;
    for &(x, y, z) in rows {
        let (i, j) = (pos(&xs, x), pos(&ys, y));
        let c = if z.is_finite() {
            ramp(t(z))
        } else {
            RGBColor(200, 200, 200)
        };
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(i - 0.5, j - 0.5), (i + 0.5, j + 0.5)],
                c.filled(),
            )))
            .map_err(|e| e.to_string())?;
        let label = if z.is_finite() {
            format!("{z:.3}")
        } else {
            "fail".into()
        };
        let tc = if t(z) > 0.6 { BLACK } else { WHITE };
        chart
            .draw_series(std::iter::once(Text::new(
                label,
                (i - 0.3, j),
                ("sans-serif", 13).into_font().color(&tc),
            )))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// A random sweep's heat map: a coloured dot per sample.
fn heat_scatter<DB: DrawingBackend>(
    main: &DrawingArea<DB, plotters::coord::Shift>,
    rows: &[(f64, f64, f64)],
    title: String,
    (px, py): (&String, &String),
    t: &dyn Fn(f64) -> f64,
) -> Result<(), String> {
    let (x0, x1) = bounds(rows.iter().map(|r| r.0));
    let (y0, y1) = bounds(rows.iter().map(|r| r.1));
    let mut chart = ChartBuilder::on(main)
        .caption(title, ("sans-serif", 20))
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(px.as_str())
        .y_desc(py.as_str())
        .label_style(("sans-serif", 14))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| e.to_string())?;
    chart
        .draw_series(rows.iter().map(|&(x, y, z)| {
            let c = if z.is_finite() {
                ramp(t(z))
            } else {
                RGBColor(200, 200, 200)
            };
            Circle::new((x, y), 7, c.filled())
        }))
        .map_err(|e| e.to_string())?;
    Ok(())
}

/// The colour bar of the metric's range `zlo … zhi`.
fn colour_bar<DB: DrawingBackend>(
    bar: &DrawingArea<DB, plotters::coord::Shift>,
    zlo: f64,
    zhi: f64,
) -> Result<(), String> {
    let mut cb = ChartBuilder::on(bar)
        .margin_top(50)
        .margin_bottom(58)
        .margin_right(10)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, zlo..zhi.max(zlo + 1e-9))
        .map_err(|e| e.to_string())?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(|e| e.to_string())?;
    let n = 60;
    let span = (zhi - zlo).max(1e-9);
    cb.draw_series((0..n).map(|k| {
        let a = zlo + span * k as f64 / n as f64;
        let b = zlo + span * (k + 1) as f64 / n as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            ramp(k as f64 / (n - 1) as f64).filled(),
        )
    }))
    .map_err(|e| e.to_string())?;
    Ok(())
}
