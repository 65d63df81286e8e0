//! The embedding API's bad-input errors (meshes that fail to load, parts placed in or moving
//! through a wall, sensors and factories outside the domain), domain removal, the STL round
//! trip and the ISO 7256-1 indices on known spacings.

mod common;

use clumpdem::api::{
    box_triangles, ClumpModel, Domain, FactoryConfig, MeshOptions, Motion, Region, SensorShape,
    Simulation, SimulationConfig, WallShape,
};
use clumpdem::experiments::seeder::iso_indices;
use clumpdem::Vec3;
use nalgebra::UnitQuaternion;

fn sim() -> Simulation {
    common::peanut_steel_simulation(SimulationConfig {
        domain: Domain::new([-0.1, -0.1, -0.1], [0.1, 0.1, 0.1]),
        time_step: 5e-5,
        skin: 1e-3,
        ..SimulationConfig::default()
    })
}

fn floor(s: &mut Simulation) {
    s.add_wall(
        "floor",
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

fn tmp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("clumpdem-api-{}-{name}", std::process::id()))
}

fn err<T>(r: clumpdem::Result<T>) -> String {
    match r {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn meshes_that_fail_to_load_are_named() {
    let mut s = sim();
    let bad = tmp("bad.stl");
    std::fs::write(&bad, [0xffu8, 0xfe, 0x00, 0x01, 0x02]).unwrap();
    let e = err(s.add_part_stl(
        "lid",
        &bad,
        &MeshOptions::default(),
        "steel",
        Motion::fixed(),
    ));
    assert!(
        e.contains("part `lid`") && e.contains("not a valid STL"),
        "{e}"
    );
    let empty = tmp("empty.stl");
    std::fs::write(&empty, "solid nothing\nendsolid nothing\n").unwrap();
    let e = err(s.add_part_stl(
        "lid",
        &empty,
        &MeshOptions::default(),
        "steel",
        Motion::fixed(),
    ));
    assert!(e.contains("no triangles"), "{e}");
    let e = err(s.add_part_stl(
        "lid",
        tmp("missing.stl"),
        &MeshOptions::default(),
        "steel",
        Motion::fixed(),
    ));
    assert!(e.contains("missing.stl"), "{e}");
    // an open box (one face missing) where a closed one is required
    let mut open = box_triangles(Vec3::repeat(0.01), Vec3::repeat(0.02));
    open.truncate(10);
    let e = err(s.add_part_triangles(
        "cup",
        &open,
        &MeshOptions::default().closed(),
        "steel",
        Motion::fixed(),
    ));
    assert!(e.contains("not closed") && e.contains("4 edges"), "{e}");
    for p in [bad, empty] {
        let _ = std::fs::remove_file(p);
    }
}

#[test]
fn stl_round_trip_keeps_a_closed_mesh_closed() {
    let mut s = sim();
    let tris: Vec<[Vec3; 3]> = box_triangles(Vec3::repeat(10.0), Vec3::repeat(20.0));
    let path = tmp("box.stl");
    std::fs::write(&path, clumpdem::world::stl::stl_bytes("box", &tris)).unwrap();
    let id = s
        .add_part_stl(
            "box",
            &path,
            &MeshOptions::millimetres().closed(),
            "steel",
            Motion::fixed(),
        )
        .unwrap();
    assert_eq!(s.part_id("box"), Some(id));
    let _ = std::fs::remove_file(path);
}

#[test]
fn part_placed_in_a_wall_or_moving_through_it_is_refused() {
    let mut s = sim();
    floor(&mut s);
    let crossing = box_triangles(Vec3::new(0.0, 0.0, -0.01), Vec3::new(0.02, 0.02, 0.01));
    let spin = Motion::rotate_rpm([0.0, 0.0, 1.0], [0.0; 3], 30.0, 0.0);
    let e = err(s.add_part_triangles("paddle", &crossing, &MeshOptions::default(), "steel", spin));
    assert!(e.contains("`paddle` intersects `floor`"), "{e}");
    // a fixed part may touch a fixed wall (assemblies), a moving one may not
    s.add_part_triangles(
        "stop",
        &crossing,
        &MeshOptions::default(),
        "steel",
        Motion::fixed(),
    )
    .unwrap();
    // a blade clear of the floor at t = 0 that turns about a horizontal axis into it
    let blade = box_triangles(
        Vec3::new(-0.005, -0.05, 0.03),
        Vec3::new(0.005, -0.03, 0.032),
    );
    s.add_part_triangles(
        "blade",
        &blade,
        &MeshOptions::default(),
        "steel",
        Motion::rotate_rpm([1.0, 0.0, 0.0], [0.0, 0.0, 0.031], 60.0, 0.0),
    )
    .unwrap();
    let e = err(s.check_motion(1.0, 32));
    assert!(e.contains("part `blade` moves through"), "{e}");
}

#[test]
fn sensors_and_factories_outside_the_domain_are_refused() {
    let mut s = sim();
    let st = s
        .add_seed_type("ball", ClumpModel::single_sphere(0.004, 1390.0), "peanut")
        .unwrap();
    let e = err(s.add_sensor(
        "gate",
        SensorShape::Plane {
            point: [0.0, 0.0, -0.2],
            normal: [0.0, 0.0, 1.0],
            radius: None,
        },
    ));
    assert!(
        e.contains("sensors.gate") && e.contains("outside the domain"),
        "{e}"
    );
    let e = err(s.add_sensor(
        "bin",
        SensorShape::Box {
            min: [0.05, 0.0, 0.0],
            max: [0.15, 0.01, 0.01],
        },
    ));
    assert!(e.contains("outside the domain"), "{e}");
    let e = err(s.add_factory(
        st,
        FactoryConfig {
            region: Region::Cylinder {
                base: [0.0, 0.0, 0.05],
                radius: 0.02,
                height: 0.08,
            },
            rate: 10.0,
            total: 1,
            velocity: [0.0; 3],
            start: 0.0,
            attempts: 5,
        },
        1,
    ));
    assert!(
        e.contains("factories[0].region") && e.contains("outside the domain"),
        "{e}"
    );
    let e = err(s.add_seed(
        st,
        Vec3::new(0.0, 0.0, 0.5),
        UnitQuaternion::identity(),
        Vec3::zeros(),
    ));
    assert!(e.contains("outside the domain"), "{e}");
}

#[test]
fn seeds_leaving_the_domain_are_removed_and_reported() {
    let mut s = sim();
    let st = s
        .add_seed_type("ball", ClumpModel::single_sphere(0.004, 1390.0), "peanut")
        .unwrap();
    let id = s
        .add_seed(
            st,
            Vec3::new(0.0, 0.0, -0.09),
            UnitQuaternion::identity(),
            Vec3::new(0.0, 0.0, -1.0),
        )
        .unwrap();
    s.run_for(0.02).unwrap();
    assert_eq!(s.seed_count(), 0);
    assert!(s.seed(id).is_none());
    let left = s.left_domain();
    assert_eq!(left.len(), 1);
    assert_eq!(left[0].seed, id);
    assert!(left[0].position[2] < -0.1 && left[0].time > 0.0);
}

#[test]
fn iso_indices_of_known_spacings() {
    // nominal 0.1 m: 2 multiples (0.03, 0.05), 6 singles, 2 misses (0.2, 0.16)
    let x = [0.03, 0.05, 0.09, 0.1, 0.11, 0.1, 0.09, 0.11, 0.2, 0.16];
    let i = iso_indices(&x, 0.1);
    assert_eq!(i.spacings, 10);
    assert!((i.multiple - 20.0).abs() < 1e-12);
    assert!((i.quality_of_feed - 60.0).abs() < 1e-12);
    assert!((i.miss - 20.0).abs() < 1e-12);
    // singles 0.09, 0.1, 0.11, 0.1, 0.09, 0.11: mean 0.1, sample SD 0.00894
    let sd = (4.0 * 1e-4 / 5.0f64).sqrt();
    assert!(
        (i.precision - 100.0 * sd / 0.1).abs() < 1e-9,
        "{}",
        i.precision
    );
    assert!((i.cv_singles - 100.0 * sd / 0.1).abs() < 1e-9);
    // the class limits: 0.05 is a multiple, 0.15 a single
    let j = iso_indices(&[0.05, 0.15], 0.1);
    assert!((j.multiple - 50.0).abs() < 1e-12 && (j.quality_of_feed - 50.0).abs() < 1e-12);
}
