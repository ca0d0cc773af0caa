//! ARX identification of a joint's position or velocity loop (`sim identify`), as the thesis
//! identified its joint model (§4: "position + velocity regulator + motor, identified").
//!
//! Model (sample period `Ts`, delay `nk ≥ 0` samples):
//!
//! ```text
//! y[t] + a1 y[t−1] + … + a_na y[t−na] = b1 u[t−nk] + … + b_nb u[t−nk−nb+1] + e[t]
//! ```
//!
//! [`estimate`] forms the regressor matrix `Φ` (one row per `t ≥ max(na, nk + nb − 1)`:
//! `[−y[t−1] … −y[t−na], u[t−nk] … u[t−nk−nb+1]]`) and solves `min ‖Φ θ − y‖₂` with faer's
//! column-pivoted QR (`col_piv_qr().solve_lstsq`). Before solving it checks the conditioning
//! of the column-normalised `Φ` from its singular values: a zero column (no excitation) or a
//! condition number above [`MAX_CONDITION`] is a typed [`IdentifyError`], never a NaN model.
//!
//! [`identify`] splits the record into an estimation part and a validation part (the last
//! `validation_fraction`), estimates on the first and reports the **simulated** (not one-step
//! ahead) NRMSE fit `100 (1 − ‖y − ŷ‖ / ‖y − ȳ‖)` % on the second: the model runs on the
//! measured input only, started from the measured outputs just before the validation part.
//!
//! [`ArxModel`] gives the poles (eigenvalues of the companion matrix of `A(z)`, faer), the DC
//! gain `B(1)/A(1)`, and per pole the equivalent continuous mode `s = ln(z)/Ts`: a time
//! constant `τ = −1/s` for a real pole in (0, 1), natural frequency and damping for a complex
//! pair.
//!
//! Data come from a CSV log ([`read_csv`]: `time_s, input, output` columns, uniform sampling;
//! errors name file, line and column) or from the twin ([`excite_twin`]): a step sequence or a
//! chirp into one LM628 of the emulated PC in position or velocity mode, through the power
//! stage, motor, transmission and resolver → encoder counts, sampled every `sample_s`.

use std::path::{Path, PathBuf};

use faer::prelude::*;
use hal_isreg::lm628::driver::{Lm628Driver, Load, Trajectory};
use hal_isreg::lm628::{FilterParams, TrajMode};
use hal_isreg::units::{SamplePeriod, accel_word_from_deg_s2, signed_velocity_from_deg_s};
use serde::Serialize;

use crate::error::SimError;
use twin::drive::{init_channels, move_to, real_position};
use twin::{Twin, TwinConfig};

/// Largest accepted condition number of the column-normalised regressor matrix.
pub const MAX_CONDITION: f64 = 1e8;

/// Motor degrees per encoder count (4096 counts per motor revolution).
const DEG_PER_COUNT: f64 = 360.0 / 4096.0;

/// What can go wrong in an identification.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IdentifyError {
    /// Orders out of range.
    #[error("invalid ARX orders na = {na}, nb = {nb}, nk = {nk}: {reason}")]
    Orders {
        /// Output order.
        na: usize,
        /// Input order.
        nb: usize,
        /// Delay, samples.
        nk: usize,
        /// Why.
        reason: &'static str,
    },
    /// Too few samples for the orders.
    #[error("{what}: {got} samples, need at least {needed} for these orders")]
    TooShort {
        /// Which part of the record.
        what: &'static str,
        /// Samples available.
        got: usize,
        /// Samples needed.
        needed: usize,
    },
    /// Input and output lengths differ.
    #[error("input has {input} samples, output {output}")]
    LengthMismatch {
        /// Input length.
        input: usize,
        /// Output length.
        output: usize,
    },
    /// A non-finite sample.
    #[error("{signal}[{index}] = {value} is not finite")]
    NonFinite {
        /// `input`, `output` or `sample_s`.
        signal: &'static str,
        /// Sample index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A regressor column is zero (e.g. no input excitation).
    #[error("regressor column {column} is all zero: the data do not excite this term")]
    ZeroColumn {
        /// Column name (`-y[t-1]`, `u[t-2]` …).
        column: String,
    },
    /// The regressor matrix is (nearly) rank deficient.
    #[error(
        "least squares is ill-conditioned: condition number {condition:.3e} > {limit:.0e} (input not persistently exciting for these orders?)"
    )]
    IllConditioned {
        /// Condition number of the column-normalised regressor matrix.
        condition: f64,
        /// The limit ([`MAX_CONDITION`]).
        limit: f64,
    },
    /// The sample period is not finite and positive.
    #[error("sample period {sample_s} s must be finite and > 0")]
    SamplePeriod {
        /// The value, s.
        sample_s: f64,
    },
    /// The validation fraction is not in (0, 1).
    #[error("validation fraction {value} must be in (0, 1)")]
    ValidationFraction {
        /// The value.
        value: f64,
    },
    /// A linear-algebra routine failed.
    #[error("linear algebra failed: {0}")]
    Numerics(String),
    /// A CSV log could not be read.
    #[error("cannot read {path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        message: String,
    },
    /// A CSV log is malformed.
    #[error("{path}:{line}: column {column}: {message}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column (0 = the whole line).
        column: usize,
        /// What is wrong (with the value).
        message: String,
    },
}

/// ARX orders: `na` output lags, `nb` input terms, `nk` samples of delay.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ArxOrders {
    /// Number of `a` coefficients (0..=10).
    pub na: usize,
    /// Number of `b` coefficients (1..=10).
    pub nb: usize,
    /// Input delay, samples (0..=50).
    pub nk: usize,
}

impl ArxOrders {
    fn check(self) -> Result<Self, IdentifyError> {
        let bad = |reason| IdentifyError::Orders {
            na: self.na,
            nb: self.nb,
            nk: self.nk,
            reason,
        };
        if self.na > 10 {
            return Err(bad("na must be ≤ 10"));
        }
        if self.nb == 0 || self.nb > 10 {
            return Err(bad("nb must be in 1..=10"));
        }
        if self.nk > 50 {
            return Err(bad("nk must be ≤ 50"));
        }
        Ok(self)
    }

    /// First time index with a full regressor: `max(na, nk + nb − 1)`.
    #[must_use]
    pub const fn start(self) -> usize {
        let b = self.nk + self.nb - 1;
        if self.na > b { self.na } else { b }
    }

    /// Number of parameters `na + nb`.
    #[must_use]
    pub const fn n_params(self) -> usize {
        self.na + self.nb
    }
}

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
    fn check(&self) -> Result<(), IdentifyError> {
        if !(self.sample_s.is_finite() && self.sample_s > 0.0) {
            return Err(IdentifyError::SamplePeriod {
                sample_s: self.sample_s,
            });
        }
        check_signals(&self.u, &self.y)
    }
}

fn check_signals(u: &[f64], y: &[f64]) -> Result<(), IdentifyError> {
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

/// A pole of the discrete model and its equivalent continuous mode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Pole {
    /// Real part of `z`.
    pub re: f64,
    /// Imaginary part of `z`.
    pub im: f64,
    /// `|z|`.
    pub magnitude: f64,
    /// Time constant `τ = −Ts/ln z` of a real pole in (0, 1), s.
    pub time_constant_s: Option<f64>,
    /// Natural frequency `|ln z|/Ts` of a complex pole, rad/s.
    pub natural_frequency_rad_s: Option<f64>,
    /// Damping ratio `−Re(ln z)/|ln z|` of a complex pole.
    pub damping_ratio: Option<f64>,
}

/// An identified ARX model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArxModel {
    /// Orders.
    pub orders: ArxOrders,
    /// `a1 … a_na`.
    pub a: Vec<f64>,
    /// `b1 … b_nb` (applied to `u[t−nk] … u[t−nk−nb+1]`).
    pub b: Vec<f64>,
    /// Sample period, s.
    pub sample_s: f64,
}

impl ArxModel {
    /// Simulated output over the whole input `u`: the first `orders.start()` outputs (and any
    /// output lag reaching before them) are taken from `y_init` (the measured record).
    #[must_use]
    pub fn simulate(&self, u: &[f64], y_init: &[f64]) -> Vec<f64> {
        let start = self.orders.start().min(u.len());
        let mut y: Vec<f64> = y_init.iter().take(start).copied().collect();
        y.resize(start, 0.0);
        for t in start..u.len() {
            y.push(self.next(u, &y, t));
        }
        y
    }

    /// Simulated output from sample `from` on, started from the measured `y[..from]`; the
    /// returned vector has `u.len() − from` samples.
    #[must_use]
    pub fn simulate_from(&self, u: &[f64], y_measured: &[f64], from: usize) -> Vec<f64> {
        let from = from.max(self.orders.start()).min(u.len());
        let mut y: Vec<f64> = y_measured[..from].to_vec();
        for t in from..u.len() {
            y.push(self.next(u, &y, t));
        }
        y.split_off(from)
    }

    fn next(&self, u: &[f64], y: &[f64], t: usize) -> f64 {
        let mut v = 0.0;
        for (i, a) in self.a.iter().enumerate() {
            v -= a * y[t - 1 - i];
        }
        for (j, b) in self.b.iter().enumerate() {
            v += b * u[t - self.orders.nk - j];
        }
        v
    }

    /// DC gain `B(1)/A(1)`; `None` for a pole at `z = 1` (an integrator).
    #[must_use]
    pub fn dc_gain(&self) -> Option<f64> {
        let a1 = 1.0 + self.a.iter().sum::<f64>();
        let b1: f64 = self.b.iter().sum();
        (a1.abs() > 1e-12).then(|| b1 / a1)
    }

    /// Poles: the roots of `z^na + a1 z^(na−1) + … + a_na` (eigenvalues of the companion
    /// matrix, faer), with their equivalent continuous modes.
    ///
    /// # Errors
    /// [`IdentifyError::Numerics`] if the eigenvalue solver fails.
    pub fn poles(&self) -> Result<Vec<Pole>, IdentifyError> {
        let n = self.a.len();
        if n == 0 {
            return Ok(Vec::new());
        }
        let c = Mat::<f64>::from_fn(n, n, |i, j| {
            if i == 0 {
                -self.a[j]
            } else if j + 1 == i {
                1.0
            } else {
                0.0
            }
        });
        let ev = c
            .eigenvalues()
            .map_err(|e| IdentifyError::Numerics(format!("{e:?}")))?;
        let ts = self.sample_s;
        let mut out: Vec<Pole> = ev
            .iter()
            .map(|z| {
                let (re, im) = (z.re, z.im);
                let magnitude = re.hypot(im);
                let real = im.abs() <= 1e-9 * magnitude.max(1e-300);
                let (mut tc, mut wn, mut zeta) = (None, None, None);
                if real {
                    if re > 0.0 && re < 1.0 {
                        tc = Some(-ts / re.ln());
                    }
                } else {
                    // s = ln z / Ts
                    let (sr, si) = (magnitude.ln() / ts, im.atan2(re) / ts);
                    let w = sr.hypot(si);
                    wn = Some(w);
                    zeta = Some(-sr / w);
                }
                Pole {
                    re,
                    im: if real { 0.0 } else { im },
                    magnitude,
                    time_constant_s: tc,
                    natural_frequency_rad_s: wn,
                    damping_ratio: zeta,
                }
            })
            .collect();
        out.sort_by(|p, q| {
            q.magnitude
                .total_cmp(&p.magnitude)
                .then(q.im.total_cmp(&p.im))
        });
        Ok(out)
    }
}

fn column_name(orders: ArxOrders, j: usize) -> String {
    if j < orders.na {
        format!("-y[t-{}]", j + 1)
    } else {
        format!("u[t-{}]", orders.nk + j - orders.na)
    }
}

/// The least-squares result: the model and diagnostics of the solve.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// The model.
    pub model: ArxModel,
    /// Condition number of the column-normalised regressor matrix.
    pub condition: f64,
    /// RMS of the equation residual `y − Φθ` over the estimation rows.
    pub residual_rms: f64,
    /// Number of regression rows.
    pub rows: usize,
}

/// Least-squares ARX estimate from `u`, `y` (see the module docs).
///
/// # Errors
/// Invalid orders, mismatched or non-finite data, too few samples (fewer rows than
/// `2 (na + nb)`), a zero regressor column, or an ill-conditioned problem.
pub fn estimate(
    u: &[f64],
    y: &[f64],
    sample_s: f64,
    orders: ArxOrders,
) -> Result<Estimate, IdentifyError> {
    let orders = orders.check()?;
    if !(sample_s.is_finite() && sample_s > 0.0) {
        return Err(IdentifyError::SamplePeriod { sample_s });
    }
    check_signals(u, y)?;
    let p = orders.n_params();
    let t0 = orders.start();
    let needed = t0 + 2 * p;
    if y.len() < needed {
        return Err(IdentifyError::TooShort {
            what: "estimation data",
            got: y.len(),
            needed,
        });
    }
    let rows = y.len() - t0;
    let phi = Mat::<f64>::from_fn(rows, p, |r, j| {
        let t = r + t0;
        if j < orders.na {
            -y[t - 1 - j]
        } else {
            u[t - orders.nk - (j - orders.na)]
        }
    });
    // conditioning of the column-normalised matrix (scale-free)
    let mut norms = vec![0.0_f64; p];
    for (j, nj) in norms.iter_mut().enumerate() {
        *nj = (0..rows).map(|r| phi[(r, j)].powi(2)).sum::<f64>().sqrt();
        if !(*nj > 0.0 && nj.is_finite()) {
            return Err(IdentifyError::ZeroColumn {
                column: column_name(orders, j),
            });
        }
    }
    let scaled = Mat::<f64>::from_fn(rows, p, |r, j| phi[(r, j)] / norms[j]);
    let sv = scaled
        .singular_values()
        .map_err(|e| IdentifyError::Numerics(format!("{e:?}")))?;
    let (smax, smin) = (sv[0], sv[p - 1]);
    let condition = if smin > 0.0 {
        smax / smin
    } else {
        f64::INFINITY
    };
    if condition.is_nan() || condition > MAX_CONDITION {
        return Err(IdentifyError::IllConditioned {
            condition,
            limit: MAX_CONDITION,
        });
    }
    let rhs = Mat::<f64>::from_fn(rows, 1, |r, _| y[r + t0]);
    let theta = scaled.col_piv_qr().solve_lstsq(&rhs);
    let coef: Vec<f64> = (0..p).map(|j| theta[(j, 0)] / norms[j]).collect();
    if let Some((index, &value)) = coef.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(IdentifyError::NonFinite {
            signal: "coefficient",
            index,
            value,
        });
    }
    let mut ss = 0.0;
    for r in 0..rows {
        let pred: f64 = (0..p).map(|j| phi[(r, j)] * coef[j]).sum();
        ss += (y[r + t0] - pred).powi(2);
    }
    Ok(Estimate {
        model: ArxModel {
            orders,
            a: coef[..orders.na].to_vec(),
            b: coef[orders.na..].to_vec(),
            sample_s,
        },
        condition,
        residual_rms: (ss / rows as f64).sqrt(),
        rows,
    })
}

/// NRMSE fit, %: `100 (1 − ‖y − ŷ‖ / ‖y − ȳ‖)` (100 = perfect, 0 = as good as the mean,
/// negative = worse). `None` for a constant `y` or mismatched/empty inputs.
#[must_use]
pub fn nrmse_fit_percent(y: &[f64], y_model: &[f64]) -> Option<f64> {
    if y.is_empty() || y.len() != y_model.len() {
        return None;
    }
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let den = y.iter().map(|v| (v - mean).powi(2)).sum::<f64>().sqrt();
    let num = y
        .iter()
        .zip(y_model)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt();
    (den > 0.0 && num.is_finite()).then(|| 100.0 * (1.0 - num / den))
}

/// A full identification: estimate on the first part, validate on the rest.
#[derive(Debug, Clone, PartialEq)]
pub struct Identification {
    /// The least-squares estimate.
    pub estimate: Estimate,
    /// First sample of the validation part.
    pub split: usize,
    /// The model simulated over the whole record from its first measured samples.
    pub simulated: Vec<f64>,
    /// Simulated NRMSE fit on the validation part (restarted from the measured outputs just
    /// before it), %.
    pub fit_validation_percent: Option<f64>,
    /// Simulated NRMSE fit on the estimation part, %.
    pub fit_estimation_percent: Option<f64>,
    /// Poles.
    pub poles: Vec<Pole>,
}

/// Identifies an ARX model of `data` with the last `validation_fraction` held out.
///
/// # Errors
/// As [`estimate`], a fraction outside (0, 1), or a validation part shorter than
/// `2 (na + nb)` samples.
pub fn identify(
    data: &IoData,
    orders: ArxOrders,
    validation_fraction: f64,
) -> Result<Identification, IdentifyError> {
    data.check()?;
    let orders = orders.check()?;
    if !(validation_fraction > 0.0 && validation_fraction < 1.0) {
        return Err(IdentifyError::ValidationFraction {
            value: validation_fraction,
        });
    }
    let n = data.y.len();
    let split = ((1.0 - validation_fraction) * n as f64).round() as usize;
    let split = split.min(n);
    let est = estimate(&data.u[..split], &data.y[..split], data.sample_s, orders)?;
    let need_val = 2 * orders.n_params();
    if n - split < need_val || split < orders.start() {
        return Err(IdentifyError::TooShort {
            what: "validation data",
            got: n - split,
            needed: need_val,
        });
    }
    let m = &est.model;
    let simulated = m.simulate(&data.u, &data.y);
    let val = m.simulate_from(&data.u, &data.y, split);
    let fit_validation_percent = nrmse_fit_percent(&data.y[split..], &val);
    let s0 = orders.start();
    let fit_estimation_percent = nrmse_fit_percent(&data.y[s0..split], &simulated[s0..split]);
    let poles = m.poles()?;
    Ok(Identification {
        estimate: est,
        split,
        simulated,
        fit_validation_percent,
        fit_estimation_percent,
        poles,
    })
}

/// JSON form of an identification (`identify.json`).
#[derive(Debug, Clone, Serialize)]
pub struct ModelJson<'a> {
    /// ARX orders.
    pub orders: ArxOrders,
    /// Sample period, s.
    pub sample_s: f64,
    /// `a1 … a_na`.
    pub a: &'a [f64],
    /// `b1 … b_nb`.
    pub b: &'a [f64],
    /// DC gain (output unit per input unit).
    pub dc_gain: Option<f64>,
    /// Poles with continuous equivalents.
    pub poles: &'a [Pole],
    /// Simulated NRMSE fit on the validation data, %.
    pub fit_validation_percent: Option<f64>,
    /// Simulated NRMSE fit on the estimation data, %.
    pub fit_estimation_percent: Option<f64>,
    /// Condition number of the normalised regressor matrix.
    pub condition: f64,
    /// Equation-residual RMS (output unit).
    pub residual_rms: f64,
    /// Samples: total and first validation sample.
    pub samples: usize,
    /// First validation sample.
    pub validation_start: usize,
    /// Input name.
    pub input: &'a str,
    /// Output name.
    pub output: &'a str,
}

impl Identification {
    /// The JSON view.
    #[must_use]
    pub fn json<'a>(&'a self, data: &'a IoData) -> ModelJson<'a> {
        let m = &self.estimate.model;
        ModelJson {
            orders: m.orders,
            sample_s: m.sample_s,
            a: &m.a,
            b: &m.b,
            dc_gain: m.dc_gain(),
            poles: &self.poles,
            fit_validation_percent: self.fit_validation_percent,
            fit_estimation_percent: self.fit_estimation_percent,
            condition: self.estimate.condition,
            residual_rms: self.estimate.residual_rms,
            samples: data.y.len(),
            validation_start: self.split,
            input: &data.input_label,
            output: &data.output_label,
        }
    }

    /// Human-readable summary (printed by `sim identify`).
    #[must_use]
    pub fn summary(&self, data: &IoData) -> String {
        use std::fmt::Write as _;
        let m = &self.estimate.model;
        let o = m.orders;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "ARX(na = {}, nb = {}, nk = {}), Ts = {:.6} s, {} samples ({} estimation, {} validation)",
            o.na,
            o.nb,
            o.nk,
            m.sample_s,
            data.y.len(),
            self.split,
            data.y.len() - self.split
        );
        let _ = writeln!(
            s,
            "  input: {}; output: {}",
            data.input_label, data.output_label
        );
        let a: Vec<String> = m.a.iter().map(|v| format!("{v:.6}")).collect();
        let b: Vec<String> = m.b.iter().map(|v| format!("{v:.6e}")).collect();
        let _ = writeln!(s, "  A(z) = 1 + [{}] z^-1..", a.join(", "));
        let _ = writeln!(s, "  B(z) = [{}] z^-{}..", b.join(", "), o.nk);
        match m.dc_gain() {
            Some(g) => {
                let _ = writeln!(s, "  DC gain {g:.6}");
            }
            None => {
                let _ = writeln!(s, "  DC gain: pole at z = 1 (integrator)");
            }
        }
        for p in &self.poles {
            let _ = write!(
                s,
                "  pole {:.6}{:+.6}i |z| = {:.6}",
                p.re, p.im, p.magnitude
            );
            if let Some(tc) = p.time_constant_s {
                let _ = write!(s, "  τ = {:.5} s", tc);
            }
            if let (Some(w), Some(z)) = (p.natural_frequency_rad_s, p.damping_ratio) {
                let _ = write!(s, "  ωn = {w:.3} rad/s, ζ = {z:.4}");
            }
            s.push('\n');
        }
        let pct = |v: Option<f64>| v.map_or_else(|| "n/a".to_owned(), |v| format!("{v:.2} %"));
        let _ = writeln!(
            s,
            "  fit (simulated NRMSE): validation {}, estimation {}; condition {:.3e}, residual RMS {:.4e}",
            pct(self.fit_validation_percent),
            pct(self.fit_estimation_percent),
            self.estimate.condition,
            self.estimate.residual_rms
        );
        s
    }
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

/// LM628 mode of a twin excitation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum LoopMode {
    /// Position mode: input = commanded position (motor deg), output = measured position.
    Position,
    /// Velocity mode: input = commanded velocity (motor deg/s), output = measured velocity
    /// (difference of the LM628's real position over one sample).
    Velocity,
}

/// Excitation signal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Signal {
    /// Steps between 0 and `amplitude` every `period_s / 2` (first step at `period_s / 4`).
    Steps {
        /// Step height (motor deg or deg/s).
        amplitude: f64,
        /// Period of the step pattern, s.
        period_s: f64,
    },
    /// Linear chirp `amplitude · sin(2π (f0 t + (f1 − f0) t² / (2 T)))`.
    Chirp {
        /// Amplitude (motor deg or deg/s).
        amplitude: f64,
        /// Start frequency, Hz.
        f0_hz: f64,
        /// End frequency, Hz.
        f1_hz: f64,
    },
}

impl Signal {
    /// Value at `t_s` of a record of `duration_s`.
    #[must_use]
    pub fn value(&self, t_s: f64, duration_s: f64) -> f64 {
        match *self {
            Self::Steps {
                amplitude,
                period_s,
            } => {
                let ph = ((t_s - period_s / 4.0) / period_s).rem_euclid(1.0);
                if t_s >= period_s / 4.0 && ph < 0.5 {
                    amplitude
                } else {
                    0.0
                }
            }
            Self::Chirp {
                amplitude,
                f0_hz,
                f1_hz,
            } => {
                let ph = f0_hz * t_s + (f1_hz - f0_hz) * t_s * t_s / (2.0 * duration_s);
                amplitude * (core::f64::consts::TAU * ph).sin()
            }
        }
    }
}

/// A twin identification experiment on one LM628 channel (the other axes held at rest).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Excitation {
    /// Motor channel 0..=4 (2 = joint 3, the §5.1 axis).
    pub channel: usize,
    /// Position or velocity mode.
    pub mode: LoopMode,
    /// The input signal.
    pub signal: Signal,
    /// Record length, s.
    pub duration_s: f64,
    /// Sample (and command update) period, s.
    pub sample_s: f64,
    /// LM628 filter of the loop.
    pub filter: FilterParams,
    /// Noise seed of the twin.
    pub seed: u64,
}

impl Excitation {
    /// Defaults: joint 3 (channel 2) in position mode, steps of 90 motor degrees every 0.25 s,
    /// 2 s at 6.25 ms (4 LM628 samples), the `P_ONLY` filter (kp = 8).
    #[must_use]
    pub const fn default_position() -> Self {
        Self {
            channel: 2,
            mode: LoopMode::Position,
            signal: Signal::Steps {
                amplitude: 90.0,
                period_s: 0.5,
            },
            duration_s: 2.0,
            sample_s: 0.00625,
            filter: twin::drive::P_ONLY,
            seed: 1,
        }
    }
}

fn cfg_err(m: String) -> SimError {
    SimError::Config {
        component: "identify",
        message: m,
    }
}

/// Runs `ex` on the twin and returns the sampled record (input sampled and held at each
/// sample, output read from the LM628 at the same instants: `y[n]` is read before `u[n]` is
/// commanded, so the loop has at least one sample of delay).
///
/// # Errors
/// Invalid parameters ([`SimError::Config`]), driver or plant errors.
pub fn excite_twin(ex: &Excitation) -> Result<IoData, SimError> {
    if ex.channel > 4 {
        return Err(cfg_err(format!("channel {} must be 0..=4", ex.channel)));
    }
    if !(ex.sample_s.is_finite() && ex.sample_s >= 1e-4 && ex.sample_s <= 1.0) {
        return Err(cfg_err(format!(
            "sample_s {} s must be in [1e-4, 1] s",
            ex.sample_s
        )));
    }
    if !(ex.duration_s.is_finite() && ex.duration_s > ex.sample_s && ex.duration_s <= 600.0) {
        return Err(cfg_err(format!(
            "duration_s {} s must be in (sample_s, 600] s",
            ex.duration_s
        )));
    }
    let amp = match ex.signal {
        Signal::Steps {
            amplitude,
            period_s,
        } => {
            if !(period_s.is_finite() && period_s > 2.0 * ex.sample_s) {
                return Err(cfg_err(format!(
                    "step period {period_s} s must exceed two samples"
                )));
            }
            amplitude
        }
        Signal::Chirp {
            amplitude,
            f0_hz,
            f1_hz,
        } => {
            let nyq = 0.5 / ex.sample_s;
            if !(f0_hz.is_finite() && f1_hz.is_finite() && f0_hz >= 0.0 && f1_hz > 0.0)
                || f0_hz.max(f1_hz) >= nyq
            {
                return Err(cfg_err(format!(
                    "chirp {f0_hz}..{f1_hz} Hz must be ≥ 0 and below the Nyquist frequency {nyq} Hz"
                )));
            }
            amplitude
        }
    };
    let limit = match ex.mode {
        LoopMode::Position => 3600.0,
        LoopMode::Velocity => 7200.0,
    };
    if !(amp.is_finite() && amp.abs() > 0.0 && amp.abs() <= limit) {
        return Err(cfg_err(format!(
            "amplitude {amp} must be non-zero and |·| ≤ {limit} (motor deg or deg/s)"
        )));
    }
    let mut cfg = TwinConfig::new()?;
    cfg.motor0_deg = [0.0, 0.0, -300.0, 0.0, 0.0];
    cfg.seed = ex.seed;
    let mut twin = Twin::new(&cfg)?;
    init_channels(twin.bus_mut(), 5, ex.filter)?;
    let ch = ex.channel;
    let ts = SamplePeriod::DEFAULT;
    let drv_err = |e: &dyn std::fmt::Display| cfg_err(format!("channel {ch}: {e}"));
    let driver = Lm628Driver::new(
        twin.bus_mut()
            .channel_ports(ch)
            .ok_or_else(|| cfg_err(format!("no channel {ch}")))?,
    );
    const ACCEL_DEG_S2: f64 = 2.0e6;
    if ex.mode == LoopMode::Velocity {
        let a = accel_word_from_deg_s2(ACCEL_DEG_S2, ts).map_err(|e| drv_err(&e))?;
        let t = Trajectory {
            mode: TrajMode::Velocity { forward: true },
            stop: None,
            accel: Some(Load::absolute(a)),
            velocity: Some(Load::absolute(0)),
            position: None,
        };
        driver.ltrj(twin.bus_mut(), &t).map_err(|e| drv_err(&e))?;
        driver.stt(twin.bus_mut()).map_err(|e| drv_err(&e))?;
    }
    let n = (ex.duration_s / ex.sample_s).round() as usize;
    let period_ns = (ex.sample_s * 1e9).round() as u64;
    let t0 = twin.bus().now_ns();
    let (mut u, mut y) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let mut prev_counts = real_position(twin.bus_mut(), ch)?;
    let mut last_cmd = f64::NAN;
    for k in 0..n {
        let t_ns = t0 + k as u64 * period_ns;
        twin.advance_to_ns(t_ns)?;
        twin.bus_mut().advance_to_ns(t_ns);
        let counts = real_position(twin.bus_mut(), ch)?;
        let out = match ex.mode {
            LoopMode::Position => f64::from(counts) * DEG_PER_COUNT,
            LoopMode::Velocity => f64::from(counts - prev_counts) * DEG_PER_COUNT / ex.sample_s,
        };
        prev_counts = counts;
        let cmd = ex.signal.value(k as f64 * ex.sample_s, ex.duration_s);
        if cmd.to_bits() != last_cmd.to_bits() {
            match ex.mode {
                LoopMode::Position => {
                    let target = (cmd / DEG_PER_COUNT).round() as i32;
                    move_to(twin.bus_mut(), ch, target, 36_000.0, ACCEL_DEG_S2)?;
                }
                LoopMode::Velocity => {
                    let (w, fwd) = signed_velocity_from_deg_s(cmd, ts).map_err(|e| drv_err(&e))?;
                    driver
                        .ltrj(twin.bus_mut(), &Trajectory::velocity(w, fwd))
                        .map_err(|e| drv_err(&e))?;
                    driver.stt(twin.bus_mut()).map_err(|e| drv_err(&e))?;
                }
            }
            last_cmd = cmd;
        }
        // the input actually commanded (position: rounded to counts)
        let u_applied = match ex.mode {
            LoopMode::Position => (cmd / DEG_PER_COUNT).round() * DEG_PER_COUNT,
            LoopMode::Velocity => cmd,
        };
        u.push(u_applied);
        y.push(out);
    }
    let (il, ol) = match ex.mode {
        LoopMode::Position => (
            format!("commanded position ch{ch} (motor deg)"),
            format!("measured position ch{ch} (motor deg)"),
        ),
        LoopMode::Velocity => (
            format!("commanded velocity ch{ch} (motor deg/s)"),
            format!("measured velocity ch{ch} (motor deg/s)"),
        ),
    };
    Ok(IoData {
        sample_s: ex.sample_s,
        u,
        y,
        input_label: il,
        output_label: ol,
    })
}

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
    crate::outputs::plot::register_font();
    let draw = || -> Result<(), String> {
        let root = BitMapBackend::new(path, (crate::outputs::plot::W, 760)).into_drawing_area();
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
        let c0 = crate::outputs::plot::color(0);
        let c1 = crate::outputs::plot::color(1);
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
        let c2 = crate::outputs::plot::color(2);
        c.draw_series(LineSeries::new(
            data.u.iter().enumerate().map(|(k, &v)| (t(k), v)),
            c2.stroke_width(1),
        ))
        .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())
    };
    draw().map_err(out_err)
}

/// Writes `identify.json` and `identify.png` (and `data.csv`, the record) into `dir`.
///
/// # Errors
/// [`SimError::Output`].
pub fn write_outputs(
    data: &IoData,
    id: &Identification,
    dir: &Path,
) -> Result<Vec<PathBuf>, SimError> {
    std::fs::create_dir_all(dir).map_err(|e| SimError::Output {
        path: dir.to_owned(),
        message: e.to_string(),
    })?;
    let json = dir.join("identify.json");
    let text = serde_json::to_string_pretty(&id.json(data)).map_err(|e| SimError::Output {
        path: json.clone(),
        message: e.to_string(),
    })?;
    std::fs::write(&json, text).map_err(|e| SimError::Output {
        path: json.clone(),
        message: e.to_string(),
    })?;
    let csv = dir.join("data.csv");
    write_csv(data, &csv)?;
    let png = dir.join("identify.png");
    plot_comparison(data, id, &png)?;
    Ok(vec![json, csv, png])
}
