//! Shared helpers of the integration tests.
#![allow(dead_code)]

use clumpdem::clump::ClumpModel;
use clumpdem::experiments::repose::ReposeConfig;
use clumpdem::world::factory::Region;

/// A coarse peanut: `n` spheres on the long axis of the paper's kernel.
pub fn chain_peanut(n: usize) -> ClumpModel {
    ClumpModel::chain_peanut(n)
}

/// A small repose test: `seeds` seeds into a 50 mm cylinder, lifted at 0.2 m/s, no VTK.
pub fn small_repose(seeds: usize) -> ReposeConfig {
    let mut cfg = ReposeConfig::default();
    cfg.seeds = seeds;
    cfg.cylinder.inner_diameter = 0.05;
    cfg.cylinder.lift_height = 0.08;
    cfg.cylinder.lift_speed = 0.2;
    cfg.factory_region = Region::Cylinder {
        base: [0.0, 0.0, 0.06],
        radius: 0.015,
        height: 0.06,
    };
    cfg.measure.surface_cell_m = 0.004;
    cfg.vtk_interval = 0.0;
    cfg
}
