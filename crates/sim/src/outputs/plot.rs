//! PNG plots in the spirit of the thesis figures (plotters, bitmap backend, DejaVu Sans shipped
//! in `assets/`).

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::prelude::*;

use crate::error::SimError;
use crate::experiments::RunResult;
use crate::experiments::trace::{Row, Row3};
use crate::scenario::Plot;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

pub(crate) fn register_font() {
    REGISTER.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

pub(crate) const W: u32 = 1100;

pub(crate) fn color(i: usize) -> RGBColor {
    const C: [RGBColor; 5] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
        RGBColor(255, 127, 14),
    ];
    C[i % C.len()]
}

type Getter = fn(&Row) -> f64;

struct Series {
    label: String,
    get: Getter,
    color: RGBColor,
    width: u32,
}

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

fn panel<DB: DrawingBackend>(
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

fn light(c: RGBColor) -> RGBColor {
    RGBColor(
        ((u16::from(c.0) + 2 * 255) / 3) as u8,
        ((u16::from(c.1) + 2 * 255) / 3) as u8,
        ((u16::from(c.2) + 2 * 255) / 3) as u8,
    )
}

fn per_variant(run: &RunResult, parts: &[(&str, Getter, bool)]) -> Vec<(usize, Series)> {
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

type Getter3 = fn(&Row3, usize) -> f64;

/// Role of a three-axis series: 0 reference (light), 1 measured (full colour), 2 secondary
/// (full colour of the next palette entry, thin).
type Role = u8;

/// One panel of a three-axis plot: axis `k` of every variant, `(name, getter, primary)`.
fn panel3<DB: DrawingBackend>(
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

fn path_xy(run: &RunResult, path: &Path) -> Result<(), String> {
    let root = BitMapBackend::new(path, (900, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let contact = |r: &&Row3| r.in_contact;
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for v in &run.variants {
        for r in v.axes.iter().filter(contact) {
            for p in [r.x_mm, r.x_desired_mm] {
                for k in 0..2 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
        }
    }
    if !(lo[0].is_finite() && lo[1].is_finite()) {
        (lo, hi) = ([-1.0; 2], [1.0; 2]);
    }
    // equal scaling: the same span on both axes around the centre
    let span = ((hi[0] - lo[0]).max(hi[1] - lo[1]) * 1.1).max(1.0);
    let c = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("{} — xy path in contact", run.scenario.title),
            ("sans-serif", 18),
        )
        .margin(14)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(
            (c[0] - span / 2.0)..(c[0] + span / 2.0),
            (c[1] - span / 2.0)..(c[1] + span / 2.0),
        )
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("x [mm]")
        .y_desc("y [mm]")
        .label_style(("sans-serif", 14))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| e.to_string())?;
    for (i, v) in run.variants.iter().enumerate() {
        let sfx = if run.variants.len() > 1 {
            format!(" — {}", v.variant.label)
        } else {
            String::new()
        };
        for (name, primary) in [("commanded", false), ("tool", true)] {
            let col = if primary { color(i) } else { light(color(i)) };
            let w = if primary { 2 } else { 4 };
            chart
                .draw_series(LineSeries::new(
                    v.axes.iter().filter(contact).map(|r| {
                        let p = if primary { r.x_mm } else { r.x_desired_mm };
                        (p[0], p[1])
                    }),
                    col.stroke_width(w),
                ))
                .map_err(|e| e.to_string())?
                .label(format!("{name}{sfx}"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(w))
                });
        }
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

fn draw(run: &RunResult, plot: Plot, path: &Path) -> Result<(), String> {
    register_font();
    let title = &run.scenario.title;
    match plot {
        Plot::Force3 => {
            let root = BitMapBackend::new(path, (W, 1000)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| e.to_string())?;
            let areas = root.split_evenly((3, 1));
            let parts: [(&str, Getter3, Role); 2] =
                [("F", |r, k| r.force_n[k], 1), ("Fr", |r, k| r.fr_n[k], 0)];
            for (k, a) in areas.iter().enumerate() {
                let n = ["x", "y", "z"][k];
                panel3(
                    a,
                    run,
                    &format!("{title} — F{n} and Fr{n} (force on the table, base axes)"),
                    &format!("F{n} [N]"),
                    k,
                    &parts,
                )?;
            }
            root.present().map_err(|e| e.to_string())?;
        }
        Plot::Position3 => {
            let root = BitMapBackend::new(path, (W, 1000)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| e.to_string())?;
            let areas = root.split_evenly((3, 1));
            // z: the approach ramp is the commanded point only until contact (then f(0) holds)
            let parts: [(&str, Getter3, Role); 3] = [
                (
                    "commanded",
                    |r, k| {
                        if k == 2 && r.in_contact {
                            f64::NAN
                        } else {
                            r.x_desired_mm[k]
                        }
                    },
                    0,
                ),
                ("XC", |r, k| r.xc_mm[k], 2),
                ("tool", |r, k| r.x_mm[k], 1),
            ];
            for (k, a) in areas.iter().enumerate() {
                let n = ["x", "y", "z"][k];
                panel3(
                    a,
                    run,
                    &format!("{title} — {n}: commanded, XC and tool"),
                    &format!("{n} [mm]"),
                    k,
                    &parts,
                )?;
            }
            root.present().map_err(|e| e.to_string())?;
        }
        Plot::PathXy => path_xy(run, path)?,
        Plot::Force => {
            let root = BitMapBackend::new(path, (W, 600)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| e.to_string())?;
            let s = per_variant(
                run,
                &[
                    ("F", |r| r.force_n, true),
                    ("Fr − em", |r| r.fr_minus_em_n, false),
                ],
            );
            panel(
                &root,
                run,
                &format!("{title} — contact force F and prescribed Fr − em"),
                "force [N]",
                &s,
                SeriesLabelPosition::UpperRight,
            )?;
            root.present().map_err(|e| e.to_string())?;
        }
        Plot::Position => {
            let root = BitMapBackend::new(path, (W, 600)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| e.to_string())?;
            let s = per_variant(
                run,
                &[("Xm", |r| r.xm_mm, true), ("Xr", |r| r.xr_mm, false)],
            );
            panel(
                &root,
                run,
                &format!("{title} — reference Xr and position Xm"),
                "position [mm]",
                &s,
                SeriesLabelPosition::LowerRight,
            )?;
            root.present().map_err(|e| e.to_string())?;
        }
        Plot::Adaptive => {
            let root = BitMapBackend::new(path, (W, 900)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| e.to_string())?;
            let areas = root.split_evenly((3, 1));
            let parts: [(&str, &str, Getter); 3] = [
                ("f(t)", "f [mm]", |r| r.f_mm),
                ("kp(t)", "kp [mm/N]", |r| r.kp_mm_per_n),
                ("kd(t)", "kd [mm·s/N]", |r| r.kd_mm_s_per_n),
            ];
            for (a, (name, unit, g)) in areas.iter().zip(parts) {
                let s: Vec<(usize, Series)> = run
                    .variants
                    .iter()
                    .enumerate()
                    .map(|(i, v)| {
                        (
                            i,
                            Series {
                                label: format!(
                                    "{name} {}",
                                    if run.variants.len() > 1 {
                                        v.variant.label.as_str()
                                    } else {
                                        ""
                                    }
                                ),
                                get: g,
                                color: color(i),
                                width: 2,
                            },
                        )
                    })
                    .collect();
                panel(
                    a,
                    run,
                    &format!("{title} — adaptive {name}"),
                    unit,
                    &s,
                    SeriesLabelPosition::UpperLeft,
                )?;
            }
            root.present().map_err(|e| e.to_string())?;
        }
        Plot::Error => {
            let root = BitMapBackend::new(path, (W, 800)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| e.to_string())?;
            let areas = root.split_evenly((2, 1));
            let s = per_variant(run, &[("e", |r| r.e_n, true), ("em", |r| r.em_n, false)]);
            panel(
                &areas[0],
                run,
                &format!("{title} — force error e and its model em"),
                "[N]",
                &s,
                SeriesLabelPosition::UpperRight,
            )?;
            let s = per_variant(
                run,
                &[
                    ("ė", |r| r.e_dot_n_s, true),
                    ("ėm", |r| r.em_dot_n_s, false),
                ],
            );
            panel(
                &areas[1],
                run,
                "derivatives ė and ėm",
                "[N/s]",
                &s,
                SeriesLabelPosition::UpperRight,
            )?;
            root.present().map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}

/// Draws the scenario's plots into `dir`; returns the files.
///
/// # Errors
/// [`SimError::Output`] if drawing or encoding fails.
pub fn draw_all(run: &RunResult, dir: &Path) -> Result<Vec<PathBuf>, SimError> {
    let mut files = Vec::new();
    for &p in &run.scenario.plots {
        let name = match p {
            Plot::Force => "force.png",
            Plot::Position => "position.png",
            Plot::Adaptive => "adaptive.png",
            Plot::Error => "error.png",
            Plot::Force3 => "force_xyz.png",
            Plot::Position3 => "position_xyz.png",
            Plot::PathXy => "path_xy.png",
        };
        let path = dir.join(name);
        draw(run, p, &path).map_err(|message| SimError::Output {
            path: path.clone(),
            message,
        })?;
        files.push(path);
    }
    Ok(files)
}
