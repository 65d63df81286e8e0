//! The angle measurement on synthetic cones of known angle: both methods within 0.5 deg.

use clumpdem::measure::synthetic::ConeSpec;
use clumpdem::measure::{measure_pile, MeasureConfig, Measurement};

/// Tolerance of the issue: measured angle within 0.5 deg of the truth.
const TOL_DEG: f64 = 0.5;

/// The three cones of the issue (angle, base radius): base radius chosen so the pile is 30-50 mm high.
const CONES: [(f64, f64); 3] = [(20.0, 0.09), (30.0, 0.075), (40.0, 0.06)];

fn measure(spec: &ConeSpec) -> Measurement {
    let cfg = MeasureConfig {
        plate_z_m: spec.plate_z_m,
        ..Default::default()
    };
    measure_pile(&spec.spheres(), &cfg).unwrap()
}

fn assert_close(what: &str, measured: f64, truth: f64, tol: f64) {
    assert!(
        (measured - truth).abs() <= tol,
        "{what}: measured {measured:.3} deg, truth {truth:.3} deg, tolerance {tol} deg"
    );
}

#[test]
fn cones_20_30_40_deg_both_methods() {
    for (angle, radius) in CONES {
        let spec = ConeSpec {
            angle_deg: angle,
            base_radius_m: radius,
            ..Default::default()
        };
        let m = measure(&spec);
        assert_close("silhouette", m.angle_deg, angle, TOL_DEG);
        assert_close("surface", m.surface.angle_deg, angle, TOL_DEG);
        assert_eq!(m.angles_by_view.len(), 8);
        for v in &m.views {
            assert_close("one flank", v.left.angle_deg, angle, 1.0);
            assert_close("one flank", v.right.angle_deg, angle, 1.0);
        }
        assert!(m.angle_sd_deg < 0.5, "sd {}", m.angle_sd_deg);
        // Height and base radius of the sphere envelope: the cone minus a sphere-radius skin.
        let skin = spec.sphere_radius_m / angle.to_radians().cos() - spec.sphere_radius_m;
        let h_env = spec.height_m() - skin;
        assert!(
            (m.pile_height_m - h_env).abs() < 1.5e-3,
            "height {}",
            m.pile_height_m
        );
        let r_env = h_env / angle.to_radians().tan();
        assert!(
            (m.pile_base_radius_m - r_env).abs() < 2e-3,
            "radius {}",
            m.pile_base_radius_m
        );
    }
}

#[test]
fn elliptic_cone_follows_the_azimuth() {
    let spec = ConeSpec {
        angle_deg: 30.0,
        base_radius_m: 0.07,
        aspect: 1.25,
        ..Default::default()
    };
    let m = measure(&spec);
    let mut truths = Vec::new();
    for v in &m.views {
        let truth = spec.silhouette_angle_deg(v.azimuth_deg.to_radians());
        assert_close("view", v.angle_deg, truth, TOL_DEG);
        truths.push(truth);
    }
    let spread = truths.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - truths.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(
        spread > 4.0,
        "the test needs clearly different views: {spread}"
    );
    assert_close("silhouette mean", m.angle_deg, mean(&truths), TOL_DEG);
    let n = m.surface.angles_by_sector.len();
    let sector = std::f64::consts::TAU / n as f64;
    let sector_truth: Vec<f64> = (0..n)
        .map(|k| {
            let (a, b) = (k as f64 * sector, (k + 1) as f64 * sector);
            spec.surface_fit_angle_deg(a, b, 0.15, 0.85)
        })
        .collect();
    assert_close(
        "surface mean",
        m.surface.angle_deg,
        mean(&sector_truth),
        TOL_DEG,
    );
    for (k, (a, t)) in m
        .surface
        .angles_by_sector
        .iter()
        .zip(&sector_truth)
        .enumerate()
    {
        assert_close(&format!("surface sector {k}"), *a, *t, 1.0);
    }
}

#[test]
fn bumpy_polydisperse_cone() {
    // Bumps of 0.5 mm amplitude, 10-30 mm wavelength; larger bumps bias the silhouette low
    // (the outline is the maximum along each line of sight), see docs/measure.md.
    let spec = ConeSpec {
        angle_deg: 30.0,
        base_radius_m: 0.075,
        bump_m: 0.5e-3,
        radius_spread: 0.3,
        seed: 7,
        ..Default::default()
    };
    let m = measure(&spec);
    assert_close("silhouette", m.angle_deg, 30.0, TOL_DEG);
    assert_close("surface", m.surface.angle_deg, 30.0, TOL_DEG);
}

#[test]
fn measurement_can_tell_one_degree() {
    // The test above would pass for any answer near 30; this one checks the measurement moves.
    let at = |a: f64| {
        measure(&ConeSpec {
            angle_deg: a,
            ..Default::default()
        })
    };
    let (lo, hi) = (at(29.0), at(31.0));
    assert!(hi.angle_deg - lo.angle_deg > 1.5 && hi.angle_deg - lo.angle_deg < 2.5);
    let ds = hi.surface.angle_deg - lo.surface.angle_deg;
    assert!(ds > 1.5 && ds < 2.5, "{ds}");
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}
