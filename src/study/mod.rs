//! Studies: designs of experiments, calibration campaigns, the closed loop.

pub mod campaign;
pub mod chain;
pub mod closed_loop;
pub mod doe;
pub mod report;
