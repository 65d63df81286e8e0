//! Clump models: shapes filled with overlapping spheres, their fidelity and mass properties.

pub mod model;

pub use model::{ClumpModel, ClumpSphere};
