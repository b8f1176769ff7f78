//! Taking the bindings' locks without deadlocking against the GIL.
//!
//! A batch call releases the GIL while it computes, holding its object's lock, and takes the GIL
//! back before it lets the lock go (to build its result). Another thread that waited for that
//! lock while holding the GIL would wait forever. So a lock that is not free at once is waited
//! for with the GIL released, and then tried again with it held.

use std::sync::{Mutex, MutexGuard, RwLock, RwLockReadGuard, RwLockWriteGuard, TryLockError};

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

fn poisoned(what: &str) -> PyErr {
    PyRuntimeError::new_err(format!("{what} poisoned by an earlier panic"))
}

/// Takes with `attempt`; while the lock is held elsewhere, waits with `wait` (which blocks until
/// it is free, then lets it go) without the GIL.
fn take<G>(what: &str, mut attempt: impl FnMut() -> Result<G, TryLockError<G>>, wait: impl Fn() + Send + Sync) -> PyResult<G> {
    loop {
        match attempt() {
            Ok(guard) => return Ok(guard),
            Err(TryLockError::Poisoned(_)) => return Err(poisoned(what)),
            Err(TryLockError::WouldBlock) => Python::attach(|py| py.detach(&wait)),
        }
    }
}

pub fn read<'a, T: Send + Sync>(lock: &'a RwLock<T>, what: &str) -> PyResult<RwLockReadGuard<'a, T>> {
    take(what, || lock.try_read(), || drop(lock.read()))
}

pub fn write<'a, T: Send + Sync>(lock: &'a RwLock<T>, what: &str) -> PyResult<RwLockWriteGuard<'a, T>> {
    take(what, || lock.try_write(), || drop(lock.write()))
}

pub fn lock<'a, T: Send>(lock: &'a Mutex<T>, what: &str) -> PyResult<MutexGuard<'a, T>> {
    take(what, || lock.try_lock(), || drop(lock.lock()))
}
