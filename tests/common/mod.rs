//! Shared helpers of the integration tests.
#![allow(dead_code)]

use clumpdem::clump::{ClumpModel, ClumpSphere};
use clumpdem::experiments::repose::ReposeConfig;
use clumpdem::world::factory::Region;

/// A coarse peanut: `n` spheres on the long axis of the paper's 17.16 x 8.09 x 7.41 mm kernel,
/// mass and inertia of the solid ellipsoid at 1390 kg/m^3 (cheap, for end-to-end tests).
pub fn chain_peanut(n: usize) -> ClumpModel {
    let (a, b, c) = (8.58e-3, 4.045e-3, 3.705e-3);
    let r0 = 0.5 * (b + c);
    let span = a - 0.8 * r0;
    let spheres = (0..n)
        .map(|k| {
            let x = -span + 2.0 * span * k as f64 / (n - 1) as f64;
            let r = r0 * (1.0 - (x / a).powi(2)).sqrt().max(0.45);
            ClumpSphere {
                center: [x, 0.0, 0.0],
                radius: r,
                surface: true,
            }
        })
        .collect();
    let m = 1390.0 * 4.0 / 3.0 * std::f64::consts::PI * a * b * c;
    ClumpModel {
        name: format!("chain-{n}"),
        spheres,
        mass: m,
        principal_inertia: [
            m / 5.0 * (b * b + c * c),
            m / 5.0 * (a * a + c * c),
            m / 5.0 * (a * a + b * b),
        ],
    }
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
