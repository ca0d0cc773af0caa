//! `VelocityConfig` (options of the velocity resolution (2.69)) and `VelocityStep` (one
//! resolved step).

use kinematics::VelocityConfig as KVelocityConfig;
use pyo3::prelude::*;

use crate::errors::desc_err;

/// Options of the velocity resolution (weighted (2.69), singularity handling).
///
/// ``VelocityConfig(rotation_length_mm=500.0, manipulability_threshold=1e-3,
/// max_damping_mm=50.0)``: the task-space weight ``W = diag(1, 1, 1, L, L, L)`` with
/// ``L = rotation_length_mm`` (an angular error of 1 rad/s weighs as much as ``L`` mm/s;
/// ``L = 1`` is the thesis's unweighted (2.69)), the manipulability ``mu0`` below which damped
/// least squares is used, and the largest damping ``lambda_max`` in mm.
/// Invalid values raise ``DescriptionError``.
#[pyclass(module = "irb6", frozen, from_py_object)]
#[derive(Clone, Copy)]
pub struct VelocityConfig {
    pub(crate) inner: KVelocityConfig,
}

#[pymethods]
impl VelocityConfig {
    #[new]
    #[pyo3(signature = (rotation_length_mm=500.0, manipulability_threshold=1e-3, max_damping_mm=50.0))]
    fn new(
        rotation_length_mm: f64,
        manipulability_threshold: f64,
        max_damping_mm: f64,
    ) -> PyResult<Self> {
        KVelocityConfig::new(rotation_length_mm, manipulability_threshold, max_damping_mm)
            .map(|inner| Self { inner })
            .map_err(desc_err)
    }

    /// The thesis's (2.69) as printed: mm and rad mixed without weighting (``L = 1 mm``).
    #[staticmethod]
    fn thesis_unweighted() -> Self {
        Self {
            inner: KVelocityConfig::THESIS_UNWEIGHTED,
        }
    }

    /// Weighting length ``L``, mm (per rad).
    #[getter]
    fn rotation_length_mm(&self) -> f64 {
        self.inner.rotation_length_mm()
    }
    /// ``mu0``: below this normalised manipulability the step is damped.
    #[getter]
    fn manipulability_threshold(&self) -> f64 {
        self.inner.manipulability_threshold()
    }
    /// ``lambda_max``, mm.
    #[getter]
    fn max_damping_mm(&self) -> f64 {
        self.inner.max_damping_mm()
    }

    /// Pickle support.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let cls = py.get_type::<Self>();
        let c = &self.inner;
        (
            cls,
            (
                c.rotation_length_mm(),
                c.manipulability_threshold(),
                c.max_damping_mm(),
            ),
        )
            .into_pyobject(py)
            .map(Bound::into_any)
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

    fn __repr__(&self) -> String {
        format!(
            "VelocityConfig(rotation_length_mm={}, manipulability_threshold={}, max_damping_mm={})",
            self.inner.rotation_length_mm(),
            self.inner.manipulability_threshold(),
            self.inner.max_damping_mm()
        )
    }
}

/// Result of a (batched) velocity step. Arrays have a leading ``N`` axis when the call was
/// batched; scalars are Python floats otherwise.
///
/// - ``dq_rad_s``: joint rates, rad/s, shape ``(5,)`` / ``(N, 5)``;
/// - ``motor_rates_deg_s``: motor rates (2.72)-(2.76), motor deg/s, same shape (``None`` from
///   ``resolve_joint_velocity``);
/// - ``det_jtj``: ``det(J_w^T J_w)`` from the LU pivots, mm^10;
/// - ``manipulability``: normalised ``mu`` in [0, 1];
/// - ``damped``: whether damped least squares was used (near a singularity);
/// - ``damping_mm``: the damping ``lambda`` used, mm (0 for the plain LU solve).
#[pyclass(module = "irb6", frozen, get_all)]
pub struct VelocityStep {
    pub(super) dq_rad_s: Py<PyAny>,
    pub(super) motor_rates_deg_s: Py<PyAny>,
    pub(super) det_jtj: Py<PyAny>,
    pub(super) manipulability: Py<PyAny>,
    pub(super) damped: Py<PyAny>,
    pub(super) damping_mm: Py<PyAny>,
}

#[pymethods]
impl VelocityStep {
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!(
            "VelocityStep(dq_rad_s={}, motor_rates_deg_s={}, det_jtj={}, manipulability={}, damped={}, damping_mm={})",
            self.dq_rad_s.bind(py).repr()?,
            self.motor_rates_deg_s.bind(py).repr()?,
            self.det_jtj.bind(py).repr()?,
            self.manipulability.bind(py).repr()?,
            self.damped.bind(py).repr()?,
            self.damping_mm.bind(py).repr()?,
        ))
    }
}
