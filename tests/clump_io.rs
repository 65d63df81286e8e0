//! Model files: round trip, plain x,y,z,r files, errors, atomic writes.

use clumpdem::clump::io::{model_to_csv, parse_model};
use clumpdem::clump::peanut::{build_peanut, report_meta};
use clumpdem::clump::{read_model, write_model, ClumpModel};

fn tmpdir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("clumpdem-io-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn model_file_round_trips_exactly() {
    let b = build_peanut(368).unwrap();
    let path = tmpdir().join("peanut-368.csv");
    write_model(&path, &b.model, &report_meta(&b.report)).unwrap();
    let back = read_model(&path, None).unwrap();
    assert_eq!(back, b.model);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.starts_with("# clumpdem clump model v1\n# name: peanut-368\n"));
    for key in [
        "# mass_kg:",
        "# principal_inertia_kg_m2:",
        "# spheres: 368",
        "# shape:",
        "# method:",
    ] {
        assert!(text.contains(key), "{key}");
    }
    // No temporary file left next to it.
    let names: Vec<_> = std::fs::read_dir(tmpdir())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(
        names.iter().all(|n| !n.to_string_lossy().contains(".tmp")),
        "{names:?}"
    );
}

#[test]
fn plain_xyzr_file_gets_flags_and_mass_properties() {
    let b = build_peanut(368).unwrap();
    // Shift and drop the flags: the reader must recompute both and re-centre.
    let plain: String = b
        .model
        .spheres
        .iter()
        .map(|s| {
            format!(
                "{},{},{},{}\n",
                s.center[0] + 0.01,
                s.center[1],
                s.center[2],
                s.radius
            )
        })
        .collect();
    let m = parse_model(&format!("x,y,z,r\n{plain}"), "plain", Some(1390.0)).unwrap();
    assert_eq!(m.spheres.len(), 368);
    let flags = |m: &ClumpModel| m.spheres.iter().filter(|s| s.surface).count();
    assert_eq!(flags(&m), flags(&b.model));
    let rel = m.mass / b.model.mass - 1.0;
    assert!(rel.abs() < 2e-4, "{rel}");
    for k in 0..3 {
        let rel = m.principal_inertia[k] / b.model.principal_inertia[k] - 1.0;
        assert!(rel.abs() < 5e-4, "{rel}");
    }
    let e = parse_model(&plain, "plain", None).unwrap_err().to_string();
    assert!(e.contains("density"), "{e}");
}

#[test]
fn bad_model_files_are_refused_with_the_line() {
    for (text, needle) in [
        ("1,2,3\n", "line 1"),
        ("0,0,0,-1\n", "radius positive"),
        ("0,0,0,1,maybe\n", "surface flag"),
        ("0,0,0,1,1\n0,0,0.5,1\n", "some rows"),
        ("# spheres: 3\n0,0,0,1,1\n", "header says 3"),
        ("# nothing\n", "no spheres"),
        ("0,0,x,1\n", "not a number"),
    ] {
        let e = parse_model(text, "t", Some(1000.0))
            .unwrap_err()
            .to_string();
        assert!(e.contains(needle), "{needle}: {e}");
    }
}

#[test]
fn writing_into_a_missing_folder_fails_cleanly() {
    let b = ClumpModel::single_sphere(0.001, 1000.0);
    let p = tmpdir().join("no-such-dir").join("m.csv");
    assert!(write_model(&p, &b, &[]).is_err());
    assert!(!p.exists());
    // A single-sphere model round-trips too.
    let t = model_to_csv(&b, &[]);
    assert_eq!(parse_model(&t, "x", None).unwrap(), b);
}

#[test]
fn cli_writes_model_and_pictures_or_nothing() {
    let d = tmpdir();
    let (csv, png, svg) = (d.join("c.csv"), d.join("c.png"), d.join("c.svg"));
    let run = |extra: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_clumpdem"))
            .args([
                "clump",
                "--dims",
                "10,6,5",
                "--shape",
                "peanut",
                "--spheres",
                "80",
            ])
            .args(extra)
            .output()
            .unwrap()
    };
    let out = run(&[
        "--out",
        csv.to_str().unwrap(),
        "--picture",
        png.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(read_model(&csv, None).unwrap().spheres.len(), 80);
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    assert!(run(&["--picture", svg.to_str().unwrap()]).status.success());
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
    // A picture into a missing folder is refused before the model is written.
    let csv2 = d.join("c2.csv");
    let bad = d.join("nowhere").join("x.png");
    let out = run(&[
        "--out",
        csv2.to_str().unwrap(),
        "--picture",
        bad.to_str().unwrap(),
    ]);
    assert!(!out.status.success() && !csv2.exists());
    assert!(String::from_utf8_lossy(&out.stderr).contains("does not exist"));
}
