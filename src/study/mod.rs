//! Studies: designs of experiments, calibration campaigns, the closed loop.

pub mod calibrate;
pub mod campaign;
pub mod chain;
pub mod closed_loop;
pub mod doe;
pub mod plan;
pub mod replicates;
pub mod report;
pub mod schedule;
pub mod sphere_study;
pub mod uncertainty;
