//! STL reading (ASCII and binary) into a welded [`TriSurface`].

use super::TriSurface;
use crate::error::{Error, Result};
use crate::Vec3;
use std::collections::BTreeMap;
use std::path::Path;

/// Read an STL file (ASCII or binary, coordinates scaled by `unit` to metres) and weld
/// coincident vertices. Closedness is checked by [`super::MeshShape::new`].
pub fn read_stl(path: &Path, unit: f64) -> Result<TriSurface> {
    let bytes = std::fs::read(path).map_err(|e| Error::file("STL file", path, e))?;
    let name = path.display();
    let tris =
        parse_stl(&bytes).map_err(|m| Error::invalid(format!("{name}: not an STL mesh: {m}")))?;
    let mut s = weld(&tris);
    s.map_vertices(|v| v * unit);
    Ok(s)
}

/// The triangles of an STL file's bytes, in file units; the error says what is wrong.
///
/// Text when it starts with `solid` and is text (UTF-8 without NUL bytes); binary when its size
/// is 84 + 50 n for the count n in bytes 80..84. A file that is both (a binary header may
/// start with `solid`, and a binary file of small numbers can be valid UTF-8) is read as text
/// only if that gives triangles. A file with no triangles or a non-finite coordinate is
/// refused.
pub(crate) fn parse_stl(bytes: &[u8]) -> std::result::Result<Vec<[Vec3; 3]>, String> {
    let len = bytes.len() as u64;
    let count = (bytes.len() >= 84).then(|| {
        u64::from(u32::from_le_bytes([
            bytes[80], bytes[81], bytes[82], bytes[83],
        ]))
    });
    let binary_size = count.is_some_and(|n| 84 + 50 * n == len);
    let solid = bytes.starts_with(b"solid");
    let text = std::str::from_utf8(bytes)
        .ok()
        .filter(|t| solid && !t.contains('\0'));
    let tris = match (text.map(parse_ascii), binary_size) {
        (Some(Ok(tris)), _) if !tris.is_empty() => tris,
        (_, true) => parse_binary(bytes),
        (Some(parsed), false) => parsed?,
        (None, false) => return Err(neither(bytes.len(), count, solid)),
    };
    if tris.is_empty() {
        return Err("no triangles".into());
    }
    if let Some(i) = tris
        .iter()
        .position(|t| t.iter().any(|v| !v.iter().all(|x| x.is_finite())))
    {
        return Err(format!("triangle {i} has a non-finite coordinate"));
    }
    Ok(tris)
}

/// Why a file of `len` bytes (with the binary count `count`, starting with `solid` or not) is
/// neither flavour.
fn neither(len: usize, count: Option<u64>, solid: bool) -> String {
    match count {
        Some(n) => format!(
            "{}a binary STL of {n} triangles (the count in bytes 80..84) has {} bytes, this \
             file {len}: truncated, or not an STL",
            if solid {
                "it starts with `solid` but is not text, and "
            } else {
                ""
            },
            84 + 50 * n
        ),
        None => format!("{len} bytes, neither `solid ...` text nor a binary STL (84 + 50 n bytes)"),
    }
}

/// Binary STL: 80-byte header, u32 count, then 50-byte records (normal, 3 vertices, attribute).
fn parse_binary(bytes: &[u8]) -> Vec<[Vec3; 3]> {
    let f =
        |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]) as f64;
    bytes[84..]
        .chunks_exact(50)
        .map(|rec| {
            let base = rec.as_ptr() as usize - bytes.as_ptr() as usize;
            let v = |k: usize| {
                let o = base + 12 + 12 * k;
                Vec3::new(f(o), f(o + 4), f(o + 8))
            };
            [v(0), v(1), v(2)]
        })
        .collect()
}

/// ASCII STL: `vertex x y z` lines, three per `facet`.
fn parse_ascii(text: &str) -> std::result::Result<Vec<[Vec3; 3]>, String> {
    let mut verts = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        let mut it = line.split_whitespace();
        if it.next() != Some("vertex") {
            continue;
        }
        let xyz: Vec<f64> = it
            .map(|w| w.parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| format!("line {}: bad vertex `{}`", ln + 1, line.trim()))?;
        if xyz.len() != 3 {
            return Err(format!("line {}: vertex needs 3 numbers", ln + 1));
        }
        verts.push(Vec3::new(xyz[0], xyz[1], xyz[2]));
    }
    if verts.len() % 3 != 0 {
        return Err(format!(
            "{} vertices is not a whole number of triangles",
            verts.len()
        ));
    }
    Ok(verts.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
}

/// Merge bit-identical vertices (deterministic: ordered map) and drop triangles that
/// collapse to an edge or a point.
fn weld(tris: &[[Vec3; 3]]) -> TriSurface {
    let mut index: BTreeMap<[u64; 3], u32> = BTreeMap::new();
    let mut s = TriSurface::default();
    for t in tris {
        let ids = t.map(|v| {
            let key = [v.x, v.y, v.z].map(|x| (x + 0.0).to_bits());
            *index.entry(key).or_insert_with(|| {
                s.vertices.push(v);
                (s.vertices.len() - 1) as u32
            })
        });
        if ids[0] != ids[1] && ids[1] != ids[2] && ids[0] != ids[2] {
            s.triangles.push(ids);
        }
    }
    s
}

/// Write a surface as binary STL (coordinates divided by `unit`); used by tests and tools.
pub fn write_binary_stl(s: &TriSurface, unit: f64) -> Vec<u8> {
    let mut out = vec![0u8; 80];
    out.extend_from_slice(&(s.triangles.len() as u32).to_le_bytes());
    for t in 0..s.triangles.len() {
        let n = s.triangle_normal(t);
        let mut put = |v: Vec3| {
            for x in [v.x, v.y, v.z] {
                out.extend_from_slice(&(x as f32).to_le_bytes());
            }
        };
        put(n);
        s.corners(t).into_iter().for_each(|v| put(v / unit));
        out.extend_from_slice(&[0, 0]);
    }
    out
}
