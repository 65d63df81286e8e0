//! Mass properties of clumps: analytic ellipsoid inertia, two overlapping spheres in closed
//! form, Monte Carlo integration of the union, the Table 1 mass warning.

mod common;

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
    // Density basis: mass is the density times the union volume, integrated here by Monte
    // Carlo (4 standard errors of the estimate, about 0.5 %), about 1 % less than the shape's
    let dens = build_clump(
        &e,
        &BuildOptions {
            mass: MassSpec::density(PAPER_DENSITY),
            fill: FillOptions::new(2000),
            ..opts
        },
    )
    .unwrap();
    let mc = common::union_monte_carlo(&dens.model.spheres, 400_000, 3);
    let (mass, se) = (PAPER_DENSITY * mc.volume, PAPER_DENSITY * mc.volume_se);
    assert!(
        (dens.model.mass - mass).abs() < 4.0 * se,
        "{} vs {mass} +- {se}",
        dens.model.mass
    );
    assert!(mc.volume < e.volume() && mc.volume > 0.95 * e.volume());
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
    // the union sampled here: centroid at the origin within 4 standard errors of the sample
    // mean, products of inertia within 4 standard errors of zero
    let samples = 400_000;
    let mc = common::union_monte_carlo(&b.model.spheres, samples, 5);
    let hits = mc.volume / mc.box_size.iter().product::<f64>() * samples as f64;
    for a in 0..3 {
        let sd = (mc.second[a][a] / mc.volume / hits).sqrt();
        assert!(mc.centroid[a].abs() < 4.0 * sd, "{:?}", mc.centroid);
    }
    for (a, c) in [(0, 1), (0, 2), (1, 2)] {
        // standard error of the mean of x_a x_c (independent axes): sd_a sd_c / sqrt(hits)
        let se = (mc.second[a][a] * mc.second[c][c]).sqrt() / hits.sqrt();
        assert!(
            mc.second[a][c].abs() < 4.0 * se,
            "S[{a}][{c}] = {:e}",
            mc.second[a][c]
        );
    }
    let i = common::union_mc_inertia(&mc, 1000.0);
    for a in 0..3 {
        assert!(
            (b.model.principal_inertia[a] / i[a] - 1.0).abs() < 0.015,
            "axis {a}"
        );
    }
}

/// Two overlapping spheres of radii r1, r2 at distance d against the closed form: the union's
/// radius profile is sqrt(r1^2 - x^2) left of the plane where the spheres meet and
/// sqrt(r2^2 - (x - d)^2) right of it, so volume, centroid and the moments about the axis
/// (pi/2 int r^4 dx) and across it (int pi r^4/4 + pi r^2 (x - x_c)^2 dx) are integrals of
/// polynomials of degree <= 4, done exactly by 3-point Gauss-Legendre on each piece. The
/// library's column integration with 400 columns agrees to 1e-4 (its midpoint rule across
/// columns; exact along them).
#[test]
fn two_overlapping_spheres_match_the_closed_form() {
    use clumpdem::clump::mass::{principal_model, MassBasis};
    use clumpdem::clump::ClumpSphere;
    let (r1, r2, d, rho) = (3.0e-3, 2.0e-3, 3.5e-3, 1390.0);
    let x_meet = (d * d + r1 * r1 - r2 * r2) / (2.0 * d);
    let area = |x: f64| {
        let q = if x < x_meet {
            r1 * r1 - x * x
        } else {
            r2 * r2 - (x - d) * (x - d)
        };
        std::f64::consts::PI * q.max(0.0)
    };
    // 3-point Gauss-Legendre, exact to degree 5, on each of the two pieces
    let gauss = |f: &dyn Fn(f64) -> f64| {
        let (nodes, weights) = (
            [-(0.6f64).sqrt(), 0.0, 0.6f64.sqrt()],
            [5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0],
        );
        [(-r1, x_meet), (x_meet, d + r2)]
            .iter()
            .map(|&(a, b)| {
                let (m, h) = (0.5 * (a + b), 0.5 * (b - a));
                (0..3)
                    .map(|k| weights[k] * f(m + h * nodes[k]))
                    .sum::<f64>()
                    * h
            })
            .sum::<f64>()
    };
    let volume = gauss(&|x| area(x));
    let xc = gauss(&|x| area(x) * x) / volume;
    let pi = std::f64::consts::PI;
    let axial = rho * gauss(&|x| area(x).powi(2) / (2.0 * pi));
    let across = rho * gauss(&|x| area(x).powi(2) / (4.0 * pi) + area(x) * (x - xc).powi(2));
    // the lens formula as a check of the profile: V = V1 + V2 - pi (r1 + r2 - d)^2
    // (d^2 + 2 d (r1 + r2) - 3 (r1 - r2)^2) / (12 d)
    let lens = pi * (r1 + r2 - d).powi(2) * (d * d + 2.0 * d * (r1 + r2) - 3.0 * (r1 - r2).powi(2))
        / (12.0 * d);
    let v_lens = 4.0 / 3.0 * pi * (r1.powi(3) + r2.powi(3)) - lens;
    assert!(
        (volume / v_lens - 1.0).abs() < 1e-12,
        "{volume} vs {v_lens}"
    );
    let s = |c: [f64; 3], r: f64| ClumpSphere {
        center: c,
        radius: r,
        surface: true,
    };
    // placed off the axes and turned, so the library has to find the frame
    let dir = [0.6, 0.0, 0.8];
    let base = [1e-3, -2e-3, 0.5e-3];
    let spheres = [
        s(base, r1),
        s(std::array::from_fn(|k| base[k] + d * dir[k]), r2),
    ];
    let (m, vm) = principal_model("pair", &spheres, MassBasis::Density(rho), 400).unwrap();
    assert!(
        (m.mass / (rho * volume) - 1.0).abs() < 1e-4,
        "{}",
        m.mass / (rho * volume)
    );
    let c: [f64; 3] = std::array::from_fn(|k| base[k] + xc * dir[k]);
    assert!(
        (0..3).all(|k| (vm.centroid[k] - c[k]).abs() < 1e-4 * d),
        "{:?}",
        vm.centroid
    );
    let i = m.principal_inertia;
    assert!((i[0] / axial - 1.0).abs() < 1e-4, "{}", i[0] / axial);
    assert!(
        (i[1] / across - 1.0).abs() < 1e-4 && (i[2] / across - 1.0).abs() < 1e-4,
        "{i:?} {across}"
    );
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
