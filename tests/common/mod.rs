//! Shared helpers of the integration tests.
#![allow(dead_code)]

use clumpdem::clump::ClumpModel;
use clumpdem::experiments::repose::ReposeConfig;

/// A coarse peanut: `n` spheres on the long axis of the paper's kernel.
pub fn chain_peanut(n: usize) -> ClumpModel {
    ClumpModel::chain_peanut(n)
}

/// A small repose test: `seeds` seeds into a 50 mm cylinder, lifted at 0.2 m/s, no VTK.
pub fn small_repose(seeds: usize) -> ReposeConfig {
    ReposeConfig::quick(seeds)
}
