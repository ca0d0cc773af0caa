//! A full identification (estimate on the first part of the record, simulated fit on the
//! rest), its JSON and its printed summary.

use serde::Serialize;

use super::arx::{ArxOrders, Estimate, Pole, estimate, nrmse_fit_percent};
use super::data::IoData;
use super::error::IdentifyError;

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
