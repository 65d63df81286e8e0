//! Studies: designs of experiments, calibration campaigns, the closed loop.

pub mod campaign;
pub mod doe;
