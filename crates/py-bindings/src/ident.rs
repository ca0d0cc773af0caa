//! System identification from Python: `irb6.identify_arx` (ARX least squares of
//! `sim::studies::identify`, faer) and `irb6.excite_joint` (a step or chirp experiment on one LM628
//! channel of the twin, as `sim identify` runs it). No estimation math lives here.

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use sim::studies::identify::{
    self, ArxOrders, Excitation, IdentifyError, IoData, LoopMode, Signal,
};

use crate::errors::{IdentificationError, InputError};
use crate::force::f64_vec;
use crate::simpy::sim_err;

fn ident_err(e: &IdentifyError) -> PyErr {
    match e {
        IdentifyError::LengthMismatch { .. }
        | IdentifyError::NonFinite {
            signal: "input" | "output",
            ..
        } => InputError::new_err(e.to_string()),
        _ => IdentificationError::new_err(e.to_string()),
    }
}

fn opt(v: Option<f64>) -> Option<f64> {
    v.filter(|x| x.is_finite())
}

/// Identifies an ARX model ``A(q) y = q^-nk B(q) u`` of the sampled record ``(u, y)`` by least
/// squares (faer, column-normalised, condition number checked), estimating on the first
/// ``1 - validation_fraction`` of the record and validating on the rest -- what
/// ``sim identify --csv`` does.
///
/// ``u``, ``y``: ``(N,)`` float64 (same length, finite); ``sample_s``: sample period, s;
/// ``na`` (0..=10) output lags, ``nb`` (1..=10) input terms, ``nk`` (0..=50) samples of delay.
///
/// Returns a dict: ``a`` ``(na,)`` (``a1 … a_na``), ``b`` ``(nb,)`` (applied to
/// ``u[t-nk] … u[t-nk-nb+1]``), ``na``, ``nb``, ``nk``, ``sample_s``, ``condition``,
/// ``residual_rms`` (output units), ``rows``, ``split`` (first validation sample),
/// ``simulated`` ``(N,)`` (the model run over the whole record from its first measured samples),
/// ``fit_estimation_percent`` and ``fit_validation_percent`` (NRMSE fit, 100 = perfect; ``None``
/// for a constant output), ``dc_gain`` (``None`` for an integrator) and ``poles``: a list of
/// dicts ``re, im, magnitude, time_constant_s, natural_frequency_rad_s, damping_ratio``.
///
/// Raises ``InputError`` (shapes, lengths, NaN/inf) or ``IdentificationError`` (orders, too
/// short a record, a zero regressor column, an ill-conditioned problem, a bad fraction).
#[pyfunction]
#[pyo3(signature = (u, y, sample_s, na=2, nb=2, nk=1, validation_fraction=0.35))]
#[allow(clippy::too_many_arguments)]
pub fn identify_arx<'py>(
    py: Python<'py>,
    u: &Bound<'py, PyAny>,
    y: &Bound<'py, PyAny>,
    sample_s: f64,
    na: usize,
    nb: usize,
    nk: usize,
    validation_fraction: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let data = IoData {
        sample_s,
        u: f64_vec(u, "u", None)?,
        y: f64_vec(y, "y", None)?,
        input_label: "input".into(),
        output_label: "output".into(),
    };
    let orders = ArxOrders { na, nb, nk };
    let id = py
        .detach(|| identify::identify(&data, orders, validation_fraction))
        .map_err(|e| ident_err(&e))?;
    result_dict(py, &id)
}

fn result_dict<'py>(
    py: Python<'py>,
    id: &identify::Identification,
) -> PyResult<Bound<'py, PyDict>> {
    let m = &id.estimate.model;
    let d = PyDict::new(py);
    d.set_item("a", PyArray1::from_slice(py, &m.a))?;
    d.set_item("b", PyArray1::from_slice(py, &m.b))?;
    d.set_item("na", m.orders.na)?;
    d.set_item("nb", m.orders.nb)?;
    d.set_item("nk", m.orders.nk)?;
    d.set_item("sample_s", m.sample_s)?;
    d.set_item("condition", id.estimate.condition)?;
    d.set_item("residual_rms", id.estimate.residual_rms)?;
    d.set_item("rows", id.estimate.rows)?;
    d.set_item("split", id.split)?;
    d.set_item("simulated", PyArray1::from_slice(py, &id.simulated))?;
    d.set_item("fit_estimation_percent", opt(id.fit_estimation_percent))?;
    d.set_item("fit_validation_percent", opt(id.fit_validation_percent))?;
    d.set_item("dc_gain", opt(m.dc_gain()))?;
    let poles = PyList::empty(py);
    for p in &id.poles {
        let pd = PyDict::new(py);
        pd.set_item("re", p.re)?;
        pd.set_item("im", p.im)?;
        pd.set_item("magnitude", p.magnitude)?;
        pd.set_item("time_constant_s", p.time_constant_s)?;
        pd.set_item("natural_frequency_rad_s", p.natural_frequency_rad_s)?;
        pd.set_item("damping_ratio", p.damping_ratio)?;
        poles.append(pd)?;
    }
    d.set_item("poles", poles)?;
    Ok(d)
}

/// Runs an identification experiment on the twin (GIL released): one LM628 channel (the
/// others held at rest) in ``mode`` ``"position"`` (input: commanded motor position, deg;
/// output: the LM628's measured position, deg) or ``"velocity"`` (deg/s), excited by
/// ``signal`` ``"step"`` (steps of ``amplitude`` every ``period_s / 2``) or ``"chirp"``
/// (``f0_hz`` → ``f1_hz``), sampled every ``sample_s`` for ``duration_s``, with the LM628
/// filter gains ``kp``, ``kd`` -- what ``sim identify`` runs. ``amplitude`` defaults to
/// 90 motor deg (position) or 1800 motor deg/s (velocity).
///
/// Returns a dict ``t_s``, ``u``, ``y`` ``(N,)`` float64, ``sample_s``, ``input_label``,
/// ``output_label``; pass ``u``, ``y`` to :func:`identify_arx`. Bad settings raise
/// ``SimError`` naming the parameter, its value and unit.
#[pyfunction]
#[pyo3(signature = (channel=2, mode="position", signal="step", amplitude=None, period_s=0.5,
                    f0_hz=0.2, f1_hz=10.0, duration_s=2.0, sample_s=0.00625, kp=8, kd=0, seed=1))]
#[allow(clippy::too_many_arguments)]
pub fn excite_joint<'py>(
    py: Python<'py>,
    channel: usize,
    mode: &str,
    signal: &str,
    amplitude: Option<f64>,
    period_s: f64,
    f0_hz: f64,
    f1_hz: f64,
    duration_s: f64,
    sample_s: f64,
    kp: u16,
    kd: u16,
    seed: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let bad = |m: String| {
        sim_err(&sim::SimError::Config {
            component: "identify",
            message: m,
        })
    };
    let mode = match mode {
        "position" => LoopMode::Position,
        "velocity" => LoopMode::Velocity,
        m => return Err(bad(format!("mode `{m}`: expected position or velocity"))),
    };
    let amplitude = amplitude.unwrap_or(match mode {
        LoopMode::Position => 90.0,
        LoopMode::Velocity => 1800.0,
    });
    let signal = match signal {
        "step" => Signal::Steps {
            amplitude,
            period_s,
        },
        "chirp" => Signal::Chirp {
            amplitude,
            f0_hz,
            f1_hz,
        },
        s => return Err(bad(format!("signal `{s}`: expected step or chirp"))),
    };
    let mut filter = twin::drive::P_ONLY;
    filter.kp = kp;
    filter.kd = kd;
    let ex = Excitation {
        channel,
        mode,
        signal,
        duration_s,
        sample_s,
        filter,
        seed,
    };
    let data = py
        .detach(|| identify::excite_twin(&ex))
        .map_err(|e| sim_err(&e))?;
    let d = PyDict::new(py);
    let t: Vec<f64> = (0..data.u.len())
        .map(|k| k as f64 * data.sample_s)
        .collect();
    d.set_item("t_s", PyArray1::from_vec(py, t))?;
    d.set_item("u", PyArray1::from_slice(py, &data.u))?;
    d.set_item("y", PyArray1::from_slice(py, &data.y))?;
    d.set_item("sample_s", data.sample_s)?;
    d.set_item("input_label", &data.input_label)?;
    d.set_item("output_label", &data.output_label)?;
    Ok(d)
}

/// Registers the identification functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(identify_arx, m)?)?;
    m.add_function(wrap_pyfunction!(excite_joint, m)?)?;
    Ok(())
}
