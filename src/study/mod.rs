//! Studies: designs of experiments, calibration campaigns, the closed loop.

pub mod doe;
