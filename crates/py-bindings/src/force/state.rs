//! The snapshot of one axis (`AxisState`), its float columns and fault bits.

use numpy::PyArray1;
use pyo3::prelude::*;

/// Names of the float fields of an axis snapshot, in the column order of
/// ``AxisState.as_array()`` and of the traces of ``run``.
pub const STATE_FIELDS: [&str; 16] = [
    "xc_mm",
    "xc_velocity_mm_s",
    "x_ref_mm",
    "x_desired_mm",
    "f0_mm",
    "force_raw_n",
    "force_n",
    "reference_force_n",
    "e_n",
    "e_dot_n_s",
    "em_n",
    "em_dot_n_s",
    "q_n",
    "f_mm",
    "kp_mm_per_n",
    "kd_mm_s_per_n",
];

/// The fault bits of ``AxisState.faults`` (latched until ``clear_faults``).
pub const FAULT_BITS: [(&str, u8); 5] = [
    ("non_finite_force", 1),
    ("non_finite_dt", 2),
    ("non_positive_dt", 4),
    ("non_finite_state", 8),
    ("non_finite_setpoint", 16),
];

pub(super) fn state_floats(s: &mrac::AxisState) -> [f64; 16] {
    [
        s.xc_mm,
        s.xc_velocity_mm_s,
        s.x_ref_mm,
        s.x_desired_mm,
        s.f0_mm,
        s.force_raw_n,
        s.force_n,
        s.reference_force_n,
        s.e_n,
        s.e_dot_n_s,
        s.em_n,
        s.em_dot_n_s,
        s.q_n,
        s.f_mm,
        s.kp_mm_per_n,
        s.kd_mm_s_per_n,
    ]
}

/// Snapshot of one axis after a step (units in the names). ``as_array()`` gives the 16 float
/// fields in the order of ``STATE_FIELDS``.
///
/// ``xc_mm`` is the control trajectory for the position loop (always finite); ``x_ref_mm``
/// the adaptive reference (3.8); ``f0_mm`` the latched contact position; ``force_raw_n`` /
/// ``force_n`` the measured / filtered force; ``e_n = fR - F`` (3.3) and ``e_dot_n_s``;
/// ``em_n``, ``em_dot_n_s`` the reference model (3.10); ``q_n`` the adaptation signal;
/// ``f_mm``, ``kp_mm_per_n``, ``kd_mm_s_per_n`` the adaptive parameters (3.38);
/// ``in_contact``; ``rejected`` (this step was refused, output held); ``faults`` the latched
/// fault bits (see ``FAULT_BITS``).
#[pyclass(module = "irb6", frozen, get_all)]
#[derive(Clone, Copy)]
pub struct AxisState {
    pub(super) xc_mm: f64,
    pub(super) xc_velocity_mm_s: f64,
    pub(super) x_ref_mm: f64,
    pub(super) x_desired_mm: f64,
    pub(super) f0_mm: f64,
    pub(super) force_raw_n: f64,
    pub(super) force_n: f64,
    pub(super) reference_force_n: f64,
    pub(super) e_n: f64,
    pub(super) e_dot_n_s: f64,
    pub(super) em_n: f64,
    pub(super) em_dot_n_s: f64,
    pub(super) q_n: f64,
    pub(super) f_mm: f64,
    pub(super) kp_mm_per_n: f64,
    pub(super) kd_mm_s_per_n: f64,
    pub(super) in_contact: bool,
    pub(super) rejected: bool,
    pub(super) faults: u8,
}

impl From<mrac::AxisState> for AxisState {
    fn from(s: mrac::AxisState) -> Self {
        Self {
            xc_mm: s.xc_mm,
            xc_velocity_mm_s: s.xc_velocity_mm_s,
            x_ref_mm: s.x_ref_mm,
            x_desired_mm: s.x_desired_mm,
            f0_mm: s.f0_mm,
            force_raw_n: s.force_raw_n,
            force_n: s.force_n,
            reference_force_n: s.reference_force_n,
            e_n: s.e_n,
            e_dot_n_s: s.e_dot_n_s,
            em_n: s.em_n,
            em_dot_n_s: s.em_dot_n_s,
            q_n: s.q_n,
            f_mm: s.f_mm,
            kp_mm_per_n: s.kp_mm_per_n,
            kd_mm_s_per_n: s.kd_mm_s_per_n,
            in_contact: s.in_contact,
            rejected: s.rejected,
            faults: s.faults.0,
        }
    }
}

impl AxisState {
    pub(super) fn floats(&self) -> [f64; 16] {
        [
            self.xc_mm,
            self.xc_velocity_mm_s,
            self.x_ref_mm,
            self.x_desired_mm,
            self.f0_mm,
            self.force_raw_n,
            self.force_n,
            self.reference_force_n,
            self.e_n,
            self.e_dot_n_s,
            self.em_n,
            self.em_dot_n_s,
            self.q_n,
            self.f_mm,
            self.kp_mm_per_n,
            self.kd_mm_s_per_n,
        ]
    }
}

#[pymethods]
impl AxisState {
    /// The 16 float fields as a float64 array ``(16,)``, order ``STATE_FIELDS``.
    fn as_array<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.floats())
    }
    /// Names of the latched faults.
    #[getter]
    fn fault_names(&self) -> Vec<&'static str> {
        fault_names(self.faults)
    }
    fn __repr__(&self) -> String {
        format!(
            "AxisState(xc_mm={}, force_n={}, e_n={}, f_mm={}, kp_mm_per_n={}, kd_mm_s_per_n={}, in_contact={}, rejected={}, faults={})",
            self.xc_mm,
            self.force_n,
            self.e_n,
            self.f_mm,
            self.kp_mm_per_n,
            self.kd_mm_s_per_n,
            self.in_contact,
            self.rejected,
            self.faults
        )
    }
}

/// Names of the fault bits set in ``flags``.
#[pyfunction]
pub fn fault_names(flags: u8) -> Vec<&'static str> {
    FAULT_BITS
        .iter()
        .filter(|(_, b)| flags & b != 0)
        .map(|(n, _)| *n)
        .collect()
}
