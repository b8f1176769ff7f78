//! `twohands._core._testing`: for the package's own tests only, not part of the API.
//!
//! `inject_panic(site)` makes the next entry point panic where it would not otherwise, so that
//! tests can check that no Rust panic reaches Python as anything but a `RuntimeError`, through
//! every entry point and through sections run without the GIL, in an ordinary build. Nothing
//! panics unless a test asked for it; the cost to every call is one relaxed atomic load.

use std::sync::atomic::{AtomicU8, Ordering};

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use twohands_py_boundary::boundary;

/// Where an injected panic fires.
#[derive(Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Site {
    /// At the start of the next entry point, with the GIL held.
    Entry = 1,
    /// At the start of the next section run without the GIL (`errors::detached`).
    WithoutGil = 2,
}

/// The site armed, or 0 for none.
static INJECTED: AtomicU8 = AtomicU8::new(0);

/// Panics if a test injected a panic at `site`, disarming it first (it fires once).
#[inline]
pub fn panic_if_injected(site: Site) {
    if INJECTED.load(Ordering::Relaxed) == site as u8 && INJECTED.compare_exchange(site as u8, 0, Ordering::Relaxed, Ordering::Relaxed).is_ok() {
        let message = match site {
            Site::Entry => "panic injected by a test at an entry point",
            Site::WithoutGil => "panic injected by a test without the GIL",
        };
        // Unwinds as `panic!` does, without the panic hook's message and backtrace on stderr.
        std::panic::resume_unwind(Box::new(message));
    }
}

/// Arms a panic at `site`: "entry" (the next entry point called, the GIL held), "without_gil"
/// (the next section run without the GIL), or None to disarm.
#[boundary]
#[pyfunction]
#[pyo3(signature = (site))]
fn inject_panic(site: Option<&str>) -> PyResult<()> {
    let code = match site {
        None => 0,
        Some("entry") => Site::Entry as u8,
        Some("without_gil") => Site::WithoutGil as u8,
        Some(other) => return Err(PyValueError::new_err(format!("site: expected 'entry', 'without_gil' or None, got '{other}'"))),
    };
    INJECTED.store(code, Ordering::Relaxed);
    Ok(())
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let testing = PyModule::new(m.py(), "_testing")?;
    testing.add_function(wrap_pyfunction!(inject_panic, &testing)?)?;
    m.add_submodule(&testing)?;
    Ok(())
}
