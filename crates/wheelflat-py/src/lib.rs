//! Python bindings of wheelflat_rs (`wheelflat_rs._core`).
//!
//! Only conversions live here: arrays in and out, arguments, and the mapping of core errors to
//! Python exceptions (see [`errors`]). All numerics are in `wheelflat-core`.

use pyo3::prelude::*;

mod contact;
mod dynamics;
mod errors;
mod geometry;

/// Refuses an estimated allocation of `bytes` above the memory budget (`ValueError` naming
/// `what`, its `cause` and the `hint`); see `wheelflat_core::limits`.
#[pyfunction]
fn check_memory(what: &str, cause: &str, bytes: f64, hint: &str) -> PyResult<()> {
    errors::py_result(wheelflat_core::limits::check_memory(
        what, cause, bytes, hint,
    ))
}

/// The compiled module.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // An unusable WHEELFLAT_SIMD stops the import with the reason, before any kernel runs.
    let level = wheelflat_core::simd::configured_level()
        .map_err(pyo3::exceptions::PyImportError::new_err)?;
    m.add("SIMD_LEVEL", level.name())?;
    let levels: Vec<&str> = wheelflat_core::simd::available_levels()
        .iter()
        .map(|l| l.name())
        .collect();
    m.add("SIMD_LEVELS", levels)?;
    m.add_function(wrap_pyfunction!(check_memory, m)?)?;
    errors::register(m)?;
    contact::register(m)?;
    geometry::register(m)?;
    dynamics::register(m)?;
    Ok(())
}
