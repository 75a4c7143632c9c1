//! rendeq's Python package: the extension module `rendeq._rendeq`, a thin
//! layer over the library's public API; `python/rendeq/__init__.py`
//! re-exports it, and `docs/guide/python.md` is its guide.
//!
//! Every long call releases the GIL; renders poll for Ctrl-C. Arrays are
//! handed to numpy without a copy, and nothing outlives a call but the
//! objects it returns.

mod checks;
mod convert;
mod render;
mod scene;

use pyo3::prelude::*;

pyo3::create_exception!(
    rendeq,
    Error,
    pyo3::exceptions::PyException,
    "What rendeq reports of a bad scene, setting or file: the command line's message, naming the file, line and entry."
);

#[pymodule]
fn _rendeq(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("Error", m.py().get_type::<Error>())?;
    m.add_class::<scene::Scene>()?;
    m.add_class::<render::Render>()?;
    m.add_function(wrap_pyfunction!(scene::load, m)?)?;
    m.add_function(wrap_pyfunction!(render::merge, m)?)?;
    m.add_function(wrap_pyfunction!(checks::diff, m)?)?;
    m.add_function(wrap_pyfunction!(checks::validate, m)?)?;
    m.add_function(wrap_pyfunction!(checks::read_exr_channels, m)?)?;
    m.add_function(wrap_pyfunction!(checks::info, m)?)?;
    Ok(())
}
