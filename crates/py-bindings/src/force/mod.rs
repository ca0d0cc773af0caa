//! The adaptive impedance force controllers of the `mrac` crate from Python.
//!
//! | file | what |
//! |---|---|
//! | `config.rs` | `AxisConfig` (named options, bounds, filters) |
//! | `state.rs` | `AxisState`, `STATE_FIELDS`, `FAULT_BITS`, `fault_names` |
//! | `axis.rs` | `AxisController` |
//! | `cartesian.rs` | `CartesianState`, `CartesianForceController` |
//! | `args.rs` | array argument checks |
//! | here | `butterworth`, `iir_filter`, registration |

mod args;
mod axis;
mod cartesian;
mod config;
mod state;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::errors::{ForceControlConfigError, config_err};

pub(crate) use self::args::f64_vec;
pub use self::axis::AxisController;
pub use self::cartesian::{CartesianForceController, CartesianState};
use self::config::_axis_config_from_dict;
pub use self::config::AxisConfig;
use self::config::filter_of;
pub use self::state::{AxisState, FAULT_BITS, STATE_FIELDS, fault_names};

/// `(b, a)` filter coefficients.
pub type Coefficients<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// Digital Butterworth low-pass design (bilinear transform with pre-warping, as
/// ``scipy.signal.butter(order, cutoff_hz, fs=fs_hz)``): returns ``(b, a)`` float64 arrays
/// of ``order + 1`` coefficients, ``a[0] = 1``. ``order`` 1..8, ``0 < cutoff_hz < fs_hz/2``
/// (Hz), else ``ForceControlConfigError``.
#[pyfunction]
pub fn butterworth<'py>(
    py: Python<'py>,
    order: i64,
    cutoff_hz: f64,
    fs_hz: f64,
) -> PyResult<Coefficients<'py>> {
    let order = usize::try_from(order).map_err(|_| {
        ForceControlConfigError::new_err(format!(
            "filter order must be in 1..={}, got {order}",
            mrac::MAX_ORDER
        ))
    })?;
    let f = mrac::Butterworth::lowpass(order, cutoff_hz, fs_hz).map_err(config_err)?;
    Ok((
        PyArray1::from_slice(py, f.b()),
        PyArray1::from_slice(py, f.a()),
    ))
}

/// Filters ``x`` ``(N,)`` through the IIR filter ``(b, a)`` of the controller (direct form
/// II transposed, zero initial state), as ``scipy.signal.lfilter(b, a, x)``. Coefficients
/// are normalised by ``a[0]``; at most 9 each. Bad coefficients raise
/// ``ForceControlConfigError``.
#[pyfunction]
pub fn iir_filter<'py>(
    py: Python<'py>,
    b: &Bound<'py, PyAny>,
    a: &Bound<'py, PyAny>,
    x: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let pair = PyTuple::new(py, [b, a])?;
    let mut f = filter_of(pair.as_any())?;
    let x = f64_vec(x, "x", None)?;
    let y = py.detach(|| x.iter().map(|&v| f.step(v)).collect::<Vec<f64>>());
    Ok(PyArray1::from_vec(py, y))
}

/// Registers the force-control classes and functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<AxisConfig>()?;
    m.add_class::<AxisState>()?;
    m.add_class::<AxisController>()?;
    m.add_class::<CartesianState>()?;
    m.add_class::<CartesianForceController>()?;
    m.add("STATE_FIELDS", STATE_FIELDS)?;
    m.add("FAULT_BITS", FAULT_BITS.to_vec())?;
    m.add_function(wrap_pyfunction!(butterworth, m)?)?;
    m.add_function(wrap_pyfunction!(iir_filter, m)?)?;
    m.add_function(wrap_pyfunction!(fault_names, m)?)?;
    m.add_function(wrap_pyfunction!(_axis_config_from_dict, m)?)?;
    Ok(())
}
