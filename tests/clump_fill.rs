//! Filling: exact counts, fidelity improving with count, determinism, shipped peanut models.

use clumpdem::clump::peanut::{build_peanut, report_meta, shipped_peanut_csv, PAPER_COUNTS};
use clumpdem::clump::{build_clump, io::model_to_csv, peanut_model, BuildOptions, FillOptions};
use clumpdem::clump::{ClumpReport, MassSpec};
use clumpdem::shape::{Ellipsoid, ProfileBody, Shape};

fn ellipsoid() -> Ellipsoid {
    Ellipsoid::from_dims(17.16e-3, 8.09e-3, 7.41e-3).unwrap()
}

fn report(shape: &dyn Shape, n: usize) -> ClumpReport {
    let opts = BuildOptions {
        name: format!("t-{n}"),
        fill: FillOptions::new(n),
        mass: MassSpec::density(1390.0),
    };
    build_clump(shape, &opts).unwrap().report
}

#[test]
fn counts_are_exact() {
    let e = ellipsoid();
    for n in [1, 2, 7, 39, 40, 41, 250, 368] {
        let r = report(&e, n);
        assert_eq!(r.spheres, n);
        assert!(r.surface_spheres >= 1 && r.surface_spheres <= n);
    }
    let p = ProfileBody::peanut(17.16e-3, 8.09e-3, 7.41e-3)
        .to_shape()
        .unwrap();
    for n in [368, 607] {
        assert_eq!(report(&p, n).spheres, n);
    }
}

#[test]
fn volume_error_and_deviation_fall_with_count() {
    let e = ellipsoid();
    let rs: Vec<ClumpReport> = [150, 600, 2400].iter().map(|&n| report(&e, n)).collect();
    for w in rs.windows(2) {
        assert!(
            w[1].volume_error_pct.abs() < w[0].volume_error_pct.abs(),
            "{w:#?}"
        );
        assert!(w[1].max_surface_deviation_mm < w[0].max_surface_deviation_mm);
        assert!(w[1].mean_surface_deviation_mm < w[0].mean_surface_deviation_mm);
    }
    // Shell spheres are tangent from inside: nothing sticks out, only core spheres are hidden.
    for r in &rs {
        assert!(r.max_protrusion_mm < 1e-6, "{}", r.max_protrusion_mm);
        assert!(r.volume_error_pct < 0.0);
        assert_eq!(r.surface_spheres, r.shell_spheres, "{r:#?}");
    }
}

#[test]
fn same_input_gives_the_same_bytes_and_the_shipped_368_is_current() {
    let a = build_peanut(368).unwrap();
    let b = build_peanut(368).unwrap();
    let (ta, tb) = (
        model_to_csv(&a.model, &report_meta(&a.report)),
        model_to_csv(&b.model, &report_meta(&b.report)),
    );
    assert_eq!(ta, tb);
    assert_eq!(
        ta,
        shipped_peanut_csv(368).unwrap(),
        "rerun the peanut_clumps example"
    );
}

#[test]
fn shipped_peanut_models_load_with_exact_counts() {
    for n in PAPER_COUNTS {
        let m = peanut_model(n).unwrap();
        assert_eq!(m.spheres.len(), n);
        assert_eq!(m.name, format!("peanut-{n}"));
        let i = m.principal_inertia;
        assert!(m.mass > 7e-4 && m.mass < 9e-4 && i[0] < i[1] && i[1] < i[2]);
        let surf = m.surface_spheres().count();
        assert!(surf > n * 8 / 10 && surf < n, "{surf}");
        let h = m.half_extents();
        assert!(
            (h[0] * 2e3 - 17.16).abs() < 1.5 && (h[2] * 2e3 - 7.41).abs() < 0.3,
            "{h:?}"
        );
    }
    // Other counts are generated.
    assert_eq!(peanut_model(50).unwrap().spheres.len(), 50);
}

#[test]
fn bad_counts_and_sizes_are_refused() {
    let e = ellipsoid();
    for n in [0, 200_001] {
        let opts = BuildOptions {
            name: "x".into(),
            fill: FillOptions::new(n),
            mass: MassSpec::density(1000.0),
        };
        let msg = build_clump(&e, &opts).unwrap_err().to_string();
        assert!(msg.contains("spheres"), "{msg}");
    }
    for d in [
        [0.0, 1.0, 1.0],
        [1.0, -1.0, 1.0],
        [1.0, 1.0, f64::NAN],
        [f64::INFINITY, 1.0, 1.0],
    ] {
        assert!(Ellipsoid::from_dims(d[0], d[1], d[2]).is_err());
        assert!(ProfileBody::peanut(d[0], d[1], d[2]).to_shape().is_err());
    }
    let msg = ProfileBody {
        asymmetry: 0.9,
        ..ProfileBody::peanut(1.0, 0.5, 0.4)
    }
    .to_shape()
    .err()
    .unwrap()
    .to_string();
    assert!(msg.contains("asymmetry"), "{msg}");
}
