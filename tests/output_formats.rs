//! The output formats read back by a small reader of the legacy VTK format written here (not the
//! writer's code): binary frames of seeds and spheres, ASCII frames of walls, the frame files of
//! `VtkWriter`, and the CSV time series.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use clumpdem::clump::{ClumpModel, ClumpSphere};
use clumpdem::material::{Interaction, Material};
use clumpdem::output::{
    vtk_bodies, vtk_spheres, vtk_walls, SeriesRow, TimeSeries, VtkWriter, SERIES_COLUMNS,
};
use clumpdem::world::{BodyId, ContactOptions, Motion, WallShape, World};
use clumpdem::Vec3;
use nalgebra::UnitQuaternion;

/// One data array of a legacy VTK file.
#[derive(Debug, Clone, PartialEq)]
struct Field {
    /// `SCALARS` or `VECTORS`.
    kind: String,
    /// Name of the array.
    name: String,
    /// Value type as written (`float`, `double`, `int`).
    ty: String,
    /// Components per point.
    comps: usize,
    /// The values, point after point.
    values: Vec<f64>,
}

/// A legacy VTK polydata file as this reader sees it.
#[derive(Debug, Default)]
struct Vtk {
    /// The four header lines: version, title, `BINARY` or `ASCII`, `DATASET ...`.
    header: [String; 4],
    /// Every keyword line in order (from `POINTS` on), as written.
    keywords: Vec<String>,
    /// Value type of the points.
    points_type: String,
    /// The points.
    points: Vec<[f64; 3]>,
    /// `VERTICES` or `POLYGONS`.
    cell_kind: String,
    /// The cells: point indices of each.
    cells: Vec<Vec<i64>>,
    /// `POINT_DATA n`, if present.
    point_data: Option<usize>,
    /// The data arrays, in file order.
    fields: Vec<Field>,
}

impl Vtk {
    /// The data array called `name`.
    fn field(&self, name: &str) -> &Field {
        self.fields
            .iter()
            .find(|f| f.name == name)
            .unwrap_or_else(|| panic!("no array {name}: {:?}", self.keywords))
    }
}

/// A cursor over the bytes of a file.
struct Cursor<'a> {
    bytes: &'a [u8],
    at: usize,
    binary: bool,
}

impl Cursor<'_> {
    /// The next line, without its newline (the header: no whitespace skipped).
    fn raw_line(&mut self) -> String {
        let rest = &self.bytes[self.at..];
        let end = rest
            .iter()
            .position(|&b| b == b'\n')
            .expect("a line ends in a newline");
        self.at += end + 1;
        String::from_utf8(rest[..end].to_vec()).expect("keyword lines are text")
    }

    /// The next keyword line after any whitespace, or `None` at the end.
    fn line(&mut self) -> Option<String> {
        while self.at < self.bytes.len() && self.bytes[self.at].is_ascii_whitespace() {
            self.at += 1;
        }
        (self.at < self.bytes.len()).then(|| self.raw_line())
    }

    /// `n` values of type `ty`: big-endian in a binary file, words in an ASCII one.
    fn values(&mut self, n: usize, ty: &str) -> Vec<f64> {
        if !self.binary {
            let mut out = Vec::with_capacity(n);
            while out.len() < n {
                let line = self.line().expect("more values");
                out.extend(line.split_whitespace().map(|w| {
                    w.parse::<f64>()
                        .unwrap_or_else(|_| panic!("not a number: {w}"))
                }));
            }
            assert_eq!(out.len(), n, "values spill over a line");
            return out;
        }
        let size = match ty {
            "float" | "int" => 4,
            "double" => 8,
            t => panic!("value type {t}"),
        };
        let end = self.at + n * size;
        assert!(end <= self.bytes.len(), "file ends inside a binary block");
        let block = &self.bytes[self.at..end];
        self.at = end;
        block
            .chunks_exact(size)
            .map(|c| match ty {
                "float" => f32::from_be_bytes(c.try_into().unwrap()) as f64,
                "int" => i32::from_be_bytes(c.try_into().unwrap()) as f64,
                _ => f64::from_be_bytes(c.try_into().unwrap()),
            })
            .collect()
    }
}

/// Parse a legacy VTK polydata file (binary or ASCII); panics naming what is malformed.
fn read_vtk(bytes: &[u8]) -> Vtk {
    let mut c = Cursor {
        bytes,
        at: 0,
        binary: false,
    };
    let mut v = Vtk {
        header: std::array::from_fn(|_| c.raw_line()),
        ..Vtk::default()
    };
    assert!(
        v.header[0].starts_with("# vtk DataFile Version "),
        "{:?}",
        v.header
    );
    c.binary = match v.header[2].as_str() {
        "BINARY" => true,
        "ASCII" => false,
        f => panic!("format {f}"),
    };
    assert_eq!(v.header[3], "DATASET POLYDATA");
    while let Some(line) = c.line() {
        v.keywords.push(line.clone());
        let w: Vec<&str> = line.split_whitespace().collect();
        let count = |k: usize| -> usize { w[k].parse().expect("a count") };
        match w[0] {
            "POINTS" => {
                v.points_type = w[2].to_string();
                let xs = c.values(3 * count(1), w[2]);
                v.points = xs.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
            }
            "VERTICES" | "POLYGONS" => {
                v.cell_kind = w[0].to_string();
                let (cells, size) = (count(1), count(2));
                let ints = c.values(size, "int");
                let mut k = 0;
                for _ in 0..cells {
                    let len = ints[k] as usize;
                    v.cells
                        .push(ints[k + 1..k + 1 + len].iter().map(|x| *x as i64).collect());
                    k += 1 + len;
                }
                assert_eq!(k, size, "cell list size");
            }
            "POINT_DATA" => v.point_data = Some(count(1)),
            "SCALARS" | "VECTORS" => {
                let n = v.point_data.expect("POINT_DATA before the arrays");
                let comps = match w[0] {
                    "SCALARS" => {
                        let comps = w.get(3).map_or(1, |s| s.parse().unwrap());
                        let table = c.line().unwrap();
                        assert_eq!(table, "LOOKUP_TABLE default");
                        v.keywords.push(table);
                        comps
                    }
                    _ => 3,
                };
                let values = c.values(n * comps, w[2]);
                v.fields.push(Field {
                    kind: w[0].into(),
                    name: w[1].into(),
                    ty: w[2].into(),
                    comps,
                    values,
                });
            }
            k => panic!("unknown keyword {k}"),
        }
    }
    v
}

/// A clump of two spheres with centres and radii that f32 holds exactly.
fn dumbbell() -> ClumpModel {
    let s = |x: f64, r: f64| ClumpSphere {
        center: [x, 0.0, 0.0],
        radius: r,
        surface: true,
    };
    ClumpModel {
        name: "dumbbell".into(),
        spheres: vec![s(-0.001953125, 0.0009765625), s(0.001953125, 0.00048828125)],
        mass: 1.0e-5,
        principal_inertia: [1.0e-11, 2.0e-11, 2.0e-11],
    }
}

/// A world with a square plate and one seed type; seeds are added by the tests.
fn world() -> World {
    let mut w = World::new(1e-5, 1e-4, ContactOptions::default()).unwrap();
    w.add_material(Material::peanut()).unwrap();
    w.add_material(Material::steel()).unwrap();
    w.set_interaction(Interaction::peanut_peanut()).unwrap();
    w.set_interaction(Interaction::peanut_steel()).unwrap();
    w.add_wall(
        "plate",
        WallShape::Plane {
            point: Vec3::new(0.0, 0.0, -0.25),
            normal: Vec3::z(),
            half_extents: Some([0.5, 0.25]),
        },
        "steel",
        Motion::fixed(),
    )
    .unwrap();
    w.add_seed_type("seed", dumbbell(), "peanut").unwrap();
    w
}

/// Seeds with exactly representable state, unrotated: the reference file's world.
fn reference_world() -> World {
    let mut w = world();
    let q = UnitQuaternion::identity();
    let seeds = [
        ([0.5, -0.25, 0.125], [1.0, 0.0, -2.0], [0.0, 3.0, 0.0]),
        ([-0.0625, 0.75, 1.5], [0.0, 0.5, 0.0], [-1.0, 0.0, 0.25]),
    ];
    for (p, v, o) in seeds {
        w.add_seed(0, p.into(), q, v.into(), o.into()).unwrap();
    }
    w
}

/// Seeds with general orientations and state, one removed (ids skip it).
fn general_world() -> World {
    let mut w = world();
    for k in 0..5 {
        let t = k as f64;
        let q = UnitQuaternion::from_euler_angles(0.3 * t, -0.7 + 0.2 * t, 1.1 * t);
        let p = Vec3::new(0.01 * t, -0.02 * t + 0.003, 0.1 + 0.017 * t);
        let v = Vec3::new(0.1 * t - 0.2, 0.3, -0.05 * t);
        let o = Vec3::new(2.0 - t, 0.5 * t, 1.0);
        w.add_seed(0, p, q, v, o).unwrap();
    }
    w.remove_seed(BodyId(2));
    w
}

fn f32_of(x: f64) -> f64 {
    x as f32 as f64
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("clumpdem-output-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn reference_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bodies_reference.vtk")
}

/// The seeds' file carries each seed's centre, id, velocity, angular velocity and body axes,
/// in f32 exactly as the world holds them (rounded once), one vertex per point.
#[test]
fn bodies_frame_round_trips() {
    let w = general_world();
    let v = read_vtk(&vtk_bodies(&w));
    let ids: Vec<usize> = w.alive_seeds().map(|i| i.index()).collect();
    assert_eq!(ids, [0, 1, 3, 4]);
    assert_eq!(v.header[1], "clumpdem bodies t=0");
    assert_eq!(v.points_type, "float");
    assert_eq!(v.cell_kind, "VERTICES");
    assert_eq!(v.cells, (0..4).map(|k| vec![k]).collect::<Vec<_>>());
    assert_eq!(v.point_data, Some(4));
    let names: Vec<(&str, &str)> = v
        .fields
        .iter()
        .map(|f| (f.kind.as_str(), f.name.as_str()))
        .collect();
    assert_eq!(
        names,
        [
            ("SCALARS", "body_id"),
            ("VECTORS", "velocity"),
            ("VECTORS", "angular_velocity"),
            ("VECTORS", "axis_x"),
            ("VECTORS", "axis_y"),
            ("VECTORS", "axis_z"),
            ("SCALARS", "seed_type"),
            ("VECTORS", "contact_force"),
        ]
    );
    assert_eq!(v.field("body_id").ty, "int");
    assert_eq!(v.field("seed_type").values, [0.0; 4]);
    let b = &w.bodies;
    let vec3 = |name: &str, k: usize| -> [f64; 3] {
        let f = v.field(name);
        assert_eq!((f.comps, f.values.len()), (3, 12), "{name}");
        [0, 1, 2].map(|j| f.values[3 * k + j])
    };
    for (k, &i) in ids.iter().enumerate() {
        assert_eq!(
            v.points[k],
            <[f64; 3]>::from(b.pos[i].map(f32_of)),
            "seed {i}"
        );
        assert_eq!(v.field("body_id").values[k], i as f64);
        assert_eq!(vec3("velocity", k), <[f64; 3]>::from(b.vel[i].map(f32_of)));
        assert_eq!(
            vec3("angular_velocity", k),
            <[f64; 3]>::from(b.omega[i].map(f32_of))
        );
        for (c, axis) in ["axis_x", "axis_y", "axis_z"].iter().enumerate() {
            let want: [f64; 3] = b.rot[i].column(c).into_owned().map(f32_of).into();
            assert_eq!(vec3(axis, k), want, "seed {i} {axis}");
        }
        assert_eq!(
            vec3("contact_force", k),
            <[f64; 3]>::from(b.force[i].map(f32_of))
        );
    }
}

/// The spheres' file has one point per surface sphere of every seed (world position), with its
/// radius, its seed's id and type, the velocity of the seed at the sphere's centre and the
/// seed's angular velocity.
#[test]
fn spheres_frame_round_trips() {
    let w = general_world();
    let v = read_vtk(&vtk_spheres(&w));
    assert!(v.header[1].starts_with("clumpdem spheres t="));
    let mut k = 0;
    for id in w.alive_seeds() {
        let i = id.index();
        let (p, vel, om) = (w.bodies.pos[i], w.bodies.vel[i], w.bodies.omega[i]);
        for (x, r) in w.seed_spheres(id) {
            assert_eq!(v.points[k], <[f64; 3]>::from(x.map(f32_of)));
            assert_eq!(v.field("radius").values[k], f32_of(r));
            assert_eq!(v.field("body_id").values[k], i as f64);
            let u = vel + om.cross(&(x - p));
            let got = &v.field("velocity").values[3 * k..3 * k + 3];
            assert_eq!(got, u.map(f32_of).as_slice());
            let spin = &v.field("angular_velocity").values[3 * k..3 * k + 3];
            assert_eq!(spin, om.map(f32_of).as_slice());
            assert_eq!(v.field("seed_type").values[k], 0.0);
            k += 1;
        }
    }
    assert_eq!(k, 8, "4 seeds of 2 spheres");
    assert_eq!(v.points.len(), 8);
    assert_eq!(v.cells.len(), 8);
    // the radii are the clump's, to f32
    let radii: BTreeMap<u64, usize> =
        v.field("radius")
            .values
            .iter()
            .fold(BTreeMap::new(), |mut m, r| {
                *m.entry(r.to_bits()).or_default() += 1;
                m
            });
    assert_eq!(
        radii,
        BTreeMap::from([
            (0.0009765625f64.to_bits(), 4),
            (0.00048828125f64.to_bits(), 4)
        ])
    );
}

/// The walls' file is ASCII with double points: a square plate is two triangles over its
/// corners, exactly (the numbers print in full).
#[test]
fn walls_frame_round_trips() {
    let w = world();
    let v = read_vtk(vtk_walls(&w, 0.2).as_bytes());
    assert_eq!(v.header[2], "ASCII");
    assert_eq!(v.points_type, "double");
    assert_eq!(v.cell_kind, "POLYGONS");
    assert_eq!(v.cells, [vec![0, 1, 2], vec![3, 4, 5]]);
    assert_eq!(v.points.len(), 6);
    let mut corners: Vec<[f64; 3]> = v.points.clone();
    corners.sort_by(|a, b| a.partial_cmp(b).unwrap());
    corners.dedup();
    // a 1.0 m x 0.5 m rectangle (half extents 0.5 and 0.25) centred on the plane's point
    assert_eq!(corners.len(), 4);
    let mut d: Vec<f64> = (0..4)
        .flat_map(|i| (i + 1..4).map(move |j| (i, j)))
        .map(|(i, j)| (Vec3::from(corners[i]) - Vec3::from(corners[j])).norm())
        .collect();
    d.sort_by(f64::total_cmp);
    let want = [0.5, 0.5, 1.0, 1.0, 1.25f64.sqrt(), 1.25f64.sqrt()];
    for (got, want) in d.iter().zip(want) {
        assert!((got - want).abs() < 1e-15, "{corners:?}");
    }
    let centre = corners
        .iter()
        .fold(Vec3::zeros(), |s, c| s + Vec3::from(*c))
        / 4.0;
    assert!((centre - Vec3::new(0.0, 0.0, -0.25)).norm() < 1e-15);
    assert!(corners.iter().all(|c| c[2] == -0.25));
    // the two triangles cover the rectangle: their areas sum to 0.5 m^2
    let area: f64 = v
        .cells
        .iter()
        .map(|c| {
            let p = |k: usize| Vec3::from(v.points[c[k] as usize]);
            0.5 * (p(1) - p(0)).cross(&(p(2) - p(0))).norm()
        })
        .sum();
    assert!((area - 0.5).abs() < 1e-15, "area {area}");
}

/// The checked-in reference frame (two unrotated seeds whose state f32 holds exactly): the
/// writer reproduces it byte for byte, and it reads back to the state it was written from.
#[test]
fn bodies_frame_matches_the_reference_file() {
    let w = reference_world();
    let bytes = vtk_bodies(&w);
    let reference = std::fs::read(reference_path()).unwrap();
    let got = read_vtk(&bytes);
    let want = read_vtk(&reference);
    assert_eq!(got.header, want.header);
    assert_eq!(got.keywords, want.keywords);
    assert_eq!(
        bytes, reference,
        "same header and keywords, different values"
    );
    assert_eq!(
        want.header,
        [
            "# vtk DataFile Version 3.0",
            "clumpdem bodies t=0",
            "BINARY",
            "DATASET POLYDATA"
        ]
        .map(String::from)
    );
    assert_eq!(want.points, [[0.5, -0.25, 0.125], [-0.0625, 0.75, 1.5]]);
    assert_eq!(want.field("body_id").values, [0.0, 1.0]);
    assert_eq!(
        want.field("velocity").values,
        [1.0, 0.0, -2.0, 0.0, 0.5, 0.0]
    );
    assert_eq!(
        want.field("angular_velocity").values,
        [0.0, 3.0, 0.0, -1.0, 0.0, 0.25]
    );
    for (k, axis) in ["axis_x", "axis_y", "axis_z"].iter().enumerate() {
        let mut e = [0.0; 3];
        e[k] = 1.0;
        assert_eq!(want.field(axis).values, [e, e].concat(), "{axis}");
    }
}

/// `VtkWriter` numbers its frames, writes spheres only when asked, and a new writer removes
/// the frames of an earlier run but no other file.
#[test]
fn vtk_writer_numbers_frames_and_clears_old_ones() {
    let dir = tmp("frames");
    let w = general_world();
    let mut out = VtkWriter::new(&dir).unwrap();
    out.write(&w, false).unwrap();
    out.write(&w, true).unwrap();
    let names = |d: &Path| -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    assert_eq!(
        names(&dir),
        [
            "bodies.pvd",
            "bodies.vtk.series",
            "bodies_00000.vtk",
            "bodies_00001.vtk",
            "spheres.pvd",
            "spheres.vtk.series",
            "spheres_00001.vtk",
            "walls.pvd",
            "walls.vtk.series",
            "walls_00000.vtk",
            "walls_00001.vtk"
        ]
    );
    let pvd = std::fs::read_to_string(dir.join("spheres.pvd")).unwrap();
    let sets: Vec<&str> = pvd.lines().filter(|l| l.contains("<DataSet")).collect();
    assert_eq!(sets.len(), 1, "{pvd}");
    assert!(sets[0].contains("file=\"spheres_00001.vtk\"") && sets[0].contains("timestep=\"0e0\""));
    let series: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("bodies.vtk.series")).unwrap())
            .unwrap();
    let files = series["files"].as_array().unwrap();
    assert_eq!(files.len(), 2);
    assert_eq!(files[1]["name"], "bodies_00001.vtk");
    assert_eq!(files[1]["time"].as_f64(), Some(w.time));
    assert_eq!(
        std::fs::read(dir.join("bodies_00001.vtk")).unwrap(),
        vtk_bodies(&w)
    );
    read_vtk(&std::fs::read(dir.join("spheres_00001.vtk")).unwrap());
    read_vtk(&std::fs::read(dir.join("walls_00001.vtk")).unwrap());
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    VtkWriter::new(&dir).unwrap();
    assert_eq!(names(&dir), ["notes.txt"]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The time series: the header is written at creation (a run stopped before its first row
/// leaves a readable file), then one row per push, every number read back exactly.
#[test]
fn time_series_columns_and_values() {
    let dir = tmp("series");
    let path = dir.join("series.csv");
    let series = TimeSeries::create(&path).unwrap();
    let header = "time_s,kinetic_energy_j,contacts,wall_contacts,max_overlap_m,seeds,sleeping,\
                  listed_pairs,blocks_built,steps,wall_s";
    assert_eq!(SERIES_COLUMNS.join(","), header);
    assert_eq!(
        std::fs::read_to_string(&path).unwrap(),
        format!("{header}\n")
    );
    drop(series);
    let mut series = TimeSeries::create(&path).unwrap();
    let rows: Vec<SeriesRow> = (0..3u32)
        .map(|k| SeriesRow {
            time_s: 0.01 * f64::from(k + 1),
            kinetic_energy_j: 1.0 / 3.0 * f64::from(k),
            contacts: 7 * k as usize,
            wall_contacts: 3 + k as usize,
            max_overlap_m: 1.25e-6 * f64::from(k),
            seeds: 450,
            sleeping: k as usize,
            listed_pairs: 1000 + k as usize,
            blocks_built: 12_345_678_901 + u64::from(k),
            steps: 637 * u64::from(k + 1),
            wall_s: 0.1 + f64::from(k),
        })
        .collect();
    for r in &rows {
        series.push(r).unwrap();
    }
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 4, "{text}");
    assert_eq!(lines[0], header);
    for (line, r) in lines[1..].iter().zip(&rows) {
        let c: Vec<&str> = line.split(',').collect();
        assert_eq!(c.len(), 11, "{line}");
        let f = |k: usize| c[k].parse::<f64>().unwrap();
        let u = |k: usize| c[k].parse::<u64>().unwrap();
        assert_eq!(f(0), r.time_s);
        assert_eq!(f(1), r.kinetic_energy_j);
        assert_eq!(u(2), r.contacts as u64);
        assert_eq!(u(3), r.wall_contacts as u64);
        assert_eq!(f(4), r.max_overlap_m);
        assert_eq!(u(5), r.seeds as u64);
        assert_eq!(u(6), r.sleeping as u64);
        assert_eq!(u(7), r.listed_pairs as u64);
        assert_eq!(u(8), r.blocks_built);
        assert_eq!(u(9), r.steps);
        assert_eq!(f(10), r.wall_s);
    }
    let _ = std::fs::remove_dir_all(&dir);
}
