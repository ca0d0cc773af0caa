//! `Robot`, `VelocityConfig`, `VelocityStep`: the kinematics crate from Python, scalar and
//! batched.

use numpy::{PyArray1, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::array::out;
use crate::errors::InputError;

mod robot;
mod velocity;

use robot::row_mat;
pub use robot::{IK_BRANCHES, Robot, fk_jacobian_row, velocity_row};
pub use velocity::{VelocityConfig, VelocityStep};

/// Rebuilds a ``Robot`` from ``Robot.params()`` (used by pickling).
#[pyfunction]
pub fn _robot_from_params(params: &Bound<'_, PyDict>) -> PyResult<Robot> {
    let py = params.py();
    let cls = py.get_type::<Robot>();
    let b = cls.call((), Some(params))?;
    Ok(*b.cast::<Robot>()?.get())
}

/// RPY angles ``[psi_z, psi_y, psi_x]`` (rad) -> rotation matrix (2.32) ``(3, 3)``.
#[pyfunction]
pub fn rpy_to_rotation(py: Python<'_>, rpy_rad: [f64; 3]) -> PyResult<Py<PyAny>> {
    let m = kinematics::rpy_to_rotation(&rpy_rad);
    let mut o = vec![0.0; 9];
    row_mat(&m, &mut o);
    out(py, PyArray1::from_vec(py, o), false, 1, &[3, 3])
}

/// Rotation matrix ``(3, 3)`` -> RPY ``[psi_z, psi_y, psi_x]`` (rad) by (2.30); at gimbal lock
/// (pitch +-90 deg) ``psi_z = 0``.
#[pyfunction]
pub fn rotation_to_rpy(py: Python<'_>, rotation: &Bound<'_, PyAny>) -> PyResult<[f64; 3]> {
    let a = crate::array::as_f64(rotation, "rotation")?;
    if a.shape() != [3, 3] {
        return Err(InputError::new_err(format!(
            "`rotation` must have shape (3, 3), got {:?}",
            a.shape()
        )));
    }
    let s = a
        .as_slice()
        .map_err(|e| InputError::new_err(format!("internal: {e}")))?;
    if let Some(i) = s.iter().position(|x| !x.is_finite()) {
        return Err(InputError::new_err(format!(
            "`rotation` element {i} must be finite, got {}",
            s[i]
        )));
    }
    let m = kinematics::nalgebra::Matrix3::from_row_slice(s);
    let _ = py;
    Ok(kinematics::rotation_to_rpy(&m))
}
