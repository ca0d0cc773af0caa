//! The plots of a run, one function per [`Plot`] kind (the scenario's `plots` list).

use std::path::Path;

use plotters::prelude::*;

use super::panel::{Getter, Getter3, Role, Series, light, panel, panel3, per_variant};
use super::style::{W, color, register_font};
use crate::experiments::RunResult;
use crate::experiments::trace::Row3;
use crate::scenario::Plot;

/// Draws `plot` of `run` into `path` (PNG).
pub(super) fn draw(run: &RunResult, plot: Plot, path: &Path) -> Result<(), String> {
    register_font();
    match plot {
        Plot::Force3 => force_xyz(run, path),
        Plot::Position3 => position_xyz(run, path),
        Plot::PathXy => path_xy(run, path),
        Plot::Force => force(run, path),
        Plot::Position => position(run, path),
        Plot::Adaptive => adaptive(run, path),
        Plot::Error => error(run, path),
    }
}

/// The y label of the 1-DOF force plots (`force.png`): the thesis's 1-DOF sign, pressing is
/// positive (the §5.2 runs' z axis is drawn in that form too: `trace::Row`).
pub const FORCE_1DOF_LABEL: &str = "force, 1-DOF axis: pressing > 0 [N]";
/// The y label of `position.png`: the 1-DOF X axis points down from the home height.
pub const POSITION_1DOF_LABEL: &str = "position X, down from home > 0 [mm]";
/// What the z force panels of `force_xyz.png` add to their label: base axes, pressing < 0.
pub const Z_PRESSING_NEGATIVE: &str = ", base axes: pressing < 0";

/// `force_xyz.png`: Fx, Fy, Fz with their references (three-axis runs).
fn force_xyz(run: &RunResult, path: &Path) -> Result<(), String> {
    let title = &run.scenario.title;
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
            &format!("F{n}{} [N]", if k == 2 { Z_PRESSING_NEGATIVE } else { "" }),
            k,
            &parts,
        )?;
    }
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

/// `position_xyz.png`: x, y, z with the commanded point and `XC` (three-axis runs).
fn position_xyz(run: &RunResult, path: &Path) -> Result<(), String> {
    let title = &run.scenario.title;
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
        ("tool (plant)", |r, k| r.plant_x_mm[k], 1),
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
    Ok(())
}

/// `force.png`: the contact force F with the prescribed `Fr − em`.
fn force(run: &RunResult, path: &Path) -> Result<(), String> {
    let title = &run.scenario.title;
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
        FORCE_1DOF_LABEL,
        &s,
        SeriesLabelPosition::UpperRight,
    )?;
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

/// `position.png`: the reference `Xr` and the position `Xm`.
fn position(run: &RunResult, path: &Path) -> Result<(), String> {
    let title = &run.scenario.title;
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
        POSITION_1DOF_LABEL,
        &s,
        SeriesLabelPosition::LowerRight,
    )?;
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

/// `adaptive.png`: `f`, `kp`, `kd`.
fn adaptive(run: &RunResult, path: &Path) -> Result<(), String> {
    let title = &run.scenario.title;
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
    Ok(())
}

/// `error.png`: `e`, `em` and their derivatives.
fn error(run: &RunResult, path: &Path) -> Result<(), String> {
    let title = &run.scenario.title;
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
    Ok(())
}

/// `path_xy.png`: the xy path against the commanded one (equal axis scaling).
fn path_xy(run: &RunResult, path: &Path) -> Result<(), String> {
    let root = BitMapBackend::new(path, (900, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let contact = |r: &&Row3| r.in_contact;
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for v in &run.variants {
        for r in v.axes.iter().filter(contact) {
            for p in [r.plant_x_mm, r.x_desired_mm] {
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
                        let p = if primary {
                            r.plant_x_mm
                        } else {
                            r.x_desired_mm
                        };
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
