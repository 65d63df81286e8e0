//! Clump models: shapes filled with overlapping spheres, their fidelity and mass properties.

pub mod build;
pub mod fidelity;
pub mod fill;
mod grid;
pub mod io;
pub mod mass;
pub mod model;
pub mod peanut;
pub mod picture;
pub mod stiffness;

pub use build::{build_clump, BuildOptions, BuiltClump, ClumpReport, MassSpec};
pub use fill::{fill, FillOptions, Filling};
pub use io::{parse_model, read_model, write_model};
pub use mass::MassBasis;
pub use model::{ClumpModel, ClumpSphere};
pub use peanut::peanut_model;
