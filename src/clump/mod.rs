//! Clump models: shapes filled with overlapping spheres, their fidelity and mass properties.

pub mod model;

pub use model::{ClumpModel, ClumpSphere};

/// The peanut clump with `n` spheres (temporary: until the clump builder lands).
pub fn peanut_model(n: usize) -> crate::Result<ClumpModel> {
    Err(crate::Error::invalid(format!(
        "peanut model with {n} spheres: the clump builder is not merged yet"
    )))
}

/// Read a clump model file (temporary: until the clump builder lands).
pub fn read_model(path: &std::path::Path) -> crate::Result<ClumpModel> {
    Err(crate::Error::invalid(format!(
        "{}: clump files not readable yet",
        path.display()
    )))
}
