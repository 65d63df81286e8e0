//! `clumpdem impact`: a single-sphere impact, measured and compared with Hertz theory.

use clumpdem::experiments::impact::{run_impact, ImpactConfig, Target};

/// Arguments of `clumpdem impact`.
#[derive(clap::Args)]
pub struct Args {
    /// Sphere radius (m).
    #[arg(long)]
    radius: f64,
    /// Sphere density (kg/m^3).
    #[arg(long)]
    density: f64,
    /// Sphere Young's modulus (Pa).
    #[arg(long)]
    youngs: f64,
    /// Sphere Poisson's ratio.
    #[arg(long)]
    poisson: f64,
    /// Wall Young's modulus (Pa).
    #[arg(long, default_value_t = 1e20)]
    wall_youngs: f64,
    /// Wall Poisson's ratio.
    #[arg(long, default_value_t = 0.3)]
    wall_poisson: f64,
    /// Impact speed (m/s).
    #[arg(long)]
    speed: f64,
    /// Coefficient of restitution.
    #[arg(long, default_value_t = 1.0)]
    restitution: f64,
    /// Friction coefficient.
    #[arg(long, default_value_t = 0.0)]
    friction: f64,
    /// Impact angle from the normal (deg).
    #[arg(long, default_value_t = 0.0)]
    angle_deg: f64,
    /// Hit an identical sphere instead of the wall.
    #[arg(long)]
    sphere_target: bool,
    /// Time steps per Hertz contact duration.
    #[arg(long, default_value_t = 2000.0)]
    steps_per_contact: f64,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// Run `clumpdem impact`.
pub fn run(a: Args) -> anyhow::Result<()> {
    let cfg = ImpactConfig {
        radius: a.radius,
        density: a.density,
        youngs: a.youngs,
        poisson: a.poisson,
        wall_youngs: a.wall_youngs,
        wall_poisson: a.wall_poisson,
        speed: a.speed,
        restitution: a.restitution,
        friction: a.friction,
        angle_deg: a.angle_deg,
        target: if a.sphere_target {
            Target::Sphere
        } else {
            Target::Wall
        },
        steps_per_contact: a.steps_per_contact,
        ..ImpactConfig::default()
    };
    let r = run_impact(&cfg)?;
    if a.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!(
            "max overlap   {:.6e} m   (Hertz {:.6e})",
            r.max_overlap_m, r.hertz.max_overlap_m
        );
        println!(
            "max force     {:.6e} N   (Hertz {:.6e})",
            r.max_force_n, r.hertz.max_force_n
        );
        println!(
            "contact time  {:.6e} s   (Hertz {:.6e})",
            r.contact_time_s, r.hertz.contact_time_s
        );
        println!("restitution   {:.5}", r.restitution);
        if let (Some(t), Some(w)) = (r.tangential_restitution, r.rebound_angular_velocity) {
            println!("tangential restitution {t:.5}, rebound spin {w:.5} rad/s");
        }
    }
    Ok(())
}
