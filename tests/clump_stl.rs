//! STL shapes: binary and ASCII reading, closedness checks, clear errors.

use clumpdem::clump::{build_clump, BuildOptions, FillOptions, MassSpec};
use clumpdem::shape::{read_stl, write_binary_stl, MeshShape, ProfileBody, Shape, TriSurface};
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("clumpdem-stl-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn peanut_surface() -> TriSurface {
    ProfileBody::peanut(17.16e-3, 8.09e-3, 7.41e-3).tessellate(60, 40)
}

fn ascii_stl(s: &TriSurface) -> String {
    let mut t = String::from("solid test\n");
    for k in 0..s.triangles.len() {
        t.push_str("facet normal 0 0 0\n outer loop\n");
        for v in s.corners(k) {
            t.push_str(&format!(
                "  vertex {} {} {}\n",
                v.x * 1e3,
                v.y * 1e3,
                v.z * 1e3
            ));
        }
        t.push_str(" endloop\nendfacet\n");
    }
    t + "endsolid test\n"
}

#[test]
fn binary_and_ascii_stl_read_to_the_same_closed_solid() {
    let s = peanut_surface();
    let (pb, pa) = (tmp("p.stl"), tmp("pa.stl"));
    std::fs::write(&pb, write_binary_stl(&s, 1e-3)).unwrap();
    std::fs::write(&pa, ascii_stl(&s)).unwrap();
    let vol = s.volume();
    for p in [&pb, &pa] {
        let m = MeshShape::new(read_stl(p, 1e-3).unwrap(), "stl").unwrap();
        assert!(
            (m.volume() / vol - 1.0).abs() < 1e-5,
            "{}",
            m.volume() / vol
        );
        assert_eq!(m.tessellation().triangles.len(), s.triangles.len());
    }
    // A clump from the STL, through the CLI.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_clumpdem"))
        .args([
            "clump",
            "--shape",
            &format!("stl:{}", pb.display()),
            "--spheres",
            "200",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["spheres"], 200);
}

#[test]
fn inside_out_mesh_is_flipped_and_filled() {
    let mut s = peanut_surface();
    s.flip();
    let m = MeshShape::new(s, "flipped").unwrap();
    assert!(m.volume() > 0.0 && m.signed_distance(&Default::default()) < 0.0);
    let b = build_clump(
        &m,
        &BuildOptions {
            name: "m".into(),
            fill: FillOptions::new(120),
            mass: MassSpec::density(1000.0),
        },
    )
    .unwrap();
    assert_eq!(b.model.spheres.len(), 120);
}

#[test]
fn open_nonmanifold_and_garbage_stl_are_refused_by_name() {
    let s = peanut_surface();
    let mut open = s.clone();
    open.triangles.pop();
    let e = MeshShape::new(open, "open").err().unwrap().to_string();
    assert!(e.contains("not closed"), "{e}");
    let mut twice = s.clone();
    let t = twice.triangles[5];
    twice.triangles.push(t);
    let e = MeshShape::new(twice, "dup").err().unwrap().to_string();
    assert!(e.contains("manifold"), "{e}");
    let g = tmp("garbage.stl");
    std::fs::write(&g, b"hello, this is not a mesh").unwrap();
    let e = read_stl(&g, 1e-3).unwrap_err().to_string();
    assert!(e.contains("not an STL mesh"), "{e}");
    let empty = tmp("empty.stl");
    std::fs::write(&empty, "solid x\nendsolid x\n").unwrap();
    let e = read_stl(&empty, 1e-3).unwrap_err().to_string();
    assert!(e.contains("no triangles"), "{e}");
    let e = read_stl(&tmp("missing.stl"), 1e-3).unwrap_err().to_string();
    assert!(e.contains("missing.stl"), "{e}");
    // The CLI refuses an open STL and writes nothing.
    let mut open = s.clone();
    open.triangles.truncate(open.triangles.len() - 3);
    let po = tmp("open.stl");
    std::fs::write(&po, write_binary_stl(&open, 1e-3)).unwrap();
    let csv = tmp("never.csv");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_clumpdem"))
        .args([
            "clump",
            "--shape",
            &format!("stl:{}", po.display()),
            "--spheres",
            "50",
        ])
        .args(["--out", csv.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("not closed"));
    assert!(!csv.exists());
}
