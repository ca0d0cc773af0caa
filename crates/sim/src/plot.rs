//! PNG plots in the spirit of the thesis figures (plotters, bitmap backend, DejaVu Sans shipped
//! in `assets/`).

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::prelude::*;

use crate::error::SimError;
use crate::run::RunResult;
use crate::scenario::Plot;
use crate::trace::Row;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

fn register_font() {
    REGISTER.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

const W: u32 = 1100;

fn color(i: usize) -> RGBColor {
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

fn draw(run: &RunResult, plot: Plot, path: &Path) -> Result<(), String> {
    register_font();
    let title = &run.scenario.title;
    match plot {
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
