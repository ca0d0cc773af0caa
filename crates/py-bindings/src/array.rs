//! Input checking and conversion (array-likes → contiguous `float64`), output construction,
//! and the GIL-free batch driver shared by every batched call.

use numpy::{
    PyArray1, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyReadwriteArrayDyn,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyFloat;

use crate::errors::InputError;
use crate::par::{self, Input, Output, RowError};

/// An input array: a contiguous `float64` view, and its batch size.
pub struct Rows<'py> {
    arr: PyReadonlyArrayDyn<'py, f64>,
    /// Rows (1 for a single vector).
    pub n: usize,
    /// Whether the input was `(N, width)` (else `(width,)`).
    pub batched: bool,
    width: usize,
}

impl Rows<'_> {
    fn slice(&self) -> PyResult<&[f64]> {
        self.arr
            .as_slice()
            .map_err(|e| InputError::new_err(format!("internal: {e}")))
    }
}

/// Any real-valued array-like (list, tuple, numpy array of an integer or float dtype) as a
/// contiguous `float64` array. Complex, bool, object or string data → [`InputError`].
pub fn as_f64<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        if a.is_c_contiguous() {
            return a
                .try_readonly()
                .map_err(|e| InputError::new_err(format!("`{name}`: {e}")));
        }
    }
    let py = obj.py();
    let np = py.import("numpy")?;
    let a = np
        .call_method1("asarray", (obj,))
        .map_err(|e| InputError::new_err(format!("`{name}` is not a numeric array: {e}")))?;
    let dtype = a.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "i" | "u" | "f") {
        return Err(InputError::new_err(format!(
            "`{name}` must hold real numbers (float64), got dtype {}",
            dtype.str()?
        )));
    }
    let c = np.call_method1("ascontiguousarray", (a, "float64"))?;
    let c = c
        .cast::<PyArrayDyn<f64>>()
        .map_err(|e| InputError::new_err(format!("`{name}`: {e}")))?;
    c.try_readonly()
        .map_err(|e| InputError::new_err(format!("`{name}`: {e}")))
}

/// `obj` as rows of `width`: shape `(width,)` or `(N, width)`.
pub fn rows<'py>(obj: &Bound<'py, PyAny>, name: &str, width: usize) -> PyResult<Rows<'py>> {
    let arr = as_f64(obj, name)?;
    let shape = arr.shape().to_vec();
    let (n, batched) = match shape.as_slice() {
        [w] if *w == width => (1, false),
        [n, w] if *w == width => (*n, true),
        _ => {
            return Err(InputError::new_err(format!(
                "`{name}` must have shape ({width},) or (N, {width}), got {shape:?}"
            )));
        }
    };
    Ok(Rows {
        arr,
        n,
        batched,
        width,
    })
}

/// The common batch size of several inputs: every batched input must have the same `N`;
/// single vectors are broadcast. Returns `(n, batched)`.
pub fn common_n(inputs: &[(&Rows<'_>, &str)]) -> PyResult<(usize, bool)> {
    let mut n: Option<(usize, &str)> = None;
    for (r, name) in inputs {
        if r.batched {
            match n {
                None => n = Some((r.n, name)),
                Some((m, first)) if m != r.n => {
                    return Err(InputError::new_err(format!(
                        "batch sizes differ: `{first}` has {m} rows, `{name}` has {}",
                        r.n
                    )));
                }
                Some(_) => {}
            }
        }
    }
    Ok(n.map_or((1, false), |(m, _)| (m, true)))
}

/// Runs a row kernel over `n` rows with the GIL released; the outputs are fresh flat numpy
/// arrays of `n * width` values (allocated by numpy, whose allocator asks for transparent huge
/// pages on large arrays: first-touch page faults are then far cheaper than for a `Vec`).
///
/// # Errors
/// `map_err` of the first failing row.
pub fn run<'py, const NI: usize, const NO: usize, E, F>(
    py: Python<'py>,
    n: usize,
    ins: [&Rows<'_>; NI],
    out_widths: [usize; NO],
    f: F,
    map_err: impl FnOnce(RowError<E>) -> PyErr,
) -> PyResult<[Bound<'py, PyArray1<f64>>; NO]>
where
    E: Send,
    F: Fn([&[f64]; NI], [&mut [f64]; NO]) -> Result<(), E> + Sync + Send,
{
    let arrs: [Bound<'py, PyArray1<f64>>; NO] =
        out_widths.map(|w| PyArray1::<f64>::zeros(py, n * w, false));
    {
        let mut rws = Vec::with_capacity(NO);
        for a in &arrs {
            rws.push(
                a.try_readwrite()
                    .map_err(|e| InputError::new_err(format!("internal: {e}")))?,
            );
        }
        let mut slices: Vec<Output<'_>> = Vec::with_capacity(NO);
        for (rw, &w) in rws.iter_mut().zip(out_widths.iter()) {
            let s = rw
                .as_slice_mut()
                .map_err(|e| InputError::new_err(format!("internal: {e}")))?;
            slices.push((s, w));
        }
        let outs: [Output<'_>; NO] = slices
            .try_into()
            .map_err(|_| InputError::new_err("internal: output count"))?;
        run_into(py, n, ins, outs, f, map_err)?;
    }
    Ok(arrs)
}

/// [`run`] into caller-provided output buffers (`n * width` values each).
///
/// # Errors
/// `map_err` of the first failing row.
pub fn run_into<const NI: usize, const NO: usize, E, F>(
    py: Python<'_>,
    n: usize,
    ins: [&Rows<'_>; NI],
    outs: [Output<'_>; NO],
    f: F,
    map_err: impl FnOnce(RowError<E>) -> PyErr,
) -> PyResult<()>
where
    E: Send,
    F: Fn([&[f64]; NI], [&mut [f64]; NO]) -> Result<(), E> + Sync + Send,
{
    let mut slices: [&[f64]; NI] = [&[]; NI];
    for (k, r) in ins.iter().enumerate() {
        slices[k] = r.slice()?;
    }
    let inputs: [Input<'_>; NI] = core::array::from_fn(|k| {
        let r = ins[k];
        (slices[k], r.width, if r.batched { r.width } else { 0 })
    });
    py.detach(|| par::par_rows(n, inputs, outs, f))
        .map_err(map_err)
}

/// A caller-provided output array (``out=``): must be a writeable, C-contiguous float64
/// numpy array of exactly `shape`.
pub fn out_arg<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    shape: &[usize],
) -> PyResult<PyReadwriteArrayDyn<'py, f64>> {
    let a = obj.cast::<PyArrayDyn<f64>>().map_err(|_| {
        InputError::new_err(format!(
            "`{name}` must be a float64 numpy array of shape {shape:?}"
        ))
    })?;
    if a.shape() != shape {
        return Err(InputError::new_err(format!(
            "`{name}` must have shape {shape:?}, got {:?}",
            a.shape()
        )));
    }
    if !a.is_c_contiguous() {
        return Err(InputError::new_err(format!(
            "`{name}` must be C-contiguous"
        )));
    }
    a.try_readwrite().map_err(|e| {
        InputError::new_err(format!(
            "`{name}` must be writeable and must not alias an input: {e}"
        ))
    })
}

/// The shape `(n, *tail)` when batched, else `tail`.
#[must_use]
pub fn shape_of(batched: bool, n: usize, tail: &[usize]) -> Vec<usize> {
    let mut shape = Vec::with_capacity(tail.len() + 1);
    if batched {
        shape.push(n);
    }
    shape.extend_from_slice(tail);
    shape
}

/// A writeable view of an ``out=`` array as a flat slice.
///
/// # Errors
/// [`InputError`] if the array is not contiguous.
pub fn out_slice<'a>(a: &'a mut PyReadwriteArrayDyn<'_, f64>) -> PyResult<&'a mut [f64]> {
    a.as_slice_mut()
        .map_err(|e| InputError::new_err(format!("`out`: {e}")))
}

/// An output: shape `(n, *tail)` when batched, else `tail` (a Python float for a scalar).
/// `a` is a flat array from [`run`] (reshaped as a view, no copy).
pub fn out(
    py: Python<'_>,
    a: Bound<'_, PyArray1<f64>>,
    batched: bool,
    n: usize,
    tail: &[usize],
) -> PyResult<Py<PyAny>> {
    if !batched && tail.is_empty() {
        let v = a
            .to_vec()
            .map_err(|e| InputError::new_err(format!("internal: {e}")))?;
        return Ok(PyFloat::new(py, v.first().copied().unwrap_or(f64::NAN))
            .into_any()
            .unbind());
    }
    Ok(a.reshape(shape_of(batched, n, tail))?.into_any().unbind())
}

/// A boolean output from a flat 0/1 array of [`run`] (same shape rules as [`out`]; a Python
/// bool for a scalar).
pub fn out_bool(
    py: Python<'_>,
    a: &Bound<'_, PyArray1<f64>>,
    batched: bool,
    n: usize,
    tail: &[usize],
) -> PyResult<Py<PyAny>> {
    let v = a
        .to_vec()
        .map_err(|e| InputError::new_err(format!("internal: {e}")))?;
    let b: Vec<bool> = v.iter().map(|&x| x != 0.0).collect();
    if !batched && tail.is_empty() {
        let x = b.first().copied().unwrap_or(false);
        return Ok(pyo3::types::PyBool::new(py, x)
            .to_owned()
            .into_any()
            .unbind());
    }
    Ok(PyArray1::from_vec(py, b)
        .reshape(shape_of(batched, n, tail))?
        .into_any()
        .unbind())
}
