//! Output: legacy VTK frames that ParaView opens (spheres with body id, radius, velocity; walls
//! as triangulated surfaces) and a CSV time series.

use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::world::{WallShape, World};
use crate::Vec3;

/// Write `text` to `path` atomically (temporary file then rename): nothing half-written.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension("part");
    std::fs::write(&tmp, bytes).map_err(|e| Error::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}

/// VTK polydata of every surface sphere: points, radius, body id, velocity (glyph them in ParaView).
pub fn vtk_spheres(world: &World) -> String {
    let mut pts = Vec::new();
    for i in world.alive_seeds() {
        for (x, r) in world.seed_spheres(i) {
            let v = world.bodies.vel[i] + world.bodies.omega[i].cross(&(x - world.bodies.pos[i]));
            pts.push((x, r, i, v));
        }
    }
    let mut s = String::new();
    let _ = writeln!(s, "# vtk DataFile Version 3.0\nclumpdem spheres t={}\nASCII\nDATASET POLYDATA\nPOINTS {} double", world.time, pts.len());
    for p in &pts {
        let _ = writeln!(s, "{:e} {:e} {:e}", p.0.x, p.0.y, p.0.z);
    }
    let _ = writeln!(s, "VERTICES {} {}", pts.len(), 2 * pts.len());
    for k in 0..pts.len() {
        let _ = writeln!(s, "1 {k}");
    }
    let _ = writeln!(
        s,
        "POINT_DATA {}\nSCALARS radius double 1\nLOOKUP_TABLE default",
        pts.len()
    );
    for p in &pts {
        let _ = writeln!(s, "{:e}", p.1);
    }
    let _ = writeln!(s, "SCALARS body_id int 1\nLOOKUP_TABLE default");
    for p in &pts {
        let _ = writeln!(s, "{}", p.2);
    }
    let _ = writeln!(s, "VECTORS velocity double");
    for p in &pts {
        let _ = writeln!(s, "{:e} {:e} {:e}", p.3.x, p.3.y, p.3.z);
    }
    s
}

/// Triangles of every wall at its current pose (planes as a square of half size `far` when infinite).
pub fn wall_triangles(world: &World, far: f64) -> Vec<[Vec3; 3]> {
    let mut tris = Vec::new();
    for (w, wall) in world.walls.iter().enumerate() {
        let pose = &world.wall_pose[w];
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

/// Writes numbered VTK frames (`spheres_NNNNN.vtk`, `walls_NNNNN.vtk`) into a folder.
pub struct VtkWriter {
    dir: PathBuf,
    frame: usize,
}

impl VtkWriter {
    /// A writer into `dir` (created).
    pub fn new(dir: &Path) -> Result<Self> {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        Ok(VtkWriter {
            dir: dir.to_path_buf(),
            frame: 0,
        })
    }

    /// Write the next frame.
    pub fn write(&mut self, world: &World) -> Result<()> {
        let f = self.frame;
        write_atomic(
            &self.dir.join(format!("spheres_{f:05}.vtk")),
            vtk_spheres(world).as_bytes(),
        )?;
        write_atomic(
            &self.dir.join(format!("walls_{f:05}.vtk")),
            vtk_walls(world, 0.2).as_bytes(),
        )?;
        self.frame += 1;
        Ok(())
    }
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
}

/// CSV time series, flushed row by row.
pub struct TimeSeries {
    out: csv::Writer<std::fs::File>,
}

impl TimeSeries {
    /// Create `path` with its header.
    pub fn create(path: &Path) -> Result<Self> {
        let f = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
        Ok(TimeSeries {
            out: csv::Writer::from_writer(f),
        })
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
