//! The Python package `flexlink` (SPEC §5), built from this crate by maturin with the
//! `python` feature: the same scene reader, model and [`crate::run::command`] runs as the
//! binary, with numpy arrays in and out, so that a result is bit for bit the CLI's on the same
//! settings.
//!
//! - [`scene`]: `Scene` (a resolved scene file) and `Model` (its matrices at a state);
//! - [`runs`]: `rigid`, `simulate`, `inverse`, `modes`, `paper_check`; long runs release the
//!   GIL and report to an optional progress callback;
//! - [`convert`]: numpy arrays, columns and JSON values across the boundary.
//!
//! Errors: bad input (a scene, a state, a forces table, an impossible request) raises
//! `ValueError` with the CLI's one-line message; a run that stops early returns its rows with
//! the reason in `summary["stopped"]` (inverse and simulate alike).

mod convert;
mod runs;
mod scene;

use pyo3::prelude::*;

/// The native module `flexlink._native`, re-exported by the package's `__init__.py`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<scene::PyScene>()?;
    m.add_class::<scene::PyModel>()?;
    m.add_function(wrap_pyfunction!(runs::rigid, m)?)?;
    m.add_function(wrap_pyfunction!(runs::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(runs::inverse, m)?)?;
    m.add_function(wrap_pyfunction!(runs::modes, m)?)?;
    m.add_function(wrap_pyfunction!(runs::paper_check, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
