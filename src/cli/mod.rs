//! One module per subcommand: argument struct and `run`.

pub mod calibrate;
pub mod clump;
pub mod diagnose;
pub mod doe;
pub mod identify;
pub mod impact;
pub mod repose;
pub mod sphere_study;
pub mod synth;
