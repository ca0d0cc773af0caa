//! The ARX model and its least-squares estimate (faer's column-pivoted QR), the poles and
//! their continuous equivalents, the simulated NRMSE fit.

use faer::prelude::*;
use serde::Serialize;

use super::data::check_signals;
use super::error::IdentifyError;

/// Largest accepted condition number of the column-normalised regressor matrix.
pub const MAX_CONDITION: f64 = 1e8;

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
    pub(super) fn check(self) -> Result<Self, IdentifyError> {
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
