//! Output: legacy VTK frames that ParaView opens (spheres with body id, radius, velocity; walls
//! as triangulated surfaces) and a CSV time series.

use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::world::{WallShape, World};
use crate::Vec3;

/// Write `bytes` to `path` atomically (a temporary file of this process, then a rename):
/// nothing half-written, even with another process writing the same file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    crate::clump::io::write_atomic(path, bytes)
}

/// Legacy-VTK binary writer (big-endian, as the format requires).
struct VtkBinary {
    bytes: Vec<u8>,
}

impl VtkBinary {
    fn new(title: &str, points: &[Vec3]) -> Self {
        let mut v = VtkBinary { bytes: Vec::new() };
        v.text(&format!(
            "# vtk DataFile Version 3.0\n{title}\nBINARY\nDATASET POLYDATA\nPOINTS {} float\n",
            points.len()
        ));
        v.vectors(points);
        let n = points.len();
        v.text(&format!("\nVERTICES {n} {}\n", 2 * n));
        for k in 0..n as i32 {
            v.bytes.extend_from_slice(&1i32.to_be_bytes());
            v.bytes.extend_from_slice(&k.to_be_bytes());
        }
        v.text(&format!("\nPOINT_DATA {n}\n"));
        v
    }
    fn text(&mut self, t: &str) {
        self.bytes.extend_from_slice(t.as_bytes());
    }
    fn vectors(&mut self, v: &[Vec3]) {
        for p in v {
            for x in p.iter() {
                self.bytes.extend_from_slice(&(*x as f32).to_be_bytes());
            }
        }
    }
    fn scalars(&mut self, name: &str, v: &[f64]) {
        self.text(&format!("SCALARS {name} float 1\nLOOKUP_TABLE default\n"));
        for x in v {
            self.bytes.extend_from_slice(&(*x as f32).to_be_bytes());
        }
        self.text("\n");
    }
    fn ints(&mut self, name: &str, v: &[usize]) {
        self.text(&format!("SCALARS {name} int 1\nLOOKUP_TABLE default\n"));
        for x in v {
            self.bytes.extend_from_slice(&(*x as i32).to_be_bytes());
        }
        self.text("\n");
    }
    fn vector_data(&mut self, name: &str, v: &[Vec3]) {
        self.text(&format!("VECTORS {name} float\n"));
        self.vectors(v);
        self.text("\n");
    }
}

/// Binary VTK polydata of every surface sphere: points, radius, body id, seed type, velocity at
/// the sphere's centre and the seed's angular velocity (glyph them with a sphere source scaled
/// by `radius` in ParaView).
pub fn vtk_spheres(world: &World) -> Vec<u8> {
    let (mut pts, mut rad, mut ids, mut types) = (vec![], vec![], vec![], vec![]);
    let (mut vel, mut omega) = (vec![], vec![]);
    let b = &world.bodies;
    for id in world.alive_seeds() {
        let i = id.index();
        for (x, r) in world.seed_spheres(id) {
            pts.push(x);
            rad.push(r);
            ids.push(i);
            types.push(b.seed_type[i] as usize);
            vel.push(b.vel[i] + b.omega[i].cross(&(x - b.pos[i])));
            omega.push(b.omega[i]);
        }
    }
    let mut v = VtkBinary::new(&format!("clumpdem spheres t={}", world.time), &pts);
    v.scalars("radius", &rad);
    v.ints("body_id", &ids);
    v.vector_data("velocity", &vel);
    v.ints("seed_type", &types);
    v.vector_data("angular_velocity", &omega);
    v.bytes
}

/// Binary VTK polydata of the seeds' centres of mass: id, velocity, angular velocity, the
/// three body axes, the seed type and the contact force of the last step (N; gravity not
/// included). Small: one point per seed.
pub fn vtk_bodies(world: &World) -> Vec<u8> {
    let ids: Vec<usize> = world.alive_seeds().map(|i| i.index()).collect();
    let b = &world.bodies;
    let pts: Vec<Vec3> = ids.iter().map(|&i| b.pos[i]).collect();
    let of = |field: &[Vec3]| -> Vec<Vec3> { ids.iter().map(|&i| field[i]).collect() };
    let mut v = VtkBinary::new(&format!("clumpdem bodies t={}", world.time), &pts);
    v.ints("body_id", &ids);
    v.vector_data("velocity", &of(&b.vel));
    v.vector_data("angular_velocity", &of(&b.omega));
    for (k, name) in ["axis_x", "axis_y", "axis_z"].iter().enumerate() {
        let axis: Vec<Vec3> = ids
            .iter()
            .map(|&i| b.rot[i].column(k).into_owned())
            .collect();
        v.vector_data(name, &axis);
    }
    let types: Vec<usize> = ids.iter().map(|&i| b.seed_type[i] as usize).collect();
    v.ints("seed_type", &types);
    v.vector_data("contact_force", &of(&b.force));
    v.bytes
}

/// Triangles of every wall at its current pose (planes as a square of half size `far` when infinite).
pub fn wall_triangles(world: &World, far: f64) -> Vec<[Vec3; 3]> {
    let mut tris = Vec::new();
    for (w, wall) in world.walls.iter().enumerate() {
        let pose = &world.walls.poses()[w];
        tris.extend(
            shape_triangles(&wall.shape, far)
                .into_iter()
                .map(|t| t.map(|x| pose.to_world(&x))),
        );
    }
    tris
}

/// Triangles of a wall shape in its time-0 frame (an infinite plane as a square of half size `far`).
pub fn shape_triangles(shape: &WallShape, far: f64) -> Vec<[Vec3; 3]> {
    let mut local: Vec<[Vec3; 3]> = Vec::new();
    match shape {
        WallShape::Plane {
            point,
            normal,
            half_extents,
        } => {
            let (u, v) = crate::world::walls::plane_basis(normal);
            let h = half_extents.unwrap_or([far, far]);
            let c = |a: f64, b: f64| point + u * (a * h[0]) + v * (b * h[1]);
            local.push([c(-1.0, -1.0), c(1.0, -1.0), c(1.0, 1.0)]);
            local.push([c(-1.0, -1.0), c(1.0, 1.0), c(-1.0, 1.0)]);
        }
        WallShape::CylinderInner {
            base,
            axis,
            radius,
            height,
        } => {
            let (u, v) = crate::world::walls::plane_basis(axis);
            let n = 48;
            let ring = |k: usize, z: f64| {
                let t = k as f64 * std::f64::consts::TAU / n as f64;
                base + (u * t.cos() + v * t.sin()) * *radius + axis * z
            };
            for k in 0..n {
                let (a0, a1, b0, b1) = (
                    ring(k, 0.0),
                    ring(k + 1, 0.0),
                    ring(k, *height),
                    ring(k + 1, *height),
                );
                local.push([a0, a1, b1]);
                local.push([a0, b1, b0]);
            }
        }
        WallShape::Mesh(m) => {
            for t in m.triangles() {
                let p = |q: rapier3d_f64::parry::math::Vector| Vec3::new(q.x, q.y, q.z);
                local.push([p(t.a), p(t.b), p(t.c)]);
            }
        }
    }
    local
}

/// VTK polydata of the walls' triangles.
pub fn vtk_walls(world: &World, far: f64) -> String {
    let tris = wall_triangles(world, far);
    let mut s = String::new();
    let _ = writeln!(s, "# vtk DataFile Version 3.0\nclumpdem walls t={}\nASCII\nDATASET POLYDATA\nPOINTS {} double", world.time, 3 * tris.len());
    for t in &tris {
        for p in t {
            let _ = writeln!(s, "{:e} {:e} {:e}", p.x, p.y, p.z);
        }
    }
    let _ = writeln!(s, "POLYGONS {} {}", tris.len(), 4 * tris.len());
    for k in 0..tris.len() {
        let _ = writeln!(s, "3 {} {} {}", 3 * k, 3 * k + 1, 3 * k + 2);
    }
    s
}

/// The frame series a [`VtkWriter`] writes: file prefix and the simulated time of each frame.
#[derive(Clone, Debug, Default)]
struct Series {
    /// Frames written: (frame number, simulated time in s).
    frames: Vec<(usize, f64)>,
}

/// Writes numbered VTK frames into a folder: `bodies_NNNNN.vtk` (centres of mass) and
/// `walls_NNNNN.vtk` every frame, and full `spheres_NNNNN.vtk` when asked (they are large).
/// After every frame it rewrites, per series, a ParaView collection `bodies.pvd` and a file
/// series `bodies.vtk.series` (and the same for `walls` and `spheres`) that give each frame its
/// simulated time, so ParaView's time axis is the simulation's.
pub struct VtkWriter {
    dir: PathBuf,
    frame: usize,
    series: [Series; 3],
}

/// The three series, in the order of `VtkWriter::series`.
const SERIES: [&str; 3] = ["bodies", "walls", "spheres"];

impl VtkWriter {
    /// A writer into `dir` (created; frames and collections of an earlier run there are
    /// removed).
    pub fn new(dir: &Path) -> Result<Self> {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        for e in std::fs::read_dir(dir)
            .map_err(|e| Error::io(dir, e))?
            .flatten()
        {
            let name = e.file_name().to_string_lossy().to_string();
            let ours =
                SERIES.iter().any(|p| name.starts_with(&format!("{p}_"))) && name.ends_with(".vtk");
            let collection = SERIES
                .iter()
                .any(|p| name == format!("{p}.pvd") || name == format!("{p}.vtk.series"));
            if ours || collection {
                std::fs::remove_file(e.path()).map_err(|err| Error::io(e.path(), err))?;
            }
        }
        Ok(VtkWriter {
            dir: dir.to_path_buf(),
            frame: 0,
            series: Default::default(),
        })
    }

    /// Write the next frame, with every sphere when `spheres`, and the collections.
    pub fn write(&mut self, world: &World, spheres: bool) -> Result<()> {
        let f = self.frame;
        let name = |s: &str| format!("{s}_{f:05}.vtk");
        write_atomic(&self.dir.join(name("bodies")), &vtk_bodies(world))?;
        write_atomic(
            &self.dir.join(name("walls")),
            vtk_walls(world, 0.2).as_bytes(),
        )?;
        self.series[0].frames.push((f, world.time));
        self.series[1].frames.push((f, world.time));
        if spheres {
            write_atomic(&self.dir.join(name("spheres")), &vtk_spheres(world))?;
            self.series[2].frames.push((f, world.time));
        }
        self.frame += 1;
        self.write_collections()
    }

    /// Rewrite `<series>.pvd` and `<series>.vtk.series` for every series with a frame.
    fn write_collections(&self) -> Result<()> {
        for (prefix, s) in SERIES.iter().zip(&self.series) {
            if s.frames.is_empty() {
                continue;
            }
            let files: Vec<(String, f64)> = s
                .frames
                .iter()
                .map(|&(f, t)| (format!("{prefix}_{f:05}.vtk"), t))
                .collect();
            write_atomic(
                &self.dir.join(format!("{prefix}.pvd")),
                pvd(&files).as_bytes(),
            )?;
            write_atomic(
                &self.dir.join(format!("{prefix}.vtk.series")),
                file_series(&files).as_bytes(),
            )?;
        }
        Ok(())
    }
}

/// A ParaView data collection (`.pvd`): one `DataSet` per file with its time.
pub fn pvd(files: &[(String, f64)]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n  <Collection>\n",
    );
    for (name, t) in files {
        let _ = writeln!(
            s,
            "    <DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{name}\"/>"
        );
    }
    s + "  </Collection>\n</VTKFile>\n"
}

/// A ParaView file series (`.vtk.series`, JSON): each file with its time; ParaView opens it as
/// one time-aware source of legacy VTK files.
pub fn file_series(files: &[(String, f64)]) -> String {
    let entries: Vec<serde_json::Value> = files
        .iter()
        .map(|(name, t)| serde_json::json!({ "name": name, "time": t }))
        .collect();
    let v = serde_json::json!({ "file-series-version": "1.0", "files": entries });
    serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
}

/// One row of the time series.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SeriesRow {
    /// Simulated time (s).
    pub time_s: f64,
    /// Kinetic energy of all seeds (J).
    pub kinetic_energy_j: f64,
    /// Touching sphere pairs.
    pub contacts: usize,
    /// Touching sphere-wall pairs.
    pub wall_contacts: usize,
    /// Largest overlap (m).
    pub max_overlap_m: f64,
    /// Seeds in the world.
    pub seeds: usize,
    /// Seeds asleep (skipped at rest, `SleepOptions`).
    pub sleeping: usize,
    /// Listed sphere pairs (seed-seed and seed-wall) the contact loop tests each step.
    pub listed_pairs: usize,
    /// Body-pair and wall-body blocks searched so far.
    pub blocks_built: u64,
    /// Steps so far.
    pub steps: u64,
    /// Wall-clock time since the run started (s): with `steps`, the cost of each stretch.
    pub wall_s: f64,
}

/// The columns of the time series, in order (the fields of [`SeriesRow`]).
pub const SERIES_COLUMNS: [&str; 11] = [
    "time_s",
    "kinetic_energy_j",
    "contacts",
    "wall_contacts",
    "max_overlap_m",
    "seeds",
    "sleeping",
    "listed_pairs",
    "blocks_built",
    "steps",
    "wall_s",
];

/// CSV time series, flushed row by row.
pub struct TimeSeries {
    out: csv::Writer<std::fs::File>,
}

impl TimeSeries {
    /// Create `path` with its header (written at once: a run that stops before its first row
    /// still leaves a readable file).
    pub fn create(path: &Path) -> Result<Self> {
        let f = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
        let mut out = csv::WriterBuilder::new().has_headers(false).from_writer(f);
        out.write_record(SERIES_COLUMNS)
            .map_err(|e| Error::invalid(format!("time series: {e}")))?;
        out.flush().map_err(|e| Error::io(path, e))?;
        Ok(TimeSeries { out })
    }

    /// Append a row.
    pub fn push(&mut self, row: &SeriesRow) -> Result<()> {
        self.out
            .serialize(row)
            .map_err(|e| Error::invalid(format!("time series: {e}")))?;
        self.out.flush().map_err(|e| Error::io("time series", e))
    }
}

/// Write bytes to a file, creating parent folders.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(p) = path.parent() {
        std::fs::create_dir_all(p).map_err(|e| Error::io(p, e))?;
    }
    let mut f = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
    f.write_all(bytes).map_err(|e| Error::io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The header written at creation is the one serde derives from the row's fields.
    #[test]
    fn series_columns_are_the_row_fields() {
        let mut w = csv::Writer::from_writer(vec![]);
        w.serialize(SeriesRow {
            time_s: 0.0,
            kinetic_energy_j: 0.0,
            contacts: 0,
            wall_contacts: 0,
            max_overlap_m: 0.0,
            seeds: 0,
            sleeping: 0,
            listed_pairs: 0,
            blocks_built: 0,
            steps: 0,
            wall_s: 0.0,
        })
        .unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert_eq!(text.lines().next().unwrap(), SERIES_COLUMNS.join(","));
    }
}
