//! Filling: exact counts, fidelity improving with count, determinism, shipped peanut models.

mod common;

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
    // regression: the shipped file is what the builder makes now (its geometry is checked
    // independently in `shipped_peanut_models_against_monte_carlo_and_table_1`)
    assert_eq!(
        ta,
        shipped_peanut_csv(368).unwrap(),
        "rerun the peanut_clumps example"
    );
}

/// Each shipped peanut model against a Monte Carlo integration of the union of its spheres
/// done here (ChaCha8 points in the bounding box): the recorded mass is Table 1's density
/// times the union volume (within 4 standard errors of the estimate), the centre of mass is
/// at the origin (4 standard errors), the principal moments match the sampled union's (1.5 %:
/// about 5 times the sampling error of a second moment with 2e5 points inside); and the
/// clump's extents are Table 1's L x B x W, from inside: no more than the printed size (the
/// shell spheres are tangent to the shape from inside, 1 um) and within 0.6 mm of it
/// (a shell sphere's radius is about 1 mm for the coarsest model).
#[test]
fn shipped_peanut_models_against_monte_carlo_and_table_1() {
    use clumpdem::clump::peanut::{PAPER_DENSITY, PAPER_DIMS_MM};
    for (k, n) in PAPER_COUNTS.into_iter().enumerate() {
        let m = peanut_model(n).unwrap();
        let mc = common::union_monte_carlo(&m.spheres, 400_000, 11 + k as u64);
        let mass = PAPER_DENSITY * mc.volume;
        let se = PAPER_DENSITY * mc.volume_se;
        assert!(
            (m.mass - mass).abs() < 4.0 * se,
            "{n}: {} vs {mass} +- {se}",
            m.mass
        );
        let hits = mc.volume / (mc.box_size.iter().product::<f64>()) * 400_000.0;
        for a in 0..3 {
            let sd = (mc.second[a][a] / mc.volume / hits).sqrt();
            assert!(
                mc.centroid[a].abs() < 4.0 * sd,
                "{n}: centroid {:?}",
                mc.centroid
            );
        }
        let i = common::union_mc_inertia(&mc, PAPER_DENSITY);
        for a in 0..3 {
            let rel = m.principal_inertia[a] / i[a] - 1.0;
            assert!(rel.abs() < 0.015, "{n}: axis {a} {:.3} %", 100.0 * rel);
        }
        for a in 0..3 {
            let hi = m
                .spheres
                .iter()
                .map(|s| s.center[a] + s.radius)
                .fold(f64::MIN, f64::max);
            let lo = m
                .spheres
                .iter()
                .map(|s| s.center[a] - s.radius)
                .fold(f64::MAX, f64::min);
            let size_mm = 1e3 * (hi - lo);
            assert!(
                size_mm <= PAPER_DIMS_MM[a] + 1e-3 && size_mm > PAPER_DIMS_MM[a] - 0.6,
                "{n}: axis {a} {size_mm} mm vs {} mm",
                PAPER_DIMS_MM[a]
            );
        }
    }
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
