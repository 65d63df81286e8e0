//! Prints the verification table (measured vs analytic Hertz) of docs/verification.md:
//! Chung & Ooi (2011) tests 1-3 and the oblique gross-sliding impact.
//!
//! `cargo run --release --example verification`

use clumpdem::experiments::impact::{run_impact, ImpactConfig};

fn row(name: &str, q: &str, got: f64, want: f64) {
    println!(
        "| {name} | {q} | {got:.6e} | {want:.6e} | {:+.3} % |",
        100.0 * (got - want) / want
    );
}

fn main() -> anyhow::Result<()> {
    println!("| test | quantity | clumpdem | analytic | error |\n|---|---|---|---|---|");
    let cases = [
        (
            "1: glass spheres, 10 m/s",
            ImpactConfig::chung_ooi_glass_spheres(),
        ),
        ("2: alumina on rigid wall, 0.2 m/s", ImpactConfig::default()),
        (
            "2: cast iron on rigid wall, 0.2 m/s",
            ImpactConfig::chung_ooi_cast_iron(),
        ),
    ];
    for (name, cfg) in &cases {
        let r = run_impact(cfg)?;
        row(
            name,
            "max overlap (m)",
            r.max_overlap_m,
            r.hertz.max_overlap_m,
        );
        row(name, "max force (N)", r.max_force_n, r.hertz.max_force_n);
        row(
            name,
            "contact time (s)",
            r.contact_time_s,
            r.hertz.contact_time_s,
        );
    }
    for e in [0.3, 0.5, 0.7, 0.9, 0.95] {
        let r = run_impact(&ImpactConfig {
            restitution: e,
            ..ImpactConfig::default()
        })?;
        row(
            "3: alumina, wall",
            &format!("restitution, e = {e}"),
            r.restitution,
            e,
        );
    }
    let (mu, e, v) = (0.1, 0.6, 3.9);
    for theta in [45.0f64, 60.0, 75.0, 85.0] {
        let cfg = ImpactConfig {
            restitution: e,
            friction: mu,
            angle_deg: theta,
            speed: v,
            ..ImpactConfig::default()
        };
        let r = run_impact(&cfg)?;
        let th = theta.to_radians();
        row(
            &format!("oblique {theta} deg"),
            "tangential restitution",
            r.tangential_restitution.unwrap(),
            1.0 - mu * (1.0 + e) / th.tan(),
        );
        row(
            &format!("oblique {theta} deg"),
            "rebound spin (rad/s)",
            r.rebound_angular_velocity.unwrap(),
            2.5 * mu * (1.0 + e) * v * th.cos() / cfg.radius,
        );
    }
    Ok(())
}
