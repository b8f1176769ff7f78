//! Borrowing numpy arrays as slices, without copies (and copying the few values of a single
//! configuration where that is cheaper than the borrow).

use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

pub fn vector<'a>(array: &'a PyReadonlyArray1<'_, f64>, field: &str, len: usize) -> PyResult<&'a [f64]> {
    let slice = array
        .as_slice()
        .map_err(|_| PyValueError::new_err(format!("{field}: expected a C-contiguous float64 array")))?;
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
    let slice = array
        .as_slice()
        .map_err(|_| PyValueError::new_err(format!("{field}: expected a C-contiguous float64 array")))?;
    Ok((slice, shape[0]))
}

/// Most joints a dual-arm configuration may have for [`copy_vector`].
pub const MAX_DOF: usize = 64;

/// Copies a float64 vector of `len` values onto the stack, for the hottest single calls: it skips
/// numpy's borrow tracking, which costs more than a single collision check. The values are read
/// once, with the GIL held, and never referenced afterwards.
pub fn copy_vector<const N: usize>(array: &Bound<'_, numpy::PyArray1<f64>>, field: &str, len: usize) -> PyResult<[f64; N]> {
    use numpy::{PyArrayMethods, PyUntypedArrayMethods};
    if len > N {
        return Err(PyValueError::new_err(format!("{field}: at most {N} values are supported, the robot has {len}")));
    }
    if array.len() != len {
        return Err(PyValueError::new_err(format!("{field}: expected shape ({len},), got ({},)", array.len())));
    }
    let mut out = [0.0; N];
    if array.is_contiguous() {
        // SAFETY: the GIL is held and the slice is copied out before any other Python code runs, so
        // no Rust borrow of this array can exist or be taken meanwhile.
        let values = unsafe { array.as_slice() }.map_err(|_| PyValueError::new_err(format!("{field}: expected a C-contiguous float64 array")))?;
        out[..len].copy_from_slice(values);
    } else {
        let readonly = array.readonly();
        for (slot, value) in out.iter_mut().zip(readonly.as_array().iter()) {
            *slot = *value;
        }
    }
    Ok(out)
}
