//! clumpdem: discrete-element simulation of seeds as rigid clumps of overlapping spheres,
//! built on the Rapier physics engine, with the calibration studies of the peanut paper.
//!
//! Floors, bottom first; a module uses only the modules of the floors below its own
//! (checked by `tests/floors.rs`):
//!
//! 1. `error`, `stop`: errors that name the field (or file) and the allowed range; the
//!    process-wide stop request (Ctrl-C from Python)
//! 2. `config`, `table`: reading configs (TOML over the defaults, `--set`, provenance) and
//!    CSV tables (cells that name their file, line and column in errors)
//! 3. `shape`, `contact`, `integrate`, `measure`, `plot`: seed shapes, the contact law and the
//!    pair search, the integrator, the measurement of a pile, charts
//! 4. `clump`: sphere clumps of a shape, their mass properties and stiffness
//! 5. `material`: materials, interactions, pair coefficients, time-step rules
//! 6. `world`: the typed sets (seed types, bodies, walls, materials, contact lists), the
//!    Rapier sets, factories
//! 7. `sim`: one time step
//! 8. `output`: VTK frames and CSV series
//! 9. `api`: the engine API (`Simulation`), the one front door of every experiment, bench,
//!    example and binding; `world` and `sim` below it are public for the engine's own tests
//! 10. `experiments`: impact, repose, the seeder, the virtual lab
//! 11. `study`: designs of experiments, campaigns, replicates, the calibration chain

pub mod api;
pub mod clump;
pub mod config;
pub mod contact;
pub mod error;
pub mod experiments;
pub mod integrate;
pub mod material;
pub mod measure;
pub mod output;
pub mod plot;
pub mod shape;
pub mod sim;
pub mod stop;
pub mod study;
pub mod table;
pub mod world;

pub use error::{Error, Result};

/// The vector type used throughout (f64: overlaps are micrometres on positions of decimetres).
pub type Vec3 = nalgebra::Vector3<f64>;
