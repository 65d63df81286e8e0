//! Python bindings of clumpdem: the native module `clumpdem._clumpdem`, wrapped by the pure
//! Python package `clumpdem` (repose runs, clump models, the embedding simulation, DOE fits).

use pyo3::prelude::*;

mod clump;
mod convert;
mod doe;
mod run;
mod sim;

/// The native module.
#[pymodule]
fn _clumpdem(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run::repose_json, m)?)?;
    m.add_function(wrap_pyfunction!(run::repose_config, m)?)?;
    m.add_function(wrap_pyfunction!(clump::build_clump, m)?)?;
    m.add_function(wrap_pyfunction!(doe::fit_json, m)?)?;
    m.add_class::<clump::Clump>()?;
    m.add_class::<sim::Simulation>()?;
    m.add("__version__", clumpdem::config::VERSION)?;
    m.add("COMMIT", clumpdem::config::COMMIT)?;
    Ok(())
}
