//! Verification against analytic Hertz theory: Chung & Ooi (2011) tests 1-3 and oblique
//! impacts in the gross-sliding regime. Tolerances as stated in each test.

use clumpdem::experiments::impact::{run_impact, ImpactConfig, Target};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn assert_hertz(cfg: &ImpactConfig, tol: f64) {
    let r = run_impact(cfg).unwrap();
    let h = r.hertz;
    assert!(
        rel(r.max_overlap_m, h.max_overlap_m) < tol,
        "overlap {} vs {}",
        r.max_overlap_m,
        h.max_overlap_m
    );
    assert!(
        rel(r.max_force_n, h.max_force_n) < tol,
        "force {} vs {}",
        r.max_force_n,
        h.max_force_n
    );
    assert!(
        rel(r.contact_time_s, h.contact_time_s) < tol,
        "duration {} vs {}",
        r.contact_time_s,
        h.contact_time_s
    );
    assert!(
        rel(r.restitution, 1.0) < tol,
        "elastic restitution {}",
        r.restitution
    );
}

/// Chung & Ooi test 1: two identical glass spheres, elastic normal impact (1 %).
#[test]
fn test1_sphere_sphere_elastic() {
    let cfg = ImpactConfig::chung_ooi_glass_spheres();
    assert_hertz(&cfg, 0.01);
}

/// Chung & Ooi test 2: alumina and cast-iron spheres on a rigid wall at 0.2 m/s (1 %).
#[test]
fn test2_sphere_wall_elastic() {
    let alumina = ImpactConfig::default();
    assert_hertz(&alumina, 0.01);
    let cast_iron = ImpactConfig::chung_ooi_cast_iron();
    assert_hertz(&cast_iron, 0.01);
}

/// Chung & Ooi test 3: the restitution obtained equals the one entered, e in [0.3, 0.95] (2 %),
/// on a wall and between spheres, independent of speed.
#[test]
fn test3_restitution_equals_input() {
    for e in [0.3, 0.45, 0.6, 0.75, 0.9, 0.95] {
        for (target, speed) in [
            (Target::Wall, 0.2),
            (Target::Wall, 3.9),
            (Target::Sphere, 1.0),
        ] {
            let cfg = ImpactConfig {
                restitution: e,
                target,
                speed,
                steps_per_contact: 500.0,
                ..ImpactConfig::default()
            };
            let r = run_impact(&cfg).unwrap();
            assert!(
                rel(r.restitution, e) < 0.02,
                "e={e} {target:?} v={speed}: got {}",
                r.restitution
            );
        }
    }
}

/// Oblique impact, gross sliding: tangential restitution 1 - mu (1+e) cot(theta) and rebound
/// spin 2.5 mu (1+e) v_n / R (2 %).
#[test]
fn oblique_gross_sliding() {
    let (mu, e, v) = (0.1, 0.6, 3.9);
    for theta in [45.0f64, 60.0, 75.0, 85.0] {
        let cfg = ImpactConfig {
            restitution: e,
            friction: mu,
            angle_deg: theta,
            speed: v,
            steps_per_contact: 500.0,
            ..ImpactConfig::default()
        };
        let r = run_impact(&cfg).unwrap();
        let th = theta.to_radians();
        let et = 1.0 - mu * (1.0 + e) / th.tan();
        let w = 2.5 * mu * (1.0 + e) * v * th.cos() / cfg.radius;
        let got_et = r.tangential_restitution.unwrap();
        let got_w = r.rebound_angular_velocity.unwrap();
        assert!(
            rel(got_et, et) < 0.02,
            "theta {theta}: e_t {got_et} vs {et}"
        );
        assert!(rel(got_w, w) < 0.02, "theta {theta}: spin {got_w} vs {w}");
    }
}

/// Bad input names the flag and its range.
#[test]
fn bad_impact_input_names_field() {
    let cfg = ImpactConfig {
        restitution: 1.5,
        ..ImpactConfig::default()
    };
    let e = run_impact(&cfg).unwrap_err().to_string();
    assert!(e.contains("restitution") && e.contains("(0, 1]"), "{e}");
    let cfg = ImpactConfig {
        poisson: 0.6,
        ..ImpactConfig::default()
    };
    assert!(run_impact(&cfg)
        .unwrap_err()
        .to_string()
        .contains("poisson"));
}
