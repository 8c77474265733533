//! numpy in and out. Inputs of any real dtype and any memory layout are viewed as C-contiguous
//! float64 (numpy converts, or copies a strided array, only when it must); anything else is a
//! TypeError that names the argument. Results are handed to numpy without a copy.

use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

/// `value` as a C-contiguous float64 array.
pub(crate) fn float_array<'py>(
    py: Python<'py>,
    value: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    // The common case without a call into Python: already float64 and C-contiguous.
    if let Ok(array) = value.downcast::<PyArrayDyn<f64>>() {
        if array.is_c_contiguous() {
            if let Ok(view) = array.try_readonly() {
                return Ok(view);
            }
        }
    }
    let numpy = py.import("numpy")?;
    let array = numpy
        .call_method1("asarray", (value,))
        .map_err(|e| PyTypeError::new_err(format!("{name} must be an array of numbers: {e}")))?;
    let dtype = array.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "i" | "u" | "f") {
        return Err(PyTypeError::new_err(format!(
            "{name} must hold real numbers (float64, or an integer or float dtype to convert); \
             got dtype {}",
            dtype.str()?
        )));
    }
    let array = numpy.call_method1("ascontiguousarray", (array, numpy.getattr("float64")?))?;
    array.extract::<PyReadonlyArrayDyn<'py, f64>>()
}

/// How many configurations arrays of this shape hold: `(dof,)` is one (`None`: answer with a
/// single result), `(n, dof)` is n.
pub(crate) fn configurations(shape: &[usize], dof: usize, name: &str) -> PyResult<Option<usize>> {
    match shape {
        [d] if *d == dof => Ok(None),
        [n, d] if *d == dof && *n > 0 => Ok(Some(*n)),
        [0, d] if *d == dof => Err(PyValueError::new_err(format!(
            "{name} holds no configuration (shape (0, {dof}))"
        ))),
        _ => Err(PyValueError::new_err(format!(
            "{name} has shape {shape:?}; the model has {dof} dof: pass shape ({dof},) for one \
             configuration or (n, {dof}) for n"
        ))),
    }
}

/// A flat vector of results as an array of `shape` (no copy: numpy takes the vector).
pub(crate) fn into_array<'py>(
    py: Python<'py>,
    values: Vec<f64>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    let flat = PyArray1::from_vec(py, values);
    if shape.len() == 1 {
        return Ok(flat.into_any());
    }
    Ok(flat.reshape(shape)?.into_any())
}

/// The flat values of a checked input array.
pub(crate) fn values<'a>(array: &'a PyReadonlyArrayDyn<'_, f64>) -> &'a [f64] {
    array
        .as_slice()
        .expect("float_array returns C-contiguous arrays")
}

/// The shape of a checked input array.
pub(crate) fn shape(array: &PyReadonlyArrayDyn<'_, f64>) -> Vec<usize> {
    array.shape().to_vec()
}
