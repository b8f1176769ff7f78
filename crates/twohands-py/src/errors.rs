//! Core errors and Rust panics, turned into Python exceptions.

use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::create_exception;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use twohands_core::Error;

use crate::testing;

create_exception!(_core, TwohandsError, PyValueError, "Base class of twohands' input errors; a ValueError.");
create_exception!(_core, UrdfError, TwohandsError, "A URDF that cannot be loaded as a robot.");
create_exception!(_core, RobotConfigError, TwohandsError, "A robot config (YAML) that does not fit its URDF.");

pub fn to_py(error: Error) -> PyErr {
    let message = error.to_string();
    match error {
        Error::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
        Error::Io { .. } => PyOSError::new_err(message),
        Error::Urdf { .. } => UrdfError::new_err(message),
        Error::Config { .. } => RobotConfigError::new_err(message),
        _ => TwohandsError::new_err(message),
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| payload.downcast_ref::<String>().cloned()).unwrap_or_else(|| "unknown panic".into())
}

/// Runs `f`; a panic in it becomes a RuntimeError instead of unwinding into Python.
fn catching<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(f))
        .unwrap_or_else(|payload| Err(PyRuntimeError::new_err(format!("internal error in twohands-core (please report it): {}", panic_message(&*payload)))))
}

/// The body of every Python entry point (put there by `#[boundary]`, crate
/// `twohands-py-boundary`): pyo3 alone would raise a panic as `PanicException`, a
/// `BaseException`.
pub fn boundary<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    catching(|| {
        testing::panic_if_injected(testing::Site::Entry);
        f()
    })
}

/// Runs `f` without the GIL; a panic becomes a RuntimeError, caught before the GIL is taken back.
pub fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> Result<T, Error> + Send) -> PyResult<T> {
    py.detach(|| {
        catching(|| {
            testing::panic_if_injected(testing::Site::WithoutGil);
            f().map_err(to_py)
        })
    })
}

/// A core result as a Python one, for calls too short to be worth releasing the GIL (a panic
/// here is caught as in [`detached`]).
pub fn guarded<T>(f: impl FnOnce() -> Result<T, Error>) -> PyResult<T> {
    catching(|| f().map_err(to_py))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("TwohandsError", py.get_type::<TwohandsError>())?;
    m.add("UrdfError", py.get_type::<UrdfError>())?;
    m.add("RobotConfigError", py.get_type::<RobotConfigError>())?;
    Ok(())
}
