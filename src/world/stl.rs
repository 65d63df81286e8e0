//! Triangle meshes for machine parts, read from STL (ASCII or binary) into a parry `TriMesh`.

use rapier3d_f64::parry::math::Vector as PVec;
use rapier3d_f64::parry::shape::TriMesh;

use crate::error::{Error, Result};
use crate::Vec3;

/// Read the triangles of an STL file (ASCII or binary), in file units (the same reader as
/// [`crate::shape::read_stl`]; the error names the file and what is wrong).
pub fn read_stl_triangles(path: &str) -> Result<Vec<[Vec3; 3]>> {
    let bytes = std::fs::read(path).map_err(|e| Error::file("STL file", path, e))?;
    crate::shape::parse_stl(&bytes)
        .map_err(|why| Error::invalid(format!("{path}: not a valid STL mesh ({why})")))
}

/// Build a `TriMesh` from triangles, merging identical vertices.
pub fn trimesh_from_triangles(tris: &[[Vec3; 3]]) -> Result<TriMesh> {
    let mut verts: Vec<PVec> = Vec::new();
    let mut index: std::collections::BTreeMap<[u64; 3], u32> = Default::default();
    let mut idx = Vec::with_capacity(tris.len());
    for t in tris {
        let mut tri = [0u32; 3];
        for (k, v) in t.iter().enumerate() {
            let key = [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
            tri[k] = *index.entry(key).or_insert_with(|| {
                verts.push(PVec::new(v.x, v.y, v.z));
                (verts.len() - 1) as u32
            });
        }
        if tri[0] != tri[1] && tri[1] != tri[2] && tri[0] != tri[2] {
            idx.push(tri);
        }
    }
    TriMesh::new(verts, idx).map_err(|e| Error::invalid(format!("triangle mesh rejected: {e}")))
}

/// Read an STL file as a `TriMesh` in metres: x_m = scale * x_file + offset.
pub fn read_trimesh(path: &str, scale: f64, offset: Vec3) -> Result<TriMesh> {
    let tris: Vec<[Vec3; 3]> = read_stl_triangles(path)?
        .into_iter()
        .map(|t| t.map(|v| v * scale + offset))
        .collect();
    trimesh_from_triangles(&tris)
}

/// Binary STL bytes of triangles (facet normals from the vertex order, coordinates as f32).
pub fn stl_bytes(name: &str, tris: &[[Vec3; 3]]) -> Vec<u8> {
    let mut out = vec![0u8; 80];
    for (k, b) in name.bytes().take(80).enumerate() {
        out[k] = b;
    }
    out.extend((tris.len() as u32).to_le_bytes());
    for t in tris {
        let n = (t[1] - t[0]).cross(&(t[2] - t[0]));
        let n = if n.norm() > 0.0 { n.normalize() } else { n };
        for v in std::iter::once(&n).chain(t.iter()) {
            for x in v.iter() {
                out.extend((*x as f32).to_le_bytes());
            }
        }
        out.extend([0u8; 2]);
    }
    out
}
