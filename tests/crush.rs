//! A seed squeezed between a fixed floor and a plate pressed down on it at a prescribed speed:
//! without a crush rule the run stops when the overlap passes the limit, naming the body, the
//! part and the step; with `crush_speed` above the seed's speed the seed is removed at that same
//! step and reported, and the run goes on.

mod common;

use clumpdem::api::{ClumpModel, Domain, Motion, Simulation, SimulationConfig, WallShape};
use clumpdem::world::ContactOptions;
use clumpdem::Vec3;
use nalgebra::UnitQuaternion;

/// Sphere radius (m) and the plate's speed towards the floor (m/s).
const R: f64 = 0.004;
const PRESS: f64 = 0.05;

fn squeeze(crush_speed: f64) -> (Simulation, clumpdem::Result<u64>) {
    let mut s = common::peanut_steel_simulation(SimulationConfig {
        domain: Domain::new([-0.05, -0.05, -0.01], [0.05, 0.05, 0.05]),
        time_step: 2e-6,
        skin: 5e-4,
        contact: ContactOptions {
            max_overlap_fraction: 0.3,
            crush_speed,
            ..ContactOptions::default()
        },
        ..SimulationConfig::default()
    });
    let plane = |z: f64, n: f64| WallShape::Plane {
        point: Vec3::new(0.0, 0.0, z),
        normal: Vec3::new(0.0, 0.0, n),
        half_extents: None,
    };
    s.add_wall("floor", plane(0.0, 1.0), "steel", Motion::fixed())
        .unwrap();
    // the plate starts just above the sphere and moves down for 0.1 s (5 mm, more than a radius)
    s.add_wall(
        "press",
        plane(2.0 * R + 1e-4, -1.0),
        "steel",
        Motion::translate([0.0, 0.0, -PRESS], 0.0, 0.1),
    )
    .unwrap();
    let t = s
        .add_seed_type("ball", ClumpModel::single_sphere(R, 1390.0), "peanut")
        .unwrap();
    s.add_seed(
        t,
        Vec3::new(0.0, 0.0, R),
        UnitQuaternion::identity(),
        Vec3::zeros(),
    )
    .unwrap();
    let r = s.run_for(0.06);
    (s, r)
}

#[test]
fn a_squeezed_seed_stops_the_run_or_is_crushed() {
    // without the rule: a blow-up naming the body, the press or the floor, and the step
    let (_, r) = squeeze(0.0);
    let e = r.expect_err("the squeeze must stop the run").to_string();
    assert!(e.contains("body 0") && e.contains("overlap"), "{e}");
    assert!(
        e.contains("wall `floor`") || e.contains("wall `press`"),
        "{e}"
    );
    let step: u64 = e
        .split("step ")
        .nth(1)
        .and_then(|t| t.split(',').next())
        .and_then(|t| t.parse().ok())
        .expect("the step in the message");
    // the overlap of each contact reaches 0.3 R when the plate has closed 0.6 R + the start
    // gap (the sphere is centred between the two): a plate at PRESS m/s takes this long
    let expected = (0.6 * R + 1e-4) / PRESS / 2e-6;
    assert!(
        (step as f64 - expected).abs() < 0.02 * expected,
        "stopped at step {step}, the geometry gives {expected:.0}"
    );
    // with the rule (the seed moves far slower than 1 m/s): removed at that step, reported
    let (s, r) = squeeze(1.0);
    r.expect("a crushed seed does not stop the run");
    assert_eq!(s.seed_count(), 0);
    let c = &s.crushed()[0];
    assert_eq!((s.crushed().len(), c.seed.index()), (1, 0));
    assert!(c.pressed_by == "floor" || c.pressed_by == "press", "{c:?}");
    assert!(
        (c.time / 2e-6 - step as f64).abs() < 1.5,
        "{c:?} vs step {step}"
    );
    assert!(c.overlap > 0.3 * R && c.overlap < 0.31 * R, "{c:?}");
    assert!(c.speed < 1.0);
}
