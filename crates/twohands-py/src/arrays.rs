//! Borrowing numpy arrays as slices, without copies.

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
