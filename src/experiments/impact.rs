//! Single-particle impact tests (Chung & Ooi 2011, tests 1-3 and oblique impact), compared
//! with analytic Hertz theory.

use nalgebra::UnitQuaternion;
use serde::{Deserialize, Serialize};

use crate::api::{Domain, Simulation, SimulationConfig};
use crate::clump::ClumpModel;
use crate::contact::law::RollingModel;
use crate::error::{check_positive, check_range, Result};
use crate::material::{hertz_contact_time, Interaction, Material};
use crate::world::{ContactOptions, Motion, WallShape};
use crate::Vec3;

/// What the sphere hits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Target {
    /// A flat wall of the wall material.
    Wall,
    /// An identical sphere moving the opposite way (relative speed = `speed`).
    Sphere,
}

/// One impact experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImpactConfig {
    /// Sphere radius (m).
    pub radius: f64,
    /// Sphere density (kg/m^3).
    pub density: f64,
    /// Sphere Young's modulus (Pa).
    pub youngs: f64,
    /// Sphere Poisson's ratio.
    pub poisson: f64,
    /// Wall Young's modulus (Pa).
    pub wall_youngs: f64,
    /// Wall Poisson's ratio.
    pub wall_poisson: f64,
    /// Impact speed (m/s): relative speed of approach.
    pub speed: f64,
    /// Coefficient of restitution.
    pub restitution: f64,
    /// Friction coefficient.
    pub friction: f64,
    /// Impact angle from the normal (deg).
    pub angle_deg: f64,
    /// Target.
    pub target: Target,
    /// Time steps per Hertz contact duration.
    pub steps_per_contact: f64,
    /// Contact-law options.
    #[serde(default)]
    pub options: ContactOptions,
}

impl Default for ImpactConfig {
    fn default() -> Self {
        // Chung & Ooi (2011) test 2, alumina sphere on a rigid wall
        ImpactConfig {
            radius: 0.0025,
            density: 4000.0,
            youngs: 3.8e11,
            poisson: 0.23,
            wall_youngs: 1.0e20,
            wall_poisson: 0.23,
            speed: 0.2,
            restitution: 1.0,
            friction: 0.0,
            angle_deg: 0.0,
            target: Target::Wall,
            steps_per_contact: 2000.0,
            options: ContactOptions::default(),
        }
    }
}

/// Measured and analytic figures of one impact.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImpactResult {
    /// Largest overlap (m).
    pub max_overlap_m: f64,
    /// Largest normal force (N).
    pub max_force_n: f64,
    /// Contact duration (s).
    pub contact_time_s: f64,
    /// Normal coefficient of restitution (rebound / impact normal speed).
    pub restitution: f64,
    /// Tangential restitution of the centre velocity (after / before), oblique impacts.
    pub tangential_restitution: Option<f64>,
    /// Rebound angular velocity (rad/s), oblique impacts.
    pub rebound_angular_velocity: Option<f64>,
    /// Hertz theory: the same figures for an elastic impact.
    pub hertz: HertzFigures,
    /// Time step used (s).
    pub time_step_s: f64,
}

/// Analytic Hertz figures of an elastic normal impact.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HertzFigures {
    /// delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5) (m).
    pub max_overlap_m: f64,
    /// F_max = 4/3 E* sqrt(R*) delta_max^(3/2) (N).
    pub max_force_n: f64,
    /// t_c = 2.9433 delta_max / v (s).
    pub contact_time_s: f64,
}

/// Hertz theory for an elastic impact of equivalent mass m*, radius R*, modulus E* at speed v.
pub fn hertz_impact(m_eff: f64, r_eff: f64, youngs_eff: f64, speed: f64) -> HertzFigures {
    let d = (15.0 * m_eff * speed * speed / (16.0 * youngs_eff * r_eff.sqrt())).powf(0.4);
    HertzFigures {
        max_overlap_m: d,
        max_force_n: 4.0 / 3.0 * youngs_eff * r_eff.sqrt() * d.powf(1.5),
        // 2 * integral_0^1 (1 - x^(5/2))^(-1/2) dx = 2 sqrt(pi) Gamma(7/5) / Gamma(9/10)
        contact_time_s: 2.943_275_184 * d / speed,
    }
}

impl ImpactConfig {
    /// Chung & Ooi (2011) test 1: two glass spheres (E 48 GPa, nu 0.2, 2800 kg/m^3, R 10 mm) at 10 m/s.
    pub fn chung_ooi_glass_spheres() -> Self {
        ImpactConfig {
            radius: 0.010,
            density: 2800.0,
            youngs: 4.8e10,
            poisson: 0.20,
            speed: 10.0,
            target: Target::Sphere,
            ..ImpactConfig::default()
        }
    }

    /// Chung & Ooi (2011) test 2, cast iron (E 100 GPa, nu 0.25, 7000 kg/m^3) on a rigid wall.
    pub fn chung_ooi_cast_iron() -> Self {
        ImpactConfig {
            youngs: 1.0e11,
            poisson: 0.25,
            density: 7000.0,
            ..ImpactConfig::default()
        }
    }

    /// Read a TOML config: any subset of the fields, over the defaults (unknown fields are
    /// errors).
    pub fn from_toml(text: &str) -> Result<Self> {
        crate::config::from_toml(text)
    }

    /// Check the fields; errors name the CLI flag (the config field with `-` for `_`).
    pub fn validate(&self) -> Result<()> {
        check_positive("radius", self.radius)?;
        check_positive("density", self.density)?;
        check_positive("youngs", self.youngs)?;
        check_positive("wall-youngs", self.wall_youngs)?;
        check_range("poisson", self.poisson, -1.0, 0.5, false, true)?;
        check_range("wall-poisson", self.wall_poisson, -1.0, 0.5, false, true)?;
        check_positive("speed", self.speed)?;
        check_range("restitution", self.restitution, 0.0, 1.0, false, true)?;
        check_range("friction", self.friction, 0.0, f64::INFINITY, true, false)?;
        check_range("angle-deg", self.angle_deg, 0.0, 90.0, true, false)?;
        check_range(
            "steps-per-contact",
            self.steps_per_contact,
            20.0,
            1e6,
            true,
            true,
        )
    }
}

impl crate::config::Config for ImpactConfig {
    const ROLE: &'static str = "impact config";
    fn validate(&self) -> Result<()> {
        ImpactConfig::validate(self)
    }
}

/// Run one impact and measure it.
pub fn run_impact(cfg: &ImpactConfig) -> Result<ImpactResult> {
    cfg.validate()?;
    let seed_mat = Material::from_youngs("sphere", cfg.density, cfg.youngs, cfg.poisson);
    let wall_mat = Material::from_youngs("wall", 1.0, cfg.wall_youngs, cfg.wall_poisson);
    let clump = ClumpModel::single_sphere(cfg.radius, cfg.density);
    let m = clump.mass;
    let (m_eff, r_eff, other) = match cfg.target {
        Target::Wall => (m, cfg.radius, &wall_mat),
        Target::Sphere => (0.5 * m, 0.5 * cfg.radius, &seed_mat),
    };
    let it = |a: &str, b: &str| Interaction {
        a: a.into(),
        b: b.into(),
        restitution: cfg.restitution,
        static_friction: cfg.friction,
        rolling_friction: 0.0,
        cohesion: 0.0,
    };
    let youngs_eff = crate::material::PairCoefficients::new(
        &seed_mat,
        other,
        &it("", ""),
        cfg.options.attractive,
    )
    .youngs_eff;
    let hertz = hertz_impact(m_eff, r_eff, youngs_eff, cfg.speed);
    let dt = hertz_contact_time(m_eff, r_eff, youngs_eff, cfg.speed) / cfg.steps_per_contact;
    let mut options = cfg.options;
    options.rolling.model = RollingModel::None;
    let mut world = Simulation::new(SimulationConfig {
        domain: Domain::laboratory(),
        time_step: dt,
        skin: 0.2 * cfg.radius,
        gravity: [0.0; 3],
        contact: options,
    })?;
    world.add_material(seed_mat)?;
    world.add_material(wall_mat)?;
    world.set_interaction(it("sphere", "sphere"))?;
    world.set_interaction(it("sphere", "wall"))?;
    let st = world.add_seed_type("sphere", clump, "sphere")?;
    let th = cfg.angle_deg.to_radians();
    let gap = 0.01 * cfg.radius;
    let q = UnitQuaternion::identity();
    match cfg.target {
        Target::Wall => {
            world.add_wall(
                "wall",
                WallShape::Plane {
                    point: Vec3::zeros(),
                    normal: Vec3::z(),
                    half_extents: None,
                },
                "wall",
                Motion::fixed(),
            )?;
            let v = Vec3::new(cfg.speed * th.sin(), 0.0, -cfg.speed * th.cos());
            world.add_seed(st, Vec3::new(0.0, 0.0, cfg.radius + gap), q, v)?;
        }
        Target::Sphere => {
            let v = Vec3::new(cfg.speed * th.sin(), 0.0, -cfg.speed * th.cos()) * 0.5;
            let h = cfg.radius + 0.5 * gap;
            world.add_seed(st, Vec3::new(0.0, 0.0, h), q, v)?;
            world.add_seed(st, Vec3::new(0.0, 0.0, -h), q, -v)?;
        }
    }
    let v0 = world.world().bodies.vel[0];
    let (mut max_overlap, mut max_force) = (0.0f64, 0.0f64);
    let (mut first, mut last) = (None, 0u64);
    let limit = (20.0 * cfg.steps_per_contact) as u64 + 1000;
    for _ in 0..limit {
        let s = world.step()?;
        if s.contacts + s.wall_contacts > 0 {
            first.get_or_insert(world.steps());
            last = world.steps();
            max_overlap = max_overlap.max(s.max_overlap);
            max_force = max_force.max(s.max_normal_force);
        } else if first.is_some() {
            break;
        }
    }
    let v1 = world.world().bodies.vel[0];
    let scale = match cfg.target {
        Target::Wall => 1.0,
        Target::Sphere => 2.0, // each sphere carries half the relative velocity
    };
    let (vn0, vn1) = (v0.z * scale, v1.z * scale);
    let oblique = cfg.angle_deg > 0.0;
    Ok(ImpactResult {
        max_overlap_m: max_overlap,
        max_force_n: max_force,
        contact_time_s: first.map_or(0.0, |f| (last - f + 1) as f64 * dt),
        restitution: -vn1 / vn0,
        tangential_restitution: oblique.then(|| v1.x / v0.x),
        rebound_angular_velocity: oblique.then(|| world.world().bodies.omega[0].norm()),
        hertz,
        time_step_s: dt,
    })
}
