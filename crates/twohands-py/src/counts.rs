//! Python ints as counts: any int is accepted and checked here, so that a negative or huge value
//! gets an error naming its field (pyo3's own conversion to `usize` raises an OverflowError that
//! names none).

use pyo3::prelude::*;
use twohands_core::parallel::Threads;
use twohands_core::Error;

use crate::errors::to_py;

/// `value` as a count of at least `minimum`.
pub(crate) fn count(field: &str, value: i128, minimum: usize) -> PyResult<usize> {
    match usize::try_from(value) {
        Ok(v) if v >= minimum => Ok(v),
        _ => Err(to_py(Error::invalid(field, format!("must be an integer of at least {minimum}, got {value}")))),
    }
}

/// The `threads` argument of a batch: 0 for all cores, else that many threads.
pub(crate) fn threads(value: i128) -> PyResult<Threads> {
    Ok(Threads::from_count(count("threads", value, 0)?))
}
