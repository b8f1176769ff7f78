//! Core errors and Rust panics, turned into Python exceptions.

use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::create_exception;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use twohands_core::Error;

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

/// Runs `f` without the GIL; a panic becomes a RuntimeError instead of unwinding into Python.
pub fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> Result<T, Error> + Send) -> PyResult<T> {
    py.detach(|| catch_unwind(AssertUnwindSafe(f)))
        .map_err(|payload| PyRuntimeError::new_err(format!("internal error in twohands-core (please report it): {}", panic_message(&*payload))))?
        .map_err(to_py)
}

/// Like [`detached`] but keeps the GIL, for calls too short to be worth releasing it.
pub fn guarded<T>(f: impl FnOnce() -> Result<T, Error>) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(f))
        .map_err(|payload| PyRuntimeError::new_err(format!("internal error in twohands-core (please report it): {}", panic_message(&*payload))))?
        .map_err(to_py)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("TwohandsError", py.get_type::<TwohandsError>())?;
    m.add("UrdfError", py.get_type::<UrdfError>())?;
    m.add("RobotConfigError", py.get_type::<RobotConfigError>())?;
    Ok(())
}
