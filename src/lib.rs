//! clumpdem: discrete-element simulation of seeds as rigid clumps of overlapping spheres,
//! built on the Rapier physics engine, with the calibration studies of the peanut paper.
//!
//! Floors, each using only the ones below it:
//! `shape` -> `clump` -> `material`, `contact`, `integrate`, `world`, `sim` -> `experiments`
//! -> `measure` -> `study`.

pub mod api;
pub mod clump;
pub mod config;
pub mod error;
pub mod measure;
pub mod plot;
pub mod shape;
pub mod study;

pub use error::{Error, Result};

/// The vector type used throughout (f64: overlaps are micrometres on positions of decimetres).
pub type Vec3 = nalgebra::Vector3<f64>;
pub mod contact;
pub mod experiments;
pub mod integrate;
pub mod material;
pub mod output;
pub mod sim;
pub mod stop;
pub mod world;
