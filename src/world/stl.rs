//! Triangle meshes for machine parts, read from STL (ASCII or binary) into a parry `TriMesh`.

use rapier3d_f64::parry::math::Vector as PVec;
use rapier3d_f64::parry::shape::TriMesh;

use crate::error::{Error, Result};
use crate::Vec3;

/// Read the triangles of an STL file (ASCII or binary), in file units.
pub fn read_stl_triangles(path: &str) -> Result<Vec<[Vec3; 3]>> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let bad = |why: &str| Error::invalid(format!("{path}: not a valid STL mesh ({why})"));
    let is_binary = bytes.len() >= 84 && {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        bytes.len() == 84 + 50 * n
    };
    let mut tris = Vec::new();
    if is_binary {
        let n = (bytes.len() - 84) / 50;
        let f = |o: usize| {
            f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]) as f64
        };
        for t in 0..n {
            let o = 84 + 50 * t + 12;
            let v = |k: usize| Vec3::new(f(o + 12 * k), f(o + 12 * k + 4), f(o + 12 * k + 8));
            tris.push([v(0), v(1), v(2)]);
        }
    } else {
        let text = std::str::from_utf8(&bytes).map_err(|_| bad("neither binary nor text"))?;
        let mut verts = Vec::new();
        for line in text.lines() {
            let mut w = line.split_whitespace();
            if w.next() == Some("vertex") {
                let c: Vec<f64> = w
                    .map(|s| s.parse::<f64>())
                    .collect::<std::result::Result<_, _>>()
                    .map_err(|_| bad("bad vertex"))?;
                if c.len() != 3 {
                    return Err(bad("vertex needs 3 coordinates"));
                }
                verts.push(Vec3::new(c[0], c[1], c[2]));
            }
        }
        if verts.len() % 3 != 0 {
            return Err(bad("vertex count not a multiple of 3"));
        }
        tris.extend(verts.chunks(3).map(|c| [c[0], c[1], c[2]]));
    }
    if tris.is_empty() {
        return Err(bad("no triangles"));
    }
    if tris
        .iter()
        .flatten()
        .any(|v| !v.iter().all(|x| x.is_finite()))
    {
        return Err(bad("non-finite coordinate"));
    }
    Ok(tris)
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
