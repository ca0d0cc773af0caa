//! `identify.png`: measured vs simulated model output, the validation part shaded; the input.

use std::path::Path;

use super::data::IoData;
use super::identification::Identification;
use crate::error::SimError;
use crate::outputs::plot::{W, color, register_font};

/// Draws the comparison plot: measured vs simulated model output (validation part shaded),
/// and the input, into `path` (PNG).
///
/// # Errors
/// [`SimError::Output`] if drawing or writing fails.
pub fn plot_comparison(data: &IoData, id: &Identification, path: &Path) -> Result<(), SimError> {
    use plotters::prelude::*;
    let out_err = |m: String| SimError::Output {
        path: path.to_owned(),
        message: m,
    };
    register_font();
    let draw = || -> Result<(), String> {
        let root = BitMapBackend::new(path, (W, 760)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (top, bottom) = root.split_vertically(480);
        let t_end = data.y.len() as f64 * data.sample_s;
        let t = |k: usize| k as f64 * data.sample_s;
        let range = |vs: &[&[f64]]| {
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for v in vs {
                for &x in *v {
                    if x.is_finite() {
                        lo = lo.min(x);
                        hi = hi.max(x);
                    }
                }
            }
            if !(lo.is_finite() && hi > lo) {
                (lo.min(0.0) - 1.0, hi.max(0.0) + 1.0)
            } else {
                let p = (hi - lo) * 0.06;
                (lo - p, hi + p)
            }
        };
        let (lo, hi) = range(&[&data.y, &id.simulated]);
        let m = &id.estimate.model;
        let fit = id
            .fit_validation_percent
            .map_or_else(|| "n/a".to_owned(), |f| format!("{f:.1} %"));
        let caption = format!(
            "ARX({}, {}, {}): measured vs simulated model output (validation fit {fit})",
            m.orders.na, m.orders.nb, m.orders.nk
        );
        let mut c = ChartBuilder::on(&top)
            .caption(caption, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(38)
            .y_label_area_size(80)
            .build_cartesian_2d(0.0..t_end, lo..hi)
            .map_err(|e| e.to_string())?;
        c.configure_mesh()
            .x_desc("t, s")
            .y_desc(data.output_label.as_str())
            .draw()
            .map_err(|e| e.to_string())?;
        let ts = t(id.split);
        c.draw_series(std::iter::once(Rectangle::new(
            [(ts, lo), (t_end, hi)],
            RGBColor(235, 235, 235).filled(),
        )))
        .map_err(|e| e.to_string())?
        .label("validation part")
        .legend(|(x, y)| {
            Rectangle::new(
                [(x, y - 5), (x + 18, y + 5)],
                RGBColor(235, 235, 235).filled(),
            )
        });
        let c0 = color(0);
        let c1 = color(1);
        c.draw_series(LineSeries::new(
            data.y.iter().enumerate().map(|(k, &v)| (t(k), v)),
            c0.stroke_width(2),
        ))
        .map_err(|e| e.to_string())?
        .label("measured")
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], c0.stroke_width(2)));
        c.draw_series(LineSeries::new(
            id.simulated.iter().enumerate().map(|(k, &v)| (t(k), v)),
            c1.stroke_width(1),
        ))
        .map_err(|e| e.to_string())?
        .label("model (simulated)")
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], c1.stroke_width(2)));
        c.configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
        let (lo, hi) = range(&[&data.u]);
        let mut c = ChartBuilder::on(&bottom)
            .caption("input", ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(38)
            .y_label_area_size(80)
            .build_cartesian_2d(0.0..t_end, lo..hi)
            .map_err(|e| e.to_string())?;
        c.configure_mesh()
            .x_desc("t, s")
            .y_desc(data.input_label.as_str())
            .draw()
            .map_err(|e| e.to_string())?;
        let c2 = color(2);
        c.draw_series(LineSeries::new(
            data.u.iter().enumerate().map(|(k, &v)| (t(k), v)),
            c2.stroke_width(1),
        ))
        .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())
    };
    draw().map_err(out_err)
}
