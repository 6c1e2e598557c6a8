//! Python bindings of wheelflat_rs (`wheelflat_rs._core`).
//!
//! Only conversions live here: arrays in and out, arguments, and the mapping of core errors to
//! Python exceptions (see [`errors`]). All numerics are in `wheelflat-core`.

use pyo3::prelude::*;

mod contact;
mod dynamics;
mod errors;
mod geometry;

/// The compiled module.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    contact::register(m)?;
    geometry::register(m)?;
    dynamics::register(m)?;
    Ok(())
}
