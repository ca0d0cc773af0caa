//! Array arguments: shape checks with the argument's name in the error.

use numpy::PyArrayMethods;
use pyo3::prelude::*;

use crate::array::as_f64;
use crate::errors::InputError;
use numpy::PyUntypedArrayMethods;

/// `obj` as a `(N,)` (or `(len,)`) float64 vector; anything else is an `InputError`.
pub(crate) fn f64_vec(
    obj: &Bound<'_, PyAny>,
    name: &str,
    len: Option<usize>,
) -> PyResult<Vec<f64>> {
    let a = as_f64(obj, name)?;
    if a.ndim() != 1 || len.is_some_and(|l| a.len() != l) {
        return Err(InputError::new_err(format!(
            "`{name}` must have shape ({},), got {:?}",
            len.map_or("N".to_string(), |l| l.to_string()),
            a.shape()
        )));
    }
    a.to_vec().map_err(|e| InputError::new_err(e.to_string()))
}

pub(super) fn rows3(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let a = as_f64(obj, name)?;
    let shape = a.shape().to_vec();
    if shape.len() != 2 || shape[1] != 3 {
        return Err(InputError::new_err(format!(
            "`{name}` must have shape (N, 3), got {shape:?}"
        )));
    }
    a.to_vec().map_err(|e| InputError::new_err(e.to_string()))
}

pub(super) fn vec3(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; 3]> {
    let v = f64_vec(obj, name, Some(3))?;
    Ok([v[0], v[1], v[2]])
}
