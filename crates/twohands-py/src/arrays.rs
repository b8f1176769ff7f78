//! Borrowing numpy arrays as slices, without copies (and copying the few values of a single
//! configuration where that is cheaper than the borrow); poses out as 4x4 arrays.

use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

pub fn vector<'a>(array: &'a PyReadonlyArray1<'_, f64>, field: &str, len: usize) -> PyResult<&'a [f64]> {
    let slice = array.as_slice().map_err(|_| PyValueError::new_err(format!("{field}: expected a C-contiguous float64 array")))?;
    if slice.len() != len {
        return Err(PyValueError::new_err(format!("{field}: expected shape ({len},), got ({},)", slice.len())));
    }
    Ok(slice)
}

pub fn matrix<'a>(array: &'a PyReadonlyArray2<'_, f64>, field: &str, columns: usize) -> PyResult<(&'a [f64], usize)> {
    let shape = array.shape();
    if shape[1] != columns {
        return Err(PyValueError::new_err(format!("{field}: expected shape (N, {columns}), got ({}, {})", shape[0], shape[1])));
    }
    Ok((rows_slice(array, field)?, shape[0]))
}

/// The values of a 2-D array, row after row. `as_slice` alone also takes a Fortran-ordered
/// array, whose rows are not contiguous: it would be read column by column.
pub fn rows_slice<'a, T: numpy::Element>(array: &'a PyReadonlyArray2<'_, T>, field: &str) -> PyResult<&'a [T]> {
    let slice = if array.is_c_contiguous() { array.as_slice().ok() } else { None };
    slice.ok_or_else(|| PyValueError::new_err(format!("{field}: expected a C-contiguous array")))
}

/// Calls `f` with the values of a float64 vector of `len` values, for the hottest single calls:
/// a contiguous array is read in place, without numpy's borrow tracking, which costs more than a
/// single collision check. `f` must not run Python code: the GIL is held throughout, so nothing
/// can write to the array while `f` reads it.
pub fn with_vector<T>(array: &Bound<'_, numpy::PyArray1<f64>>, field: &str, len: usize, f: impl FnOnce(&[f64]) -> PyResult<T>) -> PyResult<T> {
    use numpy::{PyArrayMethods, PyUntypedArrayMethods};
    if array.len() != len {
        return Err(PyValueError::new_err(format!("{field}: expected shape ({len},), got ({},)", array.len())));
    }
    if array.is_contiguous() {
        // SAFETY: the GIL is held until `f` returns and `f` runs no Python code, so no other
        // borrow of this array can be taken, nor its data changed, meanwhile.
        let values = unsafe { array.as_slice() }.map_err(|_| PyValueError::new_err(format!("{field}: expected a C-contiguous float64 array")))?;
        f(values)
    } else {
        let values: Vec<f64> = array.readonly().as_array().iter().copied().collect();
        f(&values)
    }
}

/// `numpy.asarray` and `numpy.ascontiguousarray`, looked up once: an import per call costs
/// several microseconds.
static ASARRAY: pyo3::sync::PyOnceLock<Py<PyAny>> = pyo3::sync::PyOnceLock::new();
static CONTIGUOUS: pyo3::sync::PyOnceLock<Py<PyAny>> = pyo3::sync::PyOnceLock::new();

fn numpy_function<'py>(py: Python<'py>, cell: &'static pyo3::sync::PyOnceLock<Py<PyAny>>, name: &str) -> PyResult<&'py Bound<'py, PyAny>> {
    Ok(cell.get_or_try_init(py, || py.import("numpy")?.getattr(name).map(Bound::unbind))?.bind(py))
}

/// A shape as Python prints it: `(7,)`, `(2, 7)`.
fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!("({})", shape.iter().map(usize::to_string).collect::<Vec<_>>().join(", ")),
    }
}

/// Any array-like of real numbers (a numpy array of any real dtype, a list, a tuple) as a
/// C-contiguous float64 array of `D` dimensions whose last one is `last` long: as it is where it
/// already is one (no copy, no call into Python), else converted by numpy. Errors name `field`.
fn float_array<'py, D: numpy::ndarray::Dimension>(value: &Bound<'py, PyAny>, field: &str, last: usize) -> PyResult<Bound<'py, numpy::PyArray<f64, D>>> {
    use numpy::{PyArrayDescrMethods, PyUntypedArray};
    if let Ok(array) = value.cast::<numpy::PyArray<f64, D>>() {
        if array.is_c_contiguous() && array.shape().last() == Some(&last) {
            return Ok(array.clone());
        }
    }
    let py = value.py();
    let array = numpy_function(py, &ASARRAY, "asarray")?.call1((value,))?.cast_into::<PyUntypedArray>()?;
    let dtype = array.dtype();
    if !b"fiub".contains(&dtype.kind()) {
        return Err(PyValueError::new_err(format!("{field}: expected real numbers, got an array of dtype {}", dtype.str()?)));
    }
    let ndim = D::NDIM.expect("fixed dimensions");
    if array.ndim() != ndim || array.shape().last() != Some(&last) {
        let expected = if ndim == 1 { format!("({last},)") } else { format!("(N, {last})") };
        return Err(PyValueError::new_err(format!("{field}: expected shape {expected}, got {}", shape_text(array.shape()))));
    }
    let contiguous = numpy_function(py, &CONTIGUOUS, "ascontiguousarray")?.call1((array, numpy::dtype::<f64>(py)))?;
    Ok(contiguous.cast_into::<numpy::PyArray<f64, D>>()?)
}

/// An array-like as a float64 vector of `len` values (see [`float_array`]).
pub fn float_vector<'py>(value: &Bound<'py, PyAny>, field: &str, len: usize) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
    float_array(value, field, len)
}

/// An array-like as float64 rows of `columns` values (see [`float_array`]).
pub fn float_rows<'py>(value: &Bound<'py, PyAny>, field: &str, columns: usize) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    float_array(value, field, columns)
}

/// A pose as a new 4x4 homogeneous transform.
pub fn frame_array<'py>(py: Python<'py>, frame: &twohands_core::math::Frame) -> Bound<'py, numpy::PyArray2<f64>> {
    use numpy::IntoPyArray;
    let mut out = numpy::ndarray::Array2::zeros((4, 4));
    frame.to_matrix_row_major(out.as_slice_mut().expect("fresh arrays are contiguous"));
    out.into_pyarray(py)
}
