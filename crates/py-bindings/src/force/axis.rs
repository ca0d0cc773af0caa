//! `AxisController`: one adaptive impedance axis, stepped per cycle or over whole traces.

use mrac::ImpedanceParams;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::args::f64_vec;
use super::config::AxisConfig;
use super::state::{AxisState, STATE_FIELDS, state_floats};
use crate::errors::{InputError, config_err, fault_err};

/// Traces of a run: `(N,)` (or `(N, 3)`) arrays per field.
pub(super) struct Traces {
    pub(super) floats: [Vec<f64>; 16],
    pub(super) in_contact: Vec<bool>,
    pub(super) rejected: Vec<bool>,
    pub(super) faults: Vec<u8>,
}

impl Traces {
    pub(super) fn with_capacity(n: usize) -> Self {
        Self {
            floats: core::array::from_fn(|_| Vec::with_capacity(n)),
            in_contact: Vec::with_capacity(n),
            rejected: Vec::with_capacity(n),
            faults: Vec::with_capacity(n),
        }
    }
    pub(super) fn push(&mut self, s: &mrac::AxisState) {
        for (v, x) in self.floats.iter_mut().zip(state_floats(s)) {
            v.push(x);
        }
        self.in_contact.push(s.in_contact);
        self.rejected.push(s.rejected);
        self.faults.push(s.faults.0);
    }
    pub(super) fn into_dict<'py>(
        self,
        py: Python<'py>,
        shape: &[usize],
    ) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, v) in STATE_FIELDS.iter().zip(self.floats) {
            d.set_item(name, PyArray1::from_vec(py, v).reshape(shape.to_vec())?)?;
        }
        d.set_item(
            "in_contact",
            PyArray1::from_vec(py, self.in_contact).reshape(shape.to_vec())?,
        )?;
        d.set_item(
            "rejected",
            PyArray1::from_vec(py, self.rejected).reshape(shape.to_vec())?,
        )?;
        d.set_item(
            "faults",
            PyArray1::from_vec(py, self.faults).reshape(shape.to_vec())?,
        )?;
        Ok(d)
    }
}

/// One axis of the adaptive impedance force controller (Kamnik 1995, Fig. 3.4), at rest in
/// free motion at ``x0_mm``: ``AxisController(config: AxisConfig, x0_mm: float)``.
///
/// Each cycle: measured force (N) in, control position ``XC`` (mm) out, with a full
/// ``AxisState`` snapshot. A NaN/inf force or ``dt_s <= 0`` does not raise: as in the
/// controller, the step is rejected (``rejected = True``), nothing is integrated, the
/// previous ``XC`` is held and the fault is latched in ``faults`` until ``clear_faults()``.
#[pyclass(module = "irb6")]
pub struct AxisController {
    inner: mrac::AxisController,
    config: AxisConfig,
}

#[pymethods]
impl AxisController {
    #[new]
    fn new(config: AxisConfig, x0_mm: f64) -> PyResult<Self> {
        if !x0_mm.is_finite() {
            return Err(InputError::new_err(format!(
                "`x0_mm` must be finite, got {x0_mm}"
            )));
        }
        mrac::AxisController::new(config.inner, x0_mm)
            .map(|inner| Self { inner, config })
            .map_err(config_err)
    }

    /// One step with the stored desired position: force ``force_n`` (N), time step ``dt_s``.
    fn step(&mut self, force_n: f64, dt_s: f64) -> AxisState {
        self.inner.step(force_n, dt_s).into()
    }

    /// One step with a new desired free-motion position ``x_desired_mm`` (mm).
    fn step_tracking(&mut self, force_n: f64, x_desired_mm: f64, dt_s: f64) -> AxisState {
        self.inner.step_tracking(force_n, x_desired_mm, dt_s).into()
    }

    /// One step with the contact state decided outside (instead of the axis's detector).
    fn step_with_contact(&mut self, force_n: f64, dt_s: f64, in_contact: bool) -> AxisState {
        self.inner
            .step_with_contact(force_n, dt_s, in_contact)
            .into()
    }

    /// Runs ``N`` steps on a recorded force trace ``force_n`` ``(N,)`` (N) with time step
    /// ``dt_s`` (s) and optionally a desired trajectory ``x_desired_mm`` ``(N,)`` (open loop:
    /// the force does not react to ``XC``), with the GIL released. Returns a dict of ``(N,)``
    /// arrays: the ``STATE_FIELDS`` floats, ``in_contact``/``rejected`` (bool), ``faults``
    /// (uint8). Equal to calling ``step``/``step_tracking`` ``N`` times.
    #[pyo3(signature = (force_n, dt_s, x_desired_mm=None))]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        force_n: &Bound<'py, PyAny>,
        dt_s: f64,
        x_desired_mm: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let f = f64_vec(force_n, "force_n", None)?;
        let x = match x_desired_mm {
            Some(x) => Some(f64_vec(x, "x_desired_mm", Some(f.len()))?),
            None => None,
        };
        let n = f.len();
        let mut c = self.inner;
        let tr = py.detach(|| {
            let mut tr = Traces::with_capacity(n);
            for k in 0..n {
                let s = match &x {
                    Some(x) => c.step_tracking(f[k], x[k], dt_s),
                    None => c.step(f[k], dt_s),
                };
                tr.push(&s);
            }
            (tr, c)
        });
        self.inner = tr.1;
        tr.0.into_dict(py, &[n])
    }

    /// Change the reference force ``fR`` online (N). ``ForceControlFault`` if not finite.
    fn set_reference_force_n(&mut self, reference_force_n: f64) -> PyResult<()> {
        self.inner
            .set_reference_force_n(reference_force_n)
            .map_err(fault_err)
    }

    /// Set the desired free-motion position (mm) used by ``step``. ``ForceControlFault`` if
    /// not finite.
    fn set_desired_position_mm(&mut self, x_desired_mm: f64) -> PyResult<()> {
        self.inner
            .set_desired_position_mm(x_desired_mm)
            .map_err(fault_err)
    }

    /// Change the impedance M (N s^2/mm), B (N s/mm), K (N/mm) online (bumpless).
    fn set_impedance(
        &mut self,
        mass_n_s2_per_mm: f64,
        damping_n_s_per_mm: f64,
        stiffness_n_per_mm: f64,
    ) -> PyResult<()> {
        let p = ImpedanceParams::new(mass_n_s2_per_mm, damping_n_s_per_mm, stiffness_n_per_mm)
            .map_err(config_err)?;
        self.inner.set_impedance(p);
        Ok(())
    }

    /// Back to free motion at ``x0_mm`` (mm): zero integrals, filters reset, faults kept.
    fn reset(&mut self, x0_mm: f64) -> PyResult<()> {
        if !x0_mm.is_finite() {
            return Err(InputError::new_err(format!(
                "`x0_mm` must be finite, got {x0_mm}"
            )));
        }
        self.inner.reset(x0_mm);
        Ok(())
    }

    /// Clear the latched faults.
    fn clear_faults(&mut self) {
        self.inner.clear_faults();
    }

    /// The last snapshot.
    #[getter]
    fn state(&self) -> AxisState {
        self.inner.state().into()
    }
    /// Whether in contact.
    #[getter]
    fn in_contact(&self) -> bool {
        self.inner.in_contact()
    }
    /// Latched fault bits.
    #[getter]
    fn faults(&self) -> u8 {
        self.inner.faults().0
    }
    /// The configuration given at construction.
    #[getter]
    fn config(&self) -> AxisConfig {
        self.config
    }
}
