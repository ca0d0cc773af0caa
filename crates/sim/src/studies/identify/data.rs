//! The input/output record: its checks and its CSV form (read back by `sim identify --csv`).

use std::path::Path;

use super::error::IdentifyError;
use crate::error::SimError;

/// A sampled input/output record.
#[derive(Debug, Clone, PartialEq)]
pub struct IoData {
    /// Sample period, s.
    pub sample_s: f64,
    /// Input samples.
    pub u: Vec<f64>,
    /// Output samples.
    pub y: Vec<f64>,
    /// Input name with unit (for plots and JSON).
    pub input_label: String,
    /// Output name with unit.
    pub output_label: String,
}

impl IoData {
    pub(super) fn check(&self) -> Result<(), IdentifyError> {
        if !(self.sample_s.is_finite() && self.sample_s > 0.0) {
            return Err(IdentifyError::SamplePeriod {
                sample_s: self.sample_s,
            });
        }
        check_signals(&self.u, &self.y)
    }
}

/// Equal lengths, finite samples.
pub(super) fn check_signals(u: &[f64], y: &[f64]) -> Result<(), IdentifyError> {
    if u.len() != y.len() {
        return Err(IdentifyError::LengthMismatch {
            input: u.len(),
            output: y.len(),
        });
    }
    for (signal, s) in [("input", u), ("output", y)] {
        if let Some((index, &value)) = s.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(IdentifyError::NonFinite {
                signal,
                index,
                value,
            });
        }
    }
    Ok(())
}

/// Reads a CSV log with columns `time_s, input, output` (more columns are ignored; an optional
/// header line whose first field is not a number; `#` comment lines). The time column must be
/// uniformly spaced (every step within 1e-3 relative of the first): it gives the sample period.
///
/// # Errors
/// [`IdentifyError::Io`] if unreadable; [`IdentifyError::Csv`] naming the line and column of a
/// missing or non-numeric field, a non-increasing or non-uniform time, or too few rows.
pub fn read_csv(path: &Path) -> Result<IoData, IdentifyError> {
    let text = std::fs::read_to_string(path).map_err(|e| IdentifyError::Io {
        path: path.to_owned(),
        message: e.to_string(),
    })?;
    let err = |line: usize, column: usize, message: String| IdentifyError::Csv {
        path: path.to_owned(),
        line,
        column,
        message,
    };
    let (mut t, mut u, mut y) = (Vec::new(), Vec::new(), Vec::new());
    let mut labels = ("input".to_owned(), "output".to_owned());
    let mut t_lines = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let l = raw.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let f: Vec<&str> = l.split(',').map(str::trim).collect();
        if t.is_empty() && f[0].parse::<f64>().is_err() {
            // header
            if f.len() >= 3 {
                labels = (f[1].to_owned(), f[2].to_owned());
            }
            continue;
        }
        if f.len() < 3 {
            return Err(err(
                line,
                f.len() + 1,
                format!(
                    "expected 3 columns (time_s, input, output), found {}",
                    f.len()
                ),
            ));
        }
        let mut v = [0.0; 3];
        for (c, slot) in v.iter_mut().enumerate() {
            *slot = f[c]
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| err(line, c + 1, format!("`{}` is not a finite number", f[c])))?;
        }
        t.push(v[0]);
        u.push(v[1]);
        y.push(v[2]);
        t_lines.push(line);
    }
    if t.len() < 3 {
        return Err(err(
            t_lines.last().copied().unwrap_or(0),
            0,
            format!("{} data rows, need at least 3", t.len()),
        ));
    }
    let dt = t[1] - t[0];
    if dt.is_nan() || dt <= 0.0 {
        return Err(err(t_lines[1], 1, "time does not increase".to_owned()));
    }
    for k in 1..t.len() {
        let d = t[k] - t[k - 1];
        if (d - dt).abs() > 1e-3 * dt {
            return Err(err(
                t_lines[k],
                1,
                format!(
                    "time {} s: step {d} s differs from the first sample period {dt} s (uniform sampling required)",
                    t[k]
                ),
            ));
        }
    }
    Ok(IoData {
        sample_s: (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64,
        u,
        y,
        input_label: labels.0,
        output_label: labels.1,
    })
}

/// Writes `data` as CSV (`time_s,<input>,<output>`), readable by [`read_csv`]. A comma in a
/// label is written as `;` (the header must keep three fields).
///
/// # Errors
/// [`SimError::Output`] if the file cannot be written.
pub fn write_csv(data: &IoData, path: &Path) -> Result<(), SimError> {
    use std::fmt::Write as _;
    let label = |l: &str| l.replace(',', ";");
    let mut s = format!(
        "time_s,{},{}\n",
        label(&data.input_label),
        label(&data.output_label)
    );
    for (k, (u, y)) in data.u.iter().zip(&data.y).enumerate() {
        let _ = writeln!(s, "{},{u},{y}", k as f64 * data.sample_s);
    }
    std::fs::write(path, s).map_err(|e| SimError::Output {
        path: path.to_owned(),
        message: e.to_string(),
    })
}
