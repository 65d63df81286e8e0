//! Mass properties of clumps: analytic ellipsoid inertia, the Table 1 mass warning.

use clumpdem::clump::peanut::{PAPER_DENSITY, PAPER_DIMS_MM, PAPER_MASS_KG};
use clumpdem::clump::{build_clump, BuildOptions, FillOptions, MassSpec};
use clumpdem::shape::{Ellipsoid, Shape};

fn paper_ellipsoid() -> Ellipsoid {
    let [l, b, w] = PAPER_DIMS_MM.map(|x| x * 1e-3);
    Ellipsoid::from_dims(l, b, w).unwrap()
}

#[test]
fn fine_ellipsoid_clump_inertia_matches_analytic_within_1_pct() {
    let e = paper_ellipsoid();
    let m = PAPER_DENSITY * e.volume();
    let opts = BuildOptions {
        name: "ellipsoid-9772".into(),
        fill: FillOptions::new(9772),
        mass: MassSpec {
            measured_mass: Some(m),
            ..Default::default()
        },
    };
    let b = build_clump(&e, &opts).unwrap();
    let exact = e.inertia(m);
    for k in 0..3 {
        let rel = b.model.principal_inertia[k] / exact[k] - 1.0;
        assert!(rel.abs() < 0.01, "axis {k}: {:.3} %", rel * 100.0);
    }
    assert!((b.model.mass / m - 1.0).abs() < 1e-12);
    // Density basis on the same clump: mass follows the union volume (about 1 % less).
    let dens = build_clump(
        &e,
        &BuildOptions {
            mass: MassSpec::density(PAPER_DENSITY),
            fill: FillOptions::new(2000),
            ..opts
        },
    )
    .unwrap();
    let v = dens.report.volume_m3;
    assert!((dens.model.mass - PAPER_DENSITY * v).abs() < 1e-12 * dens.model.mass);
}

#[test]
fn principal_frame_has_com_at_origin_and_sorted_moments() {
    let e = paper_ellipsoid();
    let b = build_clump(
        &e,
        &BuildOptions {
            name: "e".into(),
            fill: FillOptions::new(400),
            mass: MassSpec::density(1000.0),
        },
    )
    .unwrap();
    let i = b.model.principal_inertia;
    assert!(i[0] <= i[1] && i[1] <= i[2]);
    // Body x is the long axis: the clump extends furthest along it.
    let h = b.model.half_extents();
    assert!(h[0] > h[1] && h[1] > h[2], "{h:?}");
    let vm = clumpdem::clump::mass::union_moments(&b.model.spheres, 200);
    assert!(vm.centroid.norm() < 1e-4 * 8.58e-3, "{:?}", vm.centroid);
    let off = vm.second[(0, 1)].abs() + vm.second[(0, 2)].abs() + vm.second[(1, 2)].abs();
    assert!(off < 1e-3 * vm.second.trace());
}

#[test]
fn table_1_mass_and_density_disagree_with_the_shape_volume() {
    let e = paper_ellipsoid();
    let spec = MassSpec {
        density: Some(PAPER_DENSITY),
        measured_mass: Some(PAPER_MASS_KG),
        scale_to_measured: false,
    };
    // 1.39 g / 1390 kg/m3 = 1000 mm3, but the 17.16 x 8.09 x 7.41 mm ellipsoid has ~539 mm3.
    let w = spec
        .consistency_warning(e.volume())
        .expect("Table 1 must warn");
    for needle in [
        "1.3900 g",
        "1390 kg/m3",
        "1000.0 mm3",
        "538.6 mm3",
        "0.7487 g",
    ] {
        assert!(w.contains(needle), "{needle} not in: {w}");
    }
    let ok = MassSpec {
        measured_mass: Some(0.75e-3),
        ..spec
    };
    assert!(ok.consistency_warning(e.volume()).is_none());
    // Only one figure given: nothing to compare.
    assert!(MassSpec::density(1390.0)
        .consistency_warning(e.volume())
        .is_none());
}

#[test]
fn cli_reports_the_table_1_warning_in_json() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_clumpdem"))
        .args([
            "clump",
            "--dims",
            "17.16,8.09,7.41",
            "--shape",
            "ellipsoid",
            "--spheres",
            "100",
            "--density",
            "1390",
            "--mass",
            "1.39",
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
    assert_eq!(v["spheres"], 100);
    for key in [
        "surface_spheres",
        "volume_m3",
        "shape_volume_m3",
        "volume_error_pct",
        "max_surface_deviation_mm",
        "mean_surface_deviation_mm",
        "mass_kg",
    ] {
        assert!(v[key].is_number(), "{key}");
    }
    assert_eq!(v["inertia_kg_m2"].as_array().unwrap().len(), 3);
    let w = v["warnings"].as_array().unwrap();
    assert!(
        w.iter().any(|s| s.as_str().unwrap().contains("538.6 mm3")),
        "{w:?}"
    );
}
