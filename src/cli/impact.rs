//! `clumpdem impact`: a single-sphere impact, measured and compared with Hertz theory.

use super::{outln, with_default, ConfigArgs};
use clumpdem::experiments::impact::{run_impact, ImpactConfig, Target};

/// The default config (Chung & Ooi test 2: alumina on a rigid wall), for the flags' help.
fn d() -> ImpactConfig {
    ImpactConfig::default()
}

/// Arguments of `clumpdem impact` (every value defaults to Chung & Ooi's test 2, alumina on a
/// rigid wall; `clumpdem config impact` prints them all).
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    cfg: ConfigArgs,
    #[arg(long, value_name = "M", allow_negative_numbers = true,
        help = with_default("Sphere radius (m)", d().radius))]
    radius: Option<f64>,
    #[arg(long, value_name = "KG_M3", allow_negative_numbers = true,
        help = with_default("Sphere density (kg/m^3)", d().density))]
    density: Option<f64>,
    #[arg(long, value_name = "PA", allow_negative_numbers = true,
        help = with_default("Sphere Young's modulus (Pa)", d().youngs))]
    youngs: Option<f64>,
    #[arg(long, value_name = "NU", allow_negative_numbers = true,
        help = with_default("Sphere Poisson's ratio, in (-1, 0.5]", d().poisson))]
    poisson: Option<f64>,
    #[arg(long, value_name = "PA", allow_negative_numbers = true,
        help = with_default("Wall Young's modulus (Pa)", d().wall_youngs))]
    wall_youngs: Option<f64>,
    #[arg(long, value_name = "NU", allow_negative_numbers = true,
        help = with_default("Wall Poisson's ratio, in (-1, 0.5]", d().wall_poisson))]
    wall_poisson: Option<f64>,
    #[arg(long, value_name = "M_S", allow_negative_numbers = true,
        help = with_default("Impact speed (m/s)", d().speed))]
    speed: Option<f64>,
    #[arg(long, value_name = "E", allow_negative_numbers = true,
        help = with_default("Coefficient of restitution, in (0, 1]", d().restitution))]
    restitution: Option<f64>,
    #[arg(long, value_name = "MU", allow_negative_numbers = true,
        help = with_default("Friction coefficient, >= 0", d().friction))]
    friction: Option<f64>,
    #[arg(long, value_name = "DEG", allow_negative_numbers = true,
        help = with_default("Impact angle from the normal (deg), in [0, 90)", d().angle_deg))]
    angle_deg: Option<f64>,
    /// Hit an identical sphere instead of the wall (config: target = "sphere").
    #[arg(long)]
    sphere_target: bool,
    #[arg(long, value_name = "N", allow_negative_numbers = true,
        help = with_default("Time steps per Hertz contact duration, in [20, 1e6]", d().steps_per_contact))]
    steps_per_contact: Option<f64>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// Run `clumpdem impact`.
pub fn run(a: Args) -> anyhow::Result<()> {
    let cfg = a.cfg.resolve(&ImpactConfig::default(), |c| {
        let set = |slot: &mut f64, v: Option<f64>| {
            if let Some(v) = v {
                *slot = v;
            }
        };
        set(&mut c.radius, a.radius);
        set(&mut c.density, a.density);
        set(&mut c.youngs, a.youngs);
        set(&mut c.poisson, a.poisson);
        set(&mut c.wall_youngs, a.wall_youngs);
        set(&mut c.wall_poisson, a.wall_poisson);
        set(&mut c.speed, a.speed);
        set(&mut c.restitution, a.restitution);
        set(&mut c.friction, a.friction);
        set(&mut c.angle_deg, a.angle_deg);
        set(&mut c.steps_per_contact, a.steps_per_contact);
        if a.sphere_target {
            c.target = Target::Sphere;
        }
        Ok(())
    })?;
    if a.cfg.print(&cfg)? {
        return Ok(());
    }
    let r = run_impact(&cfg)?;
    if a.json {
        outln!("{}", serde_json::to_string(&r)?);
    } else {
        outln!(
            "max overlap   {:.6e} m   (Hertz {:.6e})",
            r.max_overlap_m,
            r.hertz.max_overlap_m
        );
        outln!(
            "max force     {:.6e} N   (Hertz {:.6e})",
            r.max_force_n,
            r.hertz.max_force_n
        );
        outln!(
            "contact time  {:.6e} s   (Hertz {:.6e})",
            r.contact_time_s,
            r.hertz.contact_time_s
        );
        outln!("restitution   {:.5}", r.restitution);
        if let (Some(t), Some(w)) = (r.tangential_restitution, r.rebound_angular_velocity) {
            outln!("tangential restitution {t:.5}, rebound spin {w:.5} rad/s");
        }
    }
    Ok(())
}
