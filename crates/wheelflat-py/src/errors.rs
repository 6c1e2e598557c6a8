//! The one mapping of core errors to Python exceptions, and the GIL-release helper.
//!
//! - `Error::InvalidInput` becomes `ValueError` (the message names the parameter, the value and the
//!   valid range);
//! - solver failures become subclasses of `WheelflatError`: `ConvergenceError`, `PcaTooSmallError`,
//!   `IntegrationError`;
//! - `Error::Interrupted` (parallel work stopped on request) becomes `KeyboardInterrupt`.

use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyKeyboardInterrupt, PyValueError};
use pyo3::prelude::*;
use std::time::Duration;
use wheelflat_core::cancel::Cancel;
use wheelflat_core::Error;

create_exception!(
    _core,
    WheelflatError,
    PyException,
    "Base class of the computation failures of wheelflat_rs."
);
create_exception!(
    _core,
    ConvergenceError,
    WheelflatError,
    "An iterative solver stopped at its iteration limit."
);
create_exception!(
    _core,
    PcaTooSmallError,
    WheelflatError,
    "The contact area reaches the border of the potential contact area."
);
create_exception!(
    _core,
    IntegrationError,
    WheelflatError,
    "The time integration failed."
);

/// Newtype so that `?` converts core errors into Python exceptions.
pub struct CoreError(pub Error);

impl From<Error> for CoreError {
    fn from(e: Error) -> Self {
        CoreError(e)
    }
}

impl From<CoreError> for PyErr {
    fn from(e: CoreError) -> PyErr {
        let msg = e.0.to_string();
        match e.0 {
            Error::InvalidInput { .. } => PyValueError::new_err(msg),
            Error::NotConverged { .. } => ConvergenceError::new_err(msg),
            Error::PcaTooSmall { .. } => PcaTooSmallError::new_err(msg),
            Error::Integration { .. } => IntegrationError::new_err(msg),
            Error::Interrupted { .. } => PyKeyboardInterrupt::new_err(msg),
        }
    }
}

/// Converts a core result into a Python result.
pub fn py_result<T>(r: wheelflat_core::Result<T>) -> PyResult<T> {
    r.map_err(|e| PyErr::from(CoreError(e)))
}

/// Runs `f` with the GIL released. `f` must only capture `Send` data.
pub fn without_gil<T, F>(py: Python<'_>, f: F) -> T
where
    F: Send + FnOnce() -> T,
    T: Send,
{
    py.detach(f)
}

/// How often [`interruptible`] looks for a pending signal while the work runs.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Runs the parallel work `f` with the GIL released, and stops it on Ctrl-C.
///
/// `f` runs on a thread of its own while this (the calling) thread looks for pending Python
/// signals every [`SIGNAL_POLL`]: Python runs signal handlers on the main thread only, which
/// is blocked while `f` runs on it. When a handler raises (`KeyboardInterrupt` for Ctrl-C),
/// the token passed to `f` is set, `f`'s tasks not yet started return
/// `Error::Interrupted`, and once `f` has returned the handler's exception is raised.
pub fn interruptible<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    F: Send + FnOnce(&Cancel) -> T,
    T: Send,
{
    let cancel = Cancel::new();
    let (out, raised) = py.detach(|| {
        std::thread::scope(|scope| {
            let caller = std::thread::current();
            let cancel = &cancel;
            let work = scope.spawn(move || {
                let out = f(cancel);
                caller.unpark();
                out
            });
            let mut raised = None;
            while !work.is_finished() {
                std::thread::park_timeout(SIGNAL_POLL);
                if raised.is_none() && !work.is_finished() {
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        cancel.set();
                        raised = Some(e);
                    }
                }
            }
            (work.join(), raised)
        })
    });
    match (out, raised) {
        (_, Some(e)) => Err(e),
        (Ok(v), None) => Ok(v),
        (Err(panic), None) => std::panic::resume_unwind(panic),
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("WheelflatError", py.get_type::<WheelflatError>())?;
    m.add("ConvergenceError", py.get_type::<ConvergenceError>())?;
    m.add("PcaTooSmallError", py.get_type::<PcaTooSmallError>())?;
    m.add("IntegrationError", py.get_type::<IntegrationError>())?;
    Ok(())
}
