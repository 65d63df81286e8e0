//! Hopper discharge: a flat-bottomed cylindrical steel hopper with a circular orifice in its
//! bottom plate. The seeds are placed on a jittered lattice with random orientations, settle on
//! a gate that closes the orifice, the gate drops away, and the mass flow rate of the seeds
//! leaving through the orifice is measured over a steady window and set against Beverloo's
//! correlation W = C rho_b sqrt(g) (D - k d)^(5/2) (Beverloo, Leniger and van de Velde 1961,
//! Chem. Eng. Sci. 15, 260), with the bulk density rho_b measured in the settled bed.
//!
//! Built on [`crate::api::Simulation`] only. Frame: the hopper axis is the z axis, the bottom
//! plate lies in z = 0, the seeds sit above it. See `docs/hopper.md`.

use std::f64::consts::PI;

use nalgebra::{Quaternion, UnitQuaternion, Vector4};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::api::{
    Domain, MeshOptions, Motion, PartId, PhaseTimes, SeedTypeId, Simulation, SimulationConfig,
    StepStats, WallShape,
};
use crate::clump::ClumpModel;
use crate::error::{check_positive, check_range, Error, Result};
use crate::material::{seed_wall_time_step, Interaction, Material, TimeStepConfig};
use crate::world::ContactOptions;
use crate::Vec3;

/// The calibrated parameter set the hopper's materials, interactions, time step, skin and
/// contact law come from.
const CALIBRATED_PRESET: &str = include_str!("../../assets/presets/peanut368_calibrated.toml");

/// The seed model of a hopper run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum HopperClump {
    /// The coarse chain peanut (`ClumpModel::chain_peanut`) of this many spheres.
    Chain {
        /// Number of spheres (>= 2).
        spheres: usize,
    },
    /// The shipped peanut model of this many spheres (368, 607, 1176, 2823, 9772).
    Peanut {
        /// Number of spheres.
        spheres: usize,
    },
    /// A single sphere of the seed material's density.
    Sphere {
        /// Diameter (m).
        diameter: f64,
    },
}

impl HopperClump {
    /// Parse `chain-N`, `peanut-N` or `sphere-D` (D in millimetres).
    pub fn parse(text: &str) -> Result<Self> {
        let bad = || {
            Error::invalid(format!(
                "clump `{text}`: expected chain-N (N >= 2), peanut-N (N spheres) or sphere-D (D in mm)"
            ))
        };
        let (kind, n) = text.split_once('-').ok_or_else(bad)?;
        match kind {
            "chain" => Ok(HopperClump::Chain {
                spheres: n.parse().map_err(|_| bad())?,
            }),
            "peanut" => Ok(HopperClump::Peanut {
                spheres: n.parse().map_err(|_| bad())?,
            }),
            "sphere" => Ok(HopperClump::Sphere {
                diameter: 1e-3 * n.parse::<f64>().map_err(|_| bad())?,
            }),
            _ => Err(bad()),
        }
    }

    /// The clump model, in its principal frame, of a seed material of `density` (kg/m^3).
    pub fn model(&self, density: f64) -> Result<ClumpModel> {
        match self {
            HopperClump::Chain { spheres } => {
                if *spheres < 2 {
                    return Err(Error::invalid(format!(
                        "clump.spheres: a chain needs at least 2 spheres, got {spheres}"
                    )));
                }
                Ok(ClumpModel::chain_peanut(*spheres))
            }
            HopperClump::Peanut { spheres } => crate::clump::peanut_model(*spheres),
            HopperClump::Sphere { diameter } => {
                check_range("clump.diameter", *diameter, 1e-4, 0.05, true, true)?;
                Ok(ClumpModel::single_sphere(0.5 * diameter, density))
            }
        }
    }
}

/// The hopper: a vertical steel cylinder on a bottom plate with a central orifice.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HopperGeometry {
    /// Inner diameter of the cylinder (m).
    pub diameter: f64,
    /// Height of the cylinder above the bottom plate (m).
    pub height: f64,
    /// Diameter of the orifice in the bottom plate (m).
    pub orifice_diameter: f64,
    /// Segments of the polygon approximating the orifice and plate circles.
    pub segments: usize,
}

/// The jittered lattice the seeds start on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LatticeConfig {
    /// Lattice spacing as a multiple of the seed's width (the diameter of the capsule
    /// enclosing its spheres).
    pub spacing: f64,
    /// Random shift of a seed from its lattice point, as a fraction of the spacing (each axis).
    pub jitter: f64,
    /// Random orientations tried per lattice point before it is left empty.
    pub attempts: usize,
}

/// The constants of Beverloo's correlation the measured rate is compared with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeverlooConstants {
    /// Discharge coefficient C (published 0.55-0.65 for spheres).
    pub c: f64,
    /// Empty-annulus coefficient k (published 1.2-3 for spheres; larger for elongated seeds).
    pub k: f64,
}

/// The whole experiment (defaults: the calibrated peanut set of
/// `assets/presets/peanut368_calibrated.toml`, 4,500 chain-11 seeds).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HopperConfig {
    /// Number of seeds.
    pub seeds: usize,
    /// The seed model.
    pub clump: HopperClump,
    /// Seed material.
    pub seed_material: Material,
    /// Hopper and gate material.
    pub steel: Material,
    /// Seed-seed interaction.
    pub seed_seed: Interaction,
    /// Seed-steel interaction.
    pub seed_steel: Interaction,
    /// Time step rule.
    pub time_step: TimeStepConfig,
    /// Verlet skin as a fraction of the smallest surface-sphere radius.
    pub skin_fraction: f64,
    /// Contact-law options (the calibrated set with sleeping off: the bed flows).
    pub contact: ContactOptions,
    /// The hopper.
    pub hopper: HopperGeometry,
    /// The starting lattice.
    pub lattice: LatticeConfig,
    /// Time the seeds settle on the closed gate before it opens (s).
    pub settle_time: f64,
    /// Speed at which the gate drops away from the orifice (m/s); it travels for 0.05 s.
    pub gate_speed: f64,
    /// Time after the opening before the flow counts as steady (s).
    pub flow_start: f64,
    /// Length of the steady window the rate is averaged over (s).
    pub flow_window: f64,
    /// Depth below the plate at which a seed counts as discharged and is removed (m).
    pub exit_depth: f64,
    /// Beverloo constants for the comparison.
    pub beverloo: BeverlooConstants,
    /// Random seed of the lattice jitter and orientations.
    pub seed: u64,
}

impl Default for HopperConfig {
    fn default() -> Self {
        HopperConfig::for_seeds(4500, HopperClump::Chain { spheres: 11 })
    }
}

impl crate::config::Config for HopperConfig {
    const ROLE: &'static str = "hopper config";
    fn validate(&self) -> Result<()> {
        HopperConfig::validate(self)
    }
}

/// Gap between the bottom plate and the closed gate below it (m).
const GATE_GAP: f64 = 2e-4;
/// Time the gate travels once opened (s).
const GATE_TRAVEL_TIME: f64 = 0.05;
/// Assumed solid fraction of the settled bed when sizing a hopper.
const SIZING_SOLID_FRACTION: f64 = 0.55;

impl HopperConfig {
    /// The calibrated parameter set with a hopper sized for `seeds` seeds of `clump`: the
    /// settled bed about as tall as the hopper is wide (diameter at least twice the orifice),
    /// the orifice six volume-equivalent diameters (never arching), the cylinder tall enough
    /// for the starting lattice.
    pub fn for_seeds(seeds: usize, clump: HopperClump) -> Self {
        let preset = crate::experiments::repose::ReposeConfig::from_toml(CALIBRATED_PRESET)
            .expect("the shipped calibrated preset loads");
        let mut contact = preset.contact;
        contact.sleep.speed = 0.0;
        let mut cfg = HopperConfig {
            seeds,
            clump,
            seed_material: preset.seed_material,
            steel: preset.steel,
            seed_seed: preset.seed_seed,
            seed_steel: preset.seed_steel,
            time_step: preset.time_step,
            skin_fraction: preset.skin_fraction,
            contact,
            hopper: HopperGeometry {
                diameter: 0.1,
                height: 0.2,
                orifice_diameter: 0.06,
                segments: 96,
            },
            lattice: LatticeConfig {
                spacing: 1.5,
                jitter: 0.05,
                attempts: 30,
            },
            settle_time: 0.3,
            gate_speed: 5.0,
            flow_start: 0.1,
            flow_window: 0.2,
            exit_depth: 0.03,
            beverloo: BeverlooConstants { c: 0.58, k: 1.5 },
            seed: 1,
        };
        if let Ok(model) = cfg.clump.model(cfg.seed_material.density) {
            cfg.size_hopper(&model);
        }
        cfg
    }

    /// Size the hopper for the seeds (see [`HopperConfig::for_seeds`]).
    pub fn size_hopper(&mut self, model: &ClumpModel) {
        let d = volume_equivalent_diameter(model, self.seed_material.density);
        let bed =
            self.seeds as f64 * model.mass / self.seed_material.density / SIZING_SOLID_FRACTION;
        let orifice = 6.0 * d;
        let diameter = (4.0 * bed / PI).cbrt().max(2.0 * orifice);
        let cap = Capsule::enclosing(model);
        let a = self.lattice.spacing * 2.0 * cap.radius;
        let per_layer = (PI / 4.0 * ((diameter - 2.0 * cap.reach()) / a).powi(2)).max(1.0);
        let layers = (self.seeds as f64 / (0.7 * per_layer)).ceil();
        self.hopper.diameter = diameter;
        self.hopper.orifice_diameter = orifice;
        self.hopper.height = layers * a + 2.0 * cap.reach() + a;
        if matches!(self.clump, HopperClump::Sphere { .. }) {
            self.lattice.spacing = 1.1;
        }
    }

    /// Read a TOML config: any subset of the fields, over the defaults (unknown fields are
    /// errors).
    pub fn from_toml(text: &str) -> Result<Self> {
        crate::config::from_toml(text)
    }

    /// Check every field; errors name the field and its allowed range.
    pub fn validate(&self) -> Result<()> {
        check_range("seeds", self.seeds as f64, 1.0, 1e6, true, true)?;
        self.seed_material.validate("seed_material")?;
        self.steel.validate("steel")?;
        check_range("skin_fraction", self.skin_fraction, 0.0, 2.0, false, true)?;
        self.contact.validate("contact")?;
        let h = &self.hopper;
        check_range("hopper.diameter", h.diameter, 0.005, 5.0, true, true)?;
        check_range("hopper.height", h.height, 0.005, 20.0, true, true)?;
        check_range(
            "hopper.orifice_diameter",
            h.orifice_diameter,
            0.0,
            0.9 * h.diameter,
            false,
            true,
        )?;
        check_range(
            "hopper.segments",
            h.segments as f64,
            12.0,
            4096.0,
            true,
            true,
        )?;
        check_range(
            "lattice.spacing",
            self.lattice.spacing,
            1.0,
            4.0,
            true,
            true,
        )?;
        check_range("lattice.jitter", self.lattice.jitter, 0.0, 0.25, true, true)?;
        check_range(
            "lattice.attempts",
            self.lattice.attempts as f64,
            1.0,
            1000.0,
            true,
            true,
        )?;
        check_range("settle_time", self.settle_time, 0.0, 10.0, true, true)?;
        check_range("gate_speed", self.gate_speed, 0.5, 100.0, true, true)?;
        check_range("flow_start", self.flow_start, 0.0, 10.0, true, true)?;
        check_range("flow_window", self.flow_window, 0.0, 100.0, false, true)?;
        check_positive("exit_depth", self.exit_depth)?;
        check_range("beverloo.c", self.beverloo.c, 0.3, 1.0, true, true)?;
        check_range("beverloo.k", self.beverloo.k, 0.0, 5.0, true, true)?;
        let model = self.clump.model(self.seed_material.density)?;
        let d = volume_equivalent_diameter(&model, self.seed_material.density);
        if self.hopper.orifice_diameter <= self.beverloo.k * d {
            return Err(Error::invalid(format!(
                "hopper.orifice_diameter: must exceed k d = {:.4} m (k = {}, d = {:.4} m the seed's volume-equivalent diameter), got {} m",
                self.beverloo.k * d,
                self.beverloo.k,
                d,
                self.hopper.orifice_diameter
            )));
        }
        Ok(())
    }

    /// Time at which the gate starts to drop (s).
    pub fn opening_time(&self) -> f64 {
        self.settle_time
    }

    /// The steady window (from, to) in simulated time (s).
    pub fn window(&self) -> (f64, f64) {
        let t0 = self.opening_time() + self.flow_start;
        (t0, t0 + self.flow_window)
    }
}

/// Diameter of the sphere of the clump's volume, d_v = (6 m / (pi rho))^(1/3) (m): the size of
/// a non-spherical seed in Beverloo's correlation (the sieve-free size measure of the seed's
/// solid volume; for a sphere it is the diameter).
pub fn volume_equivalent_diameter(model: &ClumpModel, density: f64) -> f64 {
    (6.0 * model.mass / (PI * density)).cbrt()
}

/// Beverloo's mass flow rate W = C rho_b sqrt(g) (D - k d)^(5/2) (kg/s) (Beverloo et al.
/// 1961, eq. 9 in Nedderman's form); 0 when D <= k d.
pub fn beverloo_rate(c: f64, k: f64, bulk_density: f64, g: f64, orifice: f64, d: f64) -> f64 {
    let free = (orifice - k * d).max(0.0);
    c * bulk_density * g.sqrt() * free.powf(2.5)
}

/// A capsule (segment from -half_length to +half_length along `axis`, radius `radius`)
/// enclosing every sphere of a clump, in its body frame: the proxy of the lattice's overlap
/// test.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Capsule {
    axis: Vec3,
    half_length: f64,
    radius: f64,
}

impl Capsule {
    /// The capsule along the clump's longest body axis that encloses all its spheres.
    fn enclosing(model: &ClumpModel) -> Self {
        let h = model.half_extents();
        let k = (0..3).fold(0, |m, i| if h[i] > h[m] { i } else { m });
        let axis = Vec3::ith(k, 1.0);
        let parts: Vec<(f64, f64, f64)> = model
            .spheres
            .iter()
            .map(|s| {
                let c = Vec3::from(s.center);
                let along = c.dot(&axis);
                ((c - axis * along).norm(), along.abs(), s.radius)
            })
            .collect();
        let radius = parts.iter().map(|p| p.0 + p.2).fold(0.0, f64::max);
        // a sphere at |s| beyond the segment's end is inside when
        // (|s| - L)^2 + rho_s^2 <= (radius - r)^2
        let half_length = parts
            .iter()
            .map(|&(rho, s, r)| s - ((radius - r).powi(2) - rho * rho).max(0.0).sqrt())
            .fold(0.0, f64::max);
        Capsule {
            axis,
            half_length,
            radius,
        }
    }

    /// Largest distance of a capsule point from the centre (m).
    fn reach(&self) -> f64 {
        self.half_length + self.radius
    }

    /// The world end points of the segment at `p` turned by `q`.
    fn ends(&self, p: &Vec3, q: &UnitQuaternion<f64>) -> (Vec3, Vec3) {
        let a = q * self.axis * self.half_length;
        (p - a, p + a)
    }
}

/// Distance between segments [p1, q1] and [p2, q2] (Ericson, Real-Time Collision Detection,
/// section 5.1.9).
fn segment_distance(p1: &Vec3, q1: &Vec3, p2: &Vec3, q2: &Vec3) -> f64 {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.norm_squared(), d2.norm_squared(), d2.dot(&r));
    let eps = 1e-24;
    let (s, t) = if a <= eps && e <= eps {
        (0.0, 0.0)
    } else if a <= eps {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= eps {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let s = if denom > eps {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let t = (b * s + f) / e;
            if t < 0.0 {
                ((-c / a).clamp(0.0, 1.0), 0.0)
            } else if t > 1.0 {
                (((b - c) / a).clamp(0.0, 1.0), 1.0)
            } else {
                (s, t)
            }
        }
    };
    ((p1 + d1 * s) - (p2 + d2 * t)).norm()
}

/// A uniformly random rotation (Shoemake: a normalised 4-vector drawn uniformly in the ball).
fn random_rotation(rng: &mut impl Rng) -> UnitQuaternion<f64> {
    loop {
        let v = Vector4::from_fn(|_, _| rng.gen::<f64>() - 0.5);
        let n = v.norm();
        if n > 1e-3 && n <= 0.5 {
            return UnitQuaternion::from_quaternion(Quaternion::new(v[3], v[0], v[1], v[2]));
        }
    }
}

/// Triangles of the flat ring from radius `inner` to `outer` in the plane z = `z`, normals up,
/// `segments` around.
pub fn annulus_triangles(inner: f64, outer: f64, z: f64, segments: usize) -> Vec<[Vec3; 3]> {
    let at = |r: f64, k: usize| {
        let a = 2.0 * PI * (k % segments) as f64 / segments as f64;
        Vec3::new(r * a.cos(), r * a.sin(), z)
    };
    (0..segments)
        .flat_map(|k| {
            let (i0, i1, o0, o1) = (
                at(inner, k),
                at(inner, k + 1),
                at(outer, k),
                at(outer, k + 1),
            );
            [[i0, o0, o1], [i0, o1, i1]]
        })
        .collect()
}

/// A built hopper: the simulation, its seed type and gate, and what the measurement needs.
pub struct Hopper {
    /// The simulation.
    pub sim: Simulation,
    /// The seed type.
    pub seed_type: SeedTypeId,
    /// The gate under the orifice.
    pub gate: PartId,
    /// The seed model.
    pub model: ClumpModel,
    /// The config it was built from.
    pub config: HopperConfig,
    /// Time step (s).
    pub time_step: f64,
}

/// The settled bed, before the gate opens.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BedState {
    /// Seeds in the hopper.
    pub seeds: usize,
    /// Bulk density of the bed's interior (kg/m^3).
    pub bulk_density: f64,
    /// Height of the bed surface above the plate (m): the 95th percentile of the seeds'
    /// centre heights plus half a volume-equivalent diameter.
    pub bed_height: f64,
    /// Mean kinetic energy per seed (J).
    pub kinetic_energy_per_seed: f64,
}

/// The discharge rate over the steady window.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Discharge {
    /// Mass flow rate over the whole window (kg/s).
    pub rate_kg_s: f64,
    /// Rate over the first half of the window (kg/s).
    pub first_half_kg_s: f64,
    /// Rate over the second half of the window (kg/s).
    pub second_half_kg_s: f64,
    /// Seeds discharged within the window.
    pub seeds: usize,
}

impl Hopper {
    /// Build the machine of `cfg`: materials, cylinder, perforated plate, closed gate, seed type.
    pub fn build(cfg: &HopperConfig) -> Result<Hopper> {
        cfg.validate()?;
        let model = cfg.clump.model(cfg.seed_material.density)?;
        let (dt, _) = seed_wall_time_step(
            &cfg.time_step,
            &model,
            &cfg.seed_material,
            &cfg.steel,
            &cfg.seed_steel,
            cfg.contact.attractive,
        )?;
        let h = &cfg.hopper;
        let (radius, margin) = (0.5 * h.diameter, 0.05);
        let mut sim = Simulation::new(SimulationConfig {
            domain: Domain::new(
                [-radius - margin, -radius - margin, -cfg.exit_depth],
                [radius + margin, radius + margin, h.height + margin],
            ),
            time_step: dt,
            skin: cfg.skin_fraction * model.min_radius(),
            contact: cfg.contact,
            ..SimulationConfig::default()
        })?;
        sim.add_material(cfg.seed_material.clone())?;
        sim.add_material(cfg.steel.clone())?;
        sim.set_interaction(cfg.seed_seed.clone())?;
        sim.set_interaction(cfg.seed_steel.clone())?;
        let steel = cfg.steel.name.as_str();
        sim.add_wall(
            "cylinder",
            WallShape::CylinderInner {
                base: Vec3::zeros(),
                axis: Vec3::z(),
                radius,
                height: h.height,
            },
            steel,
            Motion::fixed(),
        )?;
        let plate = annulus_triangles(0.5 * h.orifice_diameter, radius, 0.0, h.segments);
        sim.add_part_triangles(
            "plate",
            &plate,
            &MeshOptions::default(),
            steel,
            Motion::fixed(),
        )?;
        let half = 0.5 * h.orifice_diameter + model.bounding_radius();
        let open = cfg.opening_time();
        let gate = sim.add_wall(
            "gate",
            WallShape::Plane {
                point: Vec3::new(0.0, 0.0, -GATE_GAP),
                normal: Vec3::z(),
                half_extents: Some([half, half]),
            },
            steel,
            Motion::translate([0.0, 0.0, -cfg.gate_speed], open, open + GATE_TRAVEL_TIME),
        )?;
        let seed_type = sim.add_seed_type("seed", model.clone(), &cfg.seed_material.name)?;
        Ok(Hopper {
            sim,
            seed_type,
            gate,
            model,
            config: cfg.clone(),
            time_step: dt,
        })
    }

    /// Place the seeds on the jittered lattice, bottom layer first, each at rest with a random
    /// orientation that keeps its enclosing capsule clear of the walls and of the seeds already
    /// placed. Fails, naming `hopper.height`, when the cylinder cannot hold the lattice.
    pub fn fill(&mut self) -> Result<usize> {
        let cfg = &self.config;
        let cap = Capsule::enclosing(&self.model);
        let a = cfg.lattice.spacing * 2.0 * cap.radius;
        let radius = 0.5 * cfg.hopper.diameter;
        let clear = 0.02 * cap.radius;
        let n = (2.0 * radius / a).ceil() as i64 + 1;
        let reach = (2.0 * cap.reach() / (a * (1.0 - 2.0 * cfg.lattice.jitter))).ceil() as i64;
        let layers = ((cfg.hopper.height - cap.radius) / a).floor().max(0.0) as i64;
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        let side = (2 * n + 1) as usize;
        let cell = |i: i64, j: i64, k: i64| {
            ((k as usize * side + (j + n) as usize) * side) + (i + n) as usize
        };
        let mut placed: Vec<Option<(Vec3, Vec3)>> =
            vec![None; side * side * layers.max(1) as usize];
        let mut seeds = Vec::with_capacity(cfg.seeds);
        'fill: for k in 0..layers {
            let shift = if k % 2 == 1 { 0.5 * a } else { 0.0 };
            for j in -n..=n {
                for i in -n..=n {
                    if seeds.len() == cfg.seeds {
                        break 'fill;
                    }
                    let centre = Vec3::new(
                        i as f64 * a + shift,
                        j as f64 * a + shift,
                        cap.radius + clear + (k as f64 + 0.5) * a,
                    );
                    if centre.xy().norm() > radius {
                        continue;
                    }
                    for _ in 0..cfg.lattice.attempts {
                        let p = centre
                            + Vec3::from_fn(|_, _| {
                                cfg.lattice.jitter * a * rng.gen_range(-1.0..1.0)
                            });
                        let q = random_rotation(&mut rng);
                        let (e0, e1) = cap.ends(&p, &q);
                        let inside = [e0, e1].iter().all(|e| {
                            e.xy().norm() + cap.radius + clear <= radius
                                && e.z - cap.radius >= clear
                                && e.z + cap.radius <= cfg.hopper.height
                        });
                        let free = inside
                            && neighbours(i, j, k, reach, n, layers).all(|(ii, jj, kk)| {
                                placed[cell(ii, jj, kk)].is_none_or(|(f0, f1)| {
                                    segment_distance(&e0, &e1, &f0, &f1) >= 2.0 * cap.radius + clear
                                })
                            });
                        if free {
                            placed[cell(i, j, k)] = Some((e0, e1));
                            seeds.push((p, q));
                            break;
                        }
                    }
                }
            }
        }
        if seeds.len() < cfg.seeds {
            return Err(Error::invalid(format!(
                "hopper.height: the {} m cylinder holds {} of the {} seeds on the lattice (spacing {} widths); raise hopper.height or hopper.diameter",
                cfg.hopper.height,
                seeds.len(),
                cfg.seeds,
                cfg.lattice.spacing
            )));
        }
        for (p, q) in &seeds {
            self.sim.add_seed(self.seed_type, *p, *q, Vec3::zeros())?;
        }
        Ok(seeds.len())
    }

    /// Step until the gate opens (the bed settles on it); returns the steps taken.
    pub fn settle(&mut self) -> Result<u64> {
        let left = self.config.opening_time() - self.sim.time();
        self.sim.run_for(left.max(0.0))
    }

    /// One step.
    pub fn step(&mut self) -> Result<StepStats> {
        self.sim.step()
    }

    /// One step with the time of each of its stages added to `times` (the same step).
    pub fn step_profiled(&mut self, times: &mut PhaseTimes) -> Result<StepStats> {
        self.sim.step_profiled(times)
    }

    /// Mass of one seed (kg).
    pub fn seed_mass(&self) -> f64 {
        self.model.mass
    }

    /// Volume-equivalent diameter of the seed (m).
    pub fn seed_diameter(&self) -> f64 {
        volume_equivalent_diameter(&self.model, self.config.seed_material.density)
    }

    /// The bed as it stands: its bulk density from the seeds whose centres lie in the interior
    /// (more than a seed length from the cylinder wall, the plate and the bed surface), and its
    /// height. Counting centres in a region gives its mean solid content when the region is many
    /// seeds across; a bed too thin for such a region gives the whole bed's mean
    /// (total mass over pi R^2 times the bed height).
    pub fn bed(&self) -> BedState {
        let d = self.seed_diameter();
        let edge = 2.0 * self.model.bounding_radius();
        let radius = 0.5 * self.config.hopper.diameter;
        let mut z: Vec<f64> = self
            .sim
            .seeds()
            .filter(|s| s.position.z > 0.0)
            .map(|s| s.position.z)
            .collect();
        z.sort_by(f64::total_cmp);
        let top = z
            .get((0.95 * z.len() as f64) as usize)
            .copied()
            .unwrap_or(0.0);
        let bed_height = top + 0.5 * d;
        let (lo, hi, r) = (edge, bed_height - edge, radius - edge);
        let mass = self.seed_mass();
        let bulk_density = if hi - lo > edge && r > edge {
            let count = self
                .sim
                .seeds()
                .filter(|s| s.position.z > lo && s.position.z < hi && s.position.xy().norm() < r)
                .count();
            count as f64 * mass / (PI * r * r * (hi - lo))
        } else {
            z.len() as f64 * mass / (PI * radius * radius * bed_height)
        };
        let seeds = self.sim.seed_count();
        BedState {
            seeds,
            bulk_density,
            bed_height,
            kinetic_energy_per_seed: self.sim.kinetic_energy() / seeds.max(1) as f64,
        }
    }

    /// The rate over the steady window once the run has passed its end; `None` before.
    pub fn discharge(&self) -> Option<Discharge> {
        let (t0, t1) = self.config.window();
        if self.sim.time() < t1 {
            return None;
        }
        let tm = 0.5 * (t0 + t1);
        let count = |a: f64, b: f64| {
            self.sim
                .left_domain()
                .iter()
                .filter(|l| l.time >= a && l.time < b && l.position[2] < 0.0)
                .count()
        };
        let m = self.seed_mass();
        let (first, second) = (count(t0, tm), count(tm, t1));
        Some(Discharge {
            rate_kg_s: (first + second) as f64 * m / (t1 - t0),
            first_half_kg_s: first as f64 * m / (tm - t0),
            second_half_kg_s: second as f64 * m / (t1 - tm),
            seeds: first + second,
        })
    }

    /// Beverloo's rate for this hopper with the bed's bulk density (kg/s).
    pub fn beverloo(&self, bulk_density: f64) -> f64 {
        let c = &self.config;
        let g = 9.81;
        beverloo_rate(
            c.beverloo.c,
            c.beverloo.k,
            bulk_density,
            g,
            c.hopper.orifice_diameter,
            self.seed_diameter(),
        )
    }
}

/// Lattice cells within `reach` of (i, j, k) that are filled before it (lower layers, or the
/// same layer earlier in the order), inside the lattice.
fn neighbours(
    i: i64,
    j: i64,
    k: i64,
    reach: i64,
    n: i64,
    layers: i64,
) -> impl Iterator<Item = (i64, i64, i64)> {
    (k - reach..=k).flat_map(move |kk| {
        (j - reach..=j + reach).flat_map(move |jj| {
            (i - reach..=i + reach).filter_map(move |ii| {
                let earlier = kk < k || jj < j || (jj == j && ii < i);
                let inside = kk >= 0 && kk < layers && jj.abs() <= n && ii.abs() <= n;
                (earlier && inside).then_some((ii, jj, kk))
            })
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn capsule_encloses_the_chain() {
        let m = ClumpModel::chain_peanut(11);
        let c = Capsule::enclosing(&m);
        for s in &m.spheres {
            let x = Vec3::from(s.center);
            let along = x.dot(&c.axis).clamp(-c.half_length, c.half_length);
            assert!((x - c.axis * along).norm() + s.radius <= c.radius + 1e-12);
        }
        // 17.16 mm long: the capsule reaches half of it
        assert!((c.reach() - 8.58e-3).abs() < 0.2e-3, "{}", c.reach());
    }

    #[test]
    fn segment_distance_of_crossed_and_parallel_segments() {
        let d = segment_distance(
            &Vec3::new(-1.0, 0.0, 0.0),
            &Vec3::new(1.0, 0.0, 0.0),
            &Vec3::new(0.0, -1.0, 0.5),
            &Vec3::new(0.0, 1.0, 0.5),
        );
        assert!((d - 0.5).abs() < 1e-15);
        let d = segment_distance(
            &Vec3::new(0.0, 0.0, 0.0),
            &Vec3::new(1.0, 0.0, 0.0),
            &Vec3::new(2.0, 0.0, 0.0),
            &Vec3::new(3.0, 0.0, 0.0),
        );
        assert!((d - 1.0).abs() < 1e-15);
    }

    #[test]
    fn annulus_area() {
        let t = annulus_triangles(0.03, 0.1, 0.0, 96);
        let area: f64 = t
            .iter()
            .map(|t| 0.5 * (t[1] - t[0]).cross(&(t[2] - t[0])).z)
            .sum();
        let exact = PI * (0.1f64.powi(2) - 0.03f64.powi(2));
        // an inscribed 96-gon: area 1 - (2 pi / n)^2 / 6 of the circles'
        assert!((area / exact - 1.0).abs() < 1e-3, "{area} {exact}");
    }
}
