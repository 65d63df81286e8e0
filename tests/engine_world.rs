//! World-level verification: the force the world applies equals the formula, rolling
//! deceleration, torque-free clump invariants, rest without creep, and the Verlet list missing
//! nothing. Tolerances as stated in each test.

use clumpdem::clump::{ClumpModel, ClumpSphere};
use clumpdem::contact::law::{LeverArm, RollingModel, RollingOptions, SpinDirection};
use clumpdem::material::{AttractiveForce, Interaction, Material};
use clumpdem::sim;
use clumpdem::world::factory::{Factory, FactoryConfig, Region};
use clumpdem::world::{ContactOptions, Motion, SleepOptions, WallId, WallShape, World};
use clumpdem::Vec3;
use nalgebra::UnitQuaternion;

fn interaction(a: &str, b: &str, e: f64, mu: f64, mu_r: f64) -> Interaction {
    Interaction {
        a: a.into(),
        b: b.into(),
        restitution: e,
        static_friction: mu,
        rolling_friction: mu_r,
        cohesion: 0.0,
    }
}

fn world_with(dt: f64, options: ContactOptions, mu_r: f64) -> World {
    let mut w = World::new(dt, 2e-4, options).unwrap();
    w.add_material(Material::peanut()).unwrap();
    w.add_material(Material::steel()).unwrap();
    w.set_interaction(interaction("peanut", "peanut", 0.6, 0.5, mu_r))
        .unwrap();
    w.set_interaction(interaction("peanut", "steel", 0.5, 0.5, mu_r))
        .unwrap();
    w
}

fn plate(w: &mut World) {
    w.add_wall(
        "plate",
        WallShape::Plane {
            point: Vec3::zeros(),
            normal: Vec3::z(),
            half_extents: None,
        },
        "steel",
        Motion::fixed(),
    )
    .unwrap();
}

/// An asymmetric three-sphere clump (mass properties from the spheres; overlap-free).
fn asymmetric_clump() -> ClumpModel {
    let s = |c: [f64; 3], r: f64| ClumpSphere {
        center: c,
        radius: r,
        surface: true,
    };
    ClumpModel {
        name: "tri".into(),
        spheres: vec![
            s([0.004, 0.0, 0.0], 0.002),
            s([-0.003, 0.001, 0.0], 0.0025),
            s([0.0, -0.003, 0.001], 0.0015),
        ],
        mass: 1.0e-4,
        principal_inertia: [1.0e-9, 2.1e-9, 2.9e-9],
    }
}

/// The force and torque the world applies for a prescribed overlap and velocity equal Eq 4-7
/// evaluated by hand, to 1e-12 relative.
#[test]
fn world_force_equals_formula() {
    let opts = ContactOptions {
        rolling: RollingOptions {
            model: RollingModel::None,
            ..RollingOptions::default()
        },
        ..ContactOptions::default()
    };
    let dt = 1e-6;
    let mut w = world_with(dt, opts, 0.0);
    let r = 0.003;
    let st = w
        .add_seed_type("s", ClumpModel::single_sphere(r, 1390.0), "peanut")
        .unwrap();
    let delta = 2.0e-5;
    let q = UnitQuaternion::identity();
    let (va, vb) = (Vec3::new(0.01, 0.02, -0.05), Vec3::new(-0.01, 0.0, 0.03));
    let (wa, wb) = (Vec3::new(1.0, -2.0, 0.5), Vec3::new(0.0, 3.0, 0.0));
    w.add_seed(st, Vec3::new(0.0, 0.0, r - 0.5 * delta), q, va, wa)
        .unwrap();
    w.add_seed(st, Vec3::new(0.0, 0.0, -r + 0.5 * delta), q, vb, wb)
        .unwrap();
    w.gravity = Vec3::zeros();
    w.rebuild_lists();
    sim::compute_forces(&mut w).unwrap();
    // by hand
    let m = w.bodies.mass[0];
    let peanut = Material::peanut();
    let e_star = 1.0 / (2.0 * (1.0 - 0.16) / peanut.youngs());
    let g_star = 1.0 / (2.0 * 2.0 * (2.0 - 0.4) * 1.4 / peanut.youngs());
    let (r_star, m_star) = (r / 2.0, m / 2.0);
    let n = Vec3::z();
    let arm_a = Vec3::new(0.0, 0.0, -(r - 0.5 * delta));
    let arm_b = -arm_a;
    let v_rel = (va + wa.cross(&arm_a)) - (vb + wb.cross(&arm_b));
    let v_n = v_rel.dot(&n);
    let v_t = v_rel - n * v_n;
    let beta = clumpdem::contact::law::damping_for_restitution_clamped(0.6);
    let s_n = 2.0 * e_star * (r_star * delta).sqrt();
    let s_t = 8.0 * g_star * (r_star * delta).sqrt();
    let f_n = 4.0 / 3.0 * e_star * r_star.sqrt() * delta.powf(1.5)
        - 2.0 * (5.0f64 / 6.0).sqrt() * beta * (s_n * m_star).sqrt() * v_n;
    let f_t =
        -(v_t * dt) * s_t - v_t * (2.0 * (5.0f64 / 6.0).sqrt() * beta * (s_t * m_star).sqrt());
    assert!(f_t.norm() < 0.5 * f_n, "stays below the Coulomb limit");
    let f = n * f_n + f_t;
    let rel = |a: Vec3, b: Vec3| (a - b).norm() / b.norm();
    assert!(
        rel(w.bodies.force[0], f) < 1e-12,
        "{} vs {}",
        w.bodies.force[0],
        f
    );
    assert!(rel(w.bodies.force[1], -f) < 1e-12);
    assert!(rel(w.bodies.torque[0], arm_a.cross(&f)) < 1e-12);
    assert!(rel(w.bodies.torque[1], -arm_b.cross(&f)) < 1e-12);
}

/// A sphere rolling on a plate under the constant-torque law (lever arm R) decelerates at
/// 5/7 mu_r g (2 %).
#[test]
fn rolling_sphere_decelerates_at_five_sevenths_mu_r_g() {
    let mu_r = 0.1;
    let opts = ContactOptions {
        rolling: RollingOptions {
            model: RollingModel::ConstantTorque,
            lever: LeverArm::SphereRadius,
            direction: SpinDirection::Relative,
            viscous_ratio: 0.3,
        },
        ..ContactOptions::default()
    };
    let dt = 2e-6;
    let mut w = world_with(dt, opts, mu_r);
    plate(&mut w);
    let r = 0.005;
    let st = w
        .add_seed_type("s", ClumpModel::single_sphere(r, 1390.0), "peanut")
        .unwrap();
    let m = w.seed_types[st].clump.mass;
    // start at the static overlap so the bounce is small
    let e_star = 1.0
        / ((1.0 - 0.16) / Material::peanut().youngs() + (1.0 - 0.09) / Material::steel().youngs());
    let d_eq = (m * 9.81 / (4.0 / 3.0 * e_star * r.sqrt())).powf(2.0 / 3.0);
    let v0 = 0.5;
    w.add_seed(
        st,
        Vec3::new(0.0, 0.0, r - d_eq),
        UnitQuaternion::identity(),
        Vec3::new(v0, 0.0, 0.0),
        Vec3::new(0.0, v0 / r, 0.0),
    )
    .unwrap();
    let mut samples = vec![];
    while w.time < 0.25 {
        sim::step(&mut w, &mut []).unwrap();
        if w.steps % 500 == 0 && w.time > 0.05 {
            samples.push((w.time, w.bodies.vel[0].x));
        }
    }
    // least-squares slope of v(t)
    let n = samples.len() as f64;
    let (st_, sv) = samples
        .iter()
        .fold((0.0, 0.0), |a, s| (a.0 + s.0, a.1 + s.1));
    let (mt, mv) = (st_ / n, sv / n);
    let slope = samples.iter().map(|s| (s.0 - mt) * (s.1 - mv)).sum::<f64>()
        / samples.iter().map(|s| (s.0 - mt).powi(2)).sum::<f64>();
    let expected = 5.0 / 7.0 * mu_r * 9.81;
    assert!(
        ((-slope) - expected).abs() / expected < 0.02,
        "deceleration {} vs {}",
        -slope,
        expected
    );
}

/// A torque-free asymmetric clump conserves angular momentum (1e-9 relative) and kinetic
/// energy (1e-6) over 1e5 steps.
#[test]
fn torque_free_clump_conserves_momentum_and_energy() {
    let mut w = world_with(1e-5, ContactOptions::default(), 0.0);
    w.gravity = Vec3::zeros();
    let st = w
        .add_seed_type("tri", asymmetric_clump(), "peanut")
        .unwrap();
    let q = UnitQuaternion::from_euler_angles(0.3, -0.7, 1.1);
    w.add_seed(
        st,
        Vec3::zeros(),
        q,
        Vec3::new(0.01, 0.0, 0.0),
        Vec3::new(3.0, 10.0, -2.0),
    )
    .unwrap();
    let l0 = w.bodies.ang_mom[0];
    let e0 = w.kinetic_energy();
    for _ in 0..100_000 {
        sim::step(&mut w, &mut []).unwrap();
    }
    let l1 = w.bodies.ang_mom[0];
    assert!(
        (l1 - l0).norm() / l0.norm() < 1e-9,
        "L drift {}",
        (l1 - l0).norm() / l0.norm()
    );
    let e1 = w.kinetic_energy();
    assert!(((e1 - e0) / e0).abs() < 1e-6, "KE drift {}", (e1 - e0) / e0);
    // and it really tumbled: the body axes moved
    assert!(w.bodies.q[0].angle_to(&q) > 0.1);
}

/// The tri clump placed just above the plate and left to settle for 0.3 s.
fn resting_tri(options: ContactOptions) -> World {
    let mut w = world_with(5e-6, options, 0.3);
    plate(&mut w);
    let st = w
        .add_seed_type("tri", asymmetric_clump(), "peanut")
        .unwrap();
    let q = UnitQuaternion::from_euler_angles(0.05, 0.02, 0.4);
    w.add_seed(
        st,
        Vec3::new(0.0, 0.0, 0.0035),
        q,
        Vec3::zeros(),
        Vec3::zeros(),
    )
    .unwrap();
    while w.time < 0.3 {
        sim::step(&mut w, &mut []).unwrap();
    }
    w
}

/// A clump at rest on a plate stays at rest: no creep under constant-torque rolling resistance.
#[test]
fn clump_at_rest_on_plate_does_not_creep() {
    let mut w = resting_tri(ContactOptions::default());
    let p0 = w.bodies.pos[0];
    let q0 = w.bodies.q[0];
    while w.time < 0.6 {
        sim::step(&mut w, &mut []).unwrap();
    }
    let moved = (w.bodies.pos[0] - p0).norm();
    let turned = w.bodies.q[0].angle_to(&q0);
    assert!(moved < 1e-8, "crept {moved} m");
    assert!(turned < 1e-6, "turned {turned} rad");
    assert!(
        w.bodies.vel[0].norm() < 1e-5,
        "speed {}",
        w.bodies.vel[0].norm()
    );
}

/// Pour a few clumps into a box; return their final positions.
fn pour(rebuild_every_step: bool, rolling: RollingModel) -> Vec<Vec3> {
    let opts = ContactOptions {
        rolling: RollingOptions {
            model: rolling,
            ..RollingOptions::default()
        },
        ..ContactOptions::default()
    };
    let mut w = world_with(5e-6, opts, 0.2);
    w.contacts.rebuild_every_step = rebuild_every_step;
    plate(&mut w);
    w.add_wall(
        "tube",
        WallShape::CylinderInner {
            base: Vec3::zeros(),
            axis: Vec3::z(),
            radius: 0.015,
            height: 0.1,
        },
        "steel",
        Motion::fixed(),
    )
    .unwrap();
    let st = w
        .add_seed_type("tri", asymmetric_clump(), "peanut")
        .unwrap();
    let cfg = FactoryConfig {
        region: Region::Cylinder {
            base: [0.0, 0.0, 0.01],
            radius: 0.008,
            height: 0.03,
        },
        rate: 2000.0,
        total: 20,
        velocity: [0.0, 0.0, -0.5],
        start: 0.0,
        attempts: 20,
    };
    let mut f = [Factory::new(cfg, st, 7).unwrap()];
    for _ in 0..12_000 {
        sim::step(&mut w, &mut f).unwrap();
    }
    assert_eq!(w.seed_count(), 20);
    w.bodies.pos.clone()
}

/// The Verlet list misses nothing: the same run with a rebuild every step gives the same
/// trajectory (1e-12 m), for both rolling models.
#[test]
fn verlet_list_matches_rebuild_every_step() {
    for model in [RollingModel::ConstantTorque, RollingModel::ElasticPlastic] {
        let a = pour(false, model);
        let b = pour(true, model);
        let diff = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (x - y).norm())
            .fold(0.0, f64::max);
        assert!(diff < 1e-12, "{model:?}: trajectories differ by {diff} m");
    }
}

/// Same seed, same result.
#[test]
fn same_seed_same_result() {
    assert_eq!(
        pour(false, RollingModel::ConstantTorque),
        pour(false, RollingModel::ConstantTorque)
    );
}

/// An unclamped law is available and documented to pull at the end of a damped contact.
#[test]
fn attractive_option_is_selectable() {
    let opts = ContactOptions {
        attractive: AttractiveForce::Allow,
        ..ContactOptions::default()
    };
    let w = world_with(1e-6, opts, 0.0);
    assert!(!w.coefficients(0, 0).clamp_attractive);
}

/// Same result on 1 and 2 threads: the contact loop is parallel but its sums are in a fixed order.
#[test]
fn same_result_on_one_and_two_threads() {
    let on = |n: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| pour(false, RollingModel::ConstantTorque))
    };
    assert_eq!(on(1), on(2));
}

/// A run that blows up stops with the step, the body and the cause.
#[test]
fn blow_up_names_step_body_and_cause() {
    let opts = ContactOptions {
        max_overlap_fraction: 0.25,
        ..ContactOptions::default()
    };
    let mut w = world_with(2e-4, opts, 0.0); // far above the stable step of this contact
    w.gravity = Vec3::zeros();
    plate(&mut w);
    let st = w
        .add_seed_type("s", ClumpModel::single_sphere(0.002, 1390.0), "peanut")
        .unwrap();
    w.add_seed(
        st,
        Vec3::new(0.0, 0.0, 0.0025),
        UnitQuaternion::identity(),
        Vec3::new(0.0, 0.0, -20.0),
        Vec3::zeros(),
    )
    .unwrap();
    let err = (0..100)
        .find_map(|_| sim::step(&mut w, &mut []).err())
        .expect("must stop");
    let s = err.to_string();
    assert!(
        s.contains("step") && s.contains("body 0") && s.contains("overlap"),
        "{s}"
    );
}

/// A world with sleeping on (calm below 1 mm/s for 10 ms) and one tri clump resting on the
/// plate after 0.3 s.
fn resting_with_sleep() -> World {
    let opts = ContactOptions {
        sleep: SleepOptions {
            speed: 1e-3,
            calm_time: 0.01,
        },
        ..ContactOptions::default()
    };
    resting_tri(opts)
}

/// A seed at rest falls asleep, stays exactly where it is, and its contacts keep carrying its
/// weight (the plate's load equals m g to 0.1 %).
#[test]
fn seed_at_rest_sleeps_and_keeps_its_weight_on_the_plate() {
    let mut w = resting_with_sleep();
    assert!(w.bodies.asleep[0], "asleep after 0.3 s at rest");
    let (p0, q0) = (w.bodies.pos[0], w.bodies.q[0]);
    for _ in 0..2000 {
        sim::step(&mut w, &mut []).unwrap();
    }
    assert_eq!(w.bodies.pos[0], p0);
    assert_eq!(w.bodies.q[0], q0);
    let weight = w.bodies.mass[0] * 9.81;
    let load = -w.walls.force(WallId(0)).z;
    assert!(
        (load - weight).abs() < 1e-3 * weight,
        "load {load} N, weight {weight} N"
    );
}

/// A sleeping seed struck by a falling one wakes and moves.
#[test]
fn sleeping_seed_wakes_when_struck() {
    let mut w = resting_with_sleep();
    assert!(w.bodies.asleep[0]);
    let p0 = w.bodies.pos[0];
    let q = UnitQuaternion::identity();
    w.add_seed(
        0,
        Vec3::new(0.001, 0.0, 0.012),
        q,
        Vec3::new(0.0, 0.0, -0.5),
        Vec3::zeros(),
    )
    .unwrap();
    let mut woke = false;
    while w.time < 0.33 {
        sim::step(&mut w, &mut []).unwrap();
        woke |= !w.bodies.asleep[0];
    }
    assert!(woke, "the struck seed never woke");
    assert!(
        (w.bodies.pos[0] - p0).norm() > 1e-7,
        "the struck seed did not move"
    );
}

/// A moving wall wakes the seed it carries: a plate rising at 10 mm/s for 50 ms lifts the seed
/// by 0.5 mm (1 %).
#[test]
fn moving_wall_wakes_the_seed_it_carries() {
    let mut w = resting_with_sleep();
    assert!(w.bodies.asleep[0]);
    let z0 = w.bodies.pos[0].z;
    let t0 = w.time;
    w.walls
        .set_motion(
            WallId(0),
            Motion::translate([0.0, 0.0, 0.01], t0, t0 + 0.05),
        )
        .unwrap();
    while w.time < t0 + 0.1 {
        sim::step(&mut w, &mut []).unwrap();
    }
    let rise = w.bodies.pos[0].z - z0;
    assert!((rise - 5e-4).abs() < 5e-6, "rose {rise} m");
}

/// Sleeping off is the default, and a bad speed is refused naming the field.
#[test]
fn sleep_is_off_by_default_and_checked() {
    assert_eq!(ContactOptions::default().sleep.speed, 0.0);
    let bad = ContactOptions {
        sleep: SleepOptions {
            speed: -1.0,
            calm_time: 0.01,
        },
        ..ContactOptions::default()
    };
    let err = World::new(1e-5, 1e-4, bad).err().unwrap().to_string();
    assert!(err.contains("sleep.speed"), "{err}");
}
