//! The hollow-cylinder angle-of-repose test of the paper: a factory fills a hollow cylinder
//! standing on a steel plate, the seeds settle, the cylinder is lifted, the seeds flow out into a
//! pile, and the angle of repose is read off silhouettes of the pile (and cross-checked from the
//! 3D surface).

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::api::{Domain, PartId, SeedTypeId, Simulation, SimulationConfig};
use crate::clump::ClumpModel;
use crate::config::{to_toml, Provenance};
use crate::error::{check_positive, check_range, field, Error, Result};
use crate::material::{seed_wall_time_step, Interaction, Material, TimeStepConfig};
use crate::measure::{measure_pile, MeasureConfig, Measurement, PileSphere};
use crate::output::{SeriesRow, TimeSeries, VtkWriter};
use crate::world::factory::{FactoryConfig, Region};
use crate::world::{BodyId, ContactOptions, Motion, WallShape, World};
use crate::Vec3;

/// Where the seed model comes from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ClumpSource {
    /// The shipped peanut model with this many spheres (368, 607, 1176, 2823, 9772, or generated).
    Peanut {
        /// Number of spheres.
        spheres: usize,
    },
    /// The coarse chain peanut (`ClumpModel::chain_peanut`): cheap, for quick studies and tests.
    Chain {
        /// Number of spheres (>= 2).
        spheres: usize,
    },
    /// A clump model file (x, y, z, r per sphere in metres, body frame).
    File {
        /// Path of the CSV.
        path: PathBuf,
    },
}

impl ClumpSource {
    /// The same kind of clump with another sphere count (a clump file has a fixed one).
    pub fn with_spheres(&self, spheres: usize) -> Result<ClumpSource> {
        match self {
            ClumpSource::Chain { .. } => Ok(ClumpSource::Chain { spheres }),
            ClumpSource::Peanut { .. } => Ok(ClumpSource::Peanut { spheres }),
            ClumpSource::File { path } => Err(Error::invalid(format!(
                "the seed is the clump file {}: its sphere count ({spheres} asked) is fixed",
                path.display()
            ))),
        }
    }

    /// Number of spheres, where the kind of clump can be built at any count (not a file).
    pub fn spheres(&self) -> Option<usize> {
        match self {
            ClumpSource::Chain { spheres } | ClumpSource::Peanut { spheres } => Some(*spheres),
            ClumpSource::File { .. } => None,
        }
    }

    /// Build the clump (a plain x, y, z, r file gets `density`).
    pub fn load(&self, density: f64) -> Result<ClumpModel> {
        match self {
            ClumpSource::Peanut { spheres } => crate::clump::peanut_model(*spheres),
            ClumpSource::Chain { spheres } if *spheres >= 2 => {
                Ok(ClumpModel::chain_peanut(*spheres))
            }
            ClumpSource::Chain { spheres } => Err(Error::invalid(format!(
                "clump.spheres = {spheres}: a chain needs at least 2"
            ))),
            ClumpSource::File { path } => crate::clump::read_model(path, Some(density)),
        }
    }
}

/// The hollow cylinder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderConfig {
    /// Inner diameter (m). Paper: 80 mm.
    pub inner_diameter: f64,
    /// Height (m). Paper: 150 mm.
    pub height: f64,
    /// Lift speed (m/s). Not given in the paper; 0.1 m/s fits its 2 s of simulated time.
    pub lift_speed: f64,
    /// How far the cylinder is lifted (m).
    pub lift_height: f64,
}

/// When the pile counts as settled.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SettleConfig {
    /// Mean kinetic energy per seed below which the seeds are at rest (J).
    pub kinetic_energy_per_seed: f64,
    /// Time cap of the filling-and-settling phase (s).
    pub fill_cap: f64,
    /// Time cap after the lift ends (s).
    pub final_cap: f64,
    /// How often the criteria are checked and the time series written (s). Paper: 0.01 s.
    pub check_interval: f64,
}

/// The whole experiment (every field defaults to the paper's value or a documented choice).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReposeConfig {
    /// Number of seeds. Paper: 450.
    pub seeds: usize,
    /// The seed model.
    pub clump: ClumpSource,
    /// Seed material (Table 1 density; Table 2 middle shear modulus and Poisson's ratio).
    pub seed_material: Material,
    /// Cylinder and plate material.
    pub steel: Material,
    /// Seed-seed interaction (calibrated optimum: mu_s 0.43, mu_r 0.50; e 0.6 Table 2 middle).
    pub seed_seed: Interaction,
    /// Seed-steel interaction (mu_r 0.12 calibrated; mu_s 0.53 and e 0.485 Table 2 middle).
    pub seed_steel: Interaction,
    /// The hollow cylinder.
    pub cylinder: CylinderConfig,
    /// Half size of the square steel plate (m).
    pub plate_half_size: f64,
    /// Factory creation rate (seeds/s). Paper: 2000.
    pub factory_rate: f64,
    /// Factory region: a vertical cylinder above the tube (base z, radius, height in m).
    pub factory_region: Region,
    /// Initial seed velocity (m/s).
    pub factory_velocity: [f64; 3],
    /// Time step.
    pub time_step: TimeStepConfig,
    /// Verlet skin as a fraction of the smallest surface-sphere radius.
    pub skin_fraction: f64,
    /// Contact-law options.
    pub contact: ContactOptions,
    /// Rest criteria.
    pub settle: SettleConfig,
    /// Interval of VTK frames of the seeds' centres and the walls (s); 0 for none. Frames of
    /// every sphere are written when the cylinder starts to rise and at the end.
    pub vtk_interval: f64,
    /// Interval of the frames that also hold every sphere (s), a multiple of `vtk_interval`
    /// in effect (written with the next frame due); 0 for the lift and the end only.
    pub vtk_sphere_interval: f64,
    /// Angle measurement.
    pub measure: MeasureConfig,
    /// Random seed (factory positions and orientations).
    pub seed: u64,
}

impl Default for ReposeConfig {
    fn default() -> Self {
        ReposeConfig {
            seeds: 450,
            clump: ClumpSource::Peanut { spheres: 1176 },
            seed_material: Material::peanut(),
            steel: Material::steel(),
            seed_seed: Interaction::peanut_peanut(),
            seed_steel: Interaction::peanut_steel(),
            cylinder: CylinderConfig {
                inner_diameter: 0.080,
                height: 0.150,
                lift_speed: 0.1,
                lift_height: 0.15,
            },
            plate_half_size: 0.25,
            factory_rate: 2000.0,
            factory_region: Region::Cylinder {
                base: [0.0, 0.0, 0.16],
                radius: 0.028,
                height: 0.08,
            },
            factory_velocity: [0.0, 0.0, -1.0],
            time_step: TimeStepConfig::default(),
            skin_fraction: 0.5,
            contact: ContactOptions::default(),
            settle: SettleConfig {
                kinetic_energy_per_seed: 1.0e-8,
                fill_cap: 3.0,
                final_cap: 4.0,
                check_interval: 0.01,
            },
            vtk_interval: 0.05,
            vtk_sphere_interval: 0.0,
            measure: MeasureConfig::default(),
            seed: 1,
        }
    }
}

impl ReposeConfig {
    /// A cheap variant for quick studies and tests: `seeds` coarse 5-sphere chain seeds into a
    /// 50 mm cylinder lifted 80 mm at 0.2 m/s, no VTK (seconds per run).
    pub fn quick(seeds: usize) -> Self {
        let mut cfg = ReposeConfig::default();
        cfg.seeds = seeds;
        cfg.clump = ClumpSource::Chain { spheres: 5 };
        cfg.cylinder.inner_diameter = 0.05;
        cfg.cylinder.lift_height = 0.08;
        cfg.cylinder.lift_speed = 0.2;
        cfg.factory_region = Region::Cylinder {
            base: [0.0, 0.0, 0.06],
            radius: 0.015,
            height: 0.06,
        };
        cfg.measure.surface_cell_m = 0.004;
        cfg.vtk_interval = 0.0;
        cfg
    }

    /// The particle factory of the test: `seeds` seeds into `factory_region` at `factory_rate`.
    pub fn factory_config(&self) -> FactoryConfig {
        FactoryConfig {
            region: self.factory_region.clone(),
            rate: self.factory_rate,
            total: self.seeds,
            velocity: self.factory_velocity,
            start: 0.0,
            attempts: 20,
        }
    }

    /// Read a TOML config: any subset of the fields, over the defaults (unknown fields are
    /// errors).
    pub fn from_toml(text: &str) -> Result<Self> {
        crate::config::from_toml(text)
    }

    /// Check every field; errors name the field and its allowed range.
    pub fn validate(&self) -> Result<()> {
        self.validate_at("")
    }

    /// [`ReposeConfig::validate`] with the fields named under `path` (`repose.base` in a lab
    /// config).
    pub fn validate_at(&self, path: &str) -> Result<()> {
        let f = |name: &str| field(path, name);
        if self.seeds == 0 || self.seeds > 1_000_000 {
            return Err(Error::OutOfRange {
                field: f("seeds"),
                value: self.seeds.to_string(),
                range: "[1, 1000000]".into(),
            });
        }
        self.seed_material.validate(&f("seed_material"))?;
        self.steel.validate(&f("steel"))?;
        self.seed_seed.validate(&f("seed_seed"))?;
        self.seed_steel.validate(&f("seed_steel"))?;
        check_positive(&f("cylinder.inner_diameter"), self.cylinder.inner_diameter)?;
        check_positive(&f("cylinder.height"), self.cylinder.height)?;
        check_positive(&f("cylinder.lift_speed"), self.cylinder.lift_speed)?;
        check_positive(&f("cylinder.lift_height"), self.cylinder.lift_height)?;
        check_positive(&f("plate_half_size"), self.plate_half_size)?;
        check_positive(&f("factory_rate"), self.factory_rate)?;
        self.factory_region.validate(&f("factory_region"))?;
        for (k, v) in self.factory_velocity.iter().enumerate() {
            let name = f(&format!("factory_velocity[{k}]"));
            check_range(&name, *v, f64::NEG_INFINITY, f64::INFINITY, false, false)?;
        }
        self.time_step.validate(&f("time_step"))?;
        check_range(
            &f("skin_fraction"),
            self.skin_fraction,
            0.0,
            2.0,
            false,
            true,
        )?;
        self.contact.validate(&f("contact"))?;
        check_positive(
            &f("settle.kinetic_energy_per_seed"),
            self.settle.kinetic_energy_per_seed,
        )?;
        check_positive(&f("settle.fill_cap"), self.settle.fill_cap)?;
        check_positive(&f("settle.final_cap"), self.settle.final_cap)?;
        check_positive(&f("settle.check_interval"), self.settle.check_interval)?;
        check_range(
            &f("vtk_interval"),
            self.vtk_interval,
            0.0,
            f64::INFINITY,
            true,
            false,
        )?;
        check_range(
            &f("vtk_sphere_interval"),
            self.vtk_sphere_interval,
            0.0,
            f64::INFINITY,
            true,
            false,
        )?;
        self.measure.validate_at(&f("measure"))
    }
}

impl crate::config::Config for ReposeConfig {
    const ROLE: &'static str = "repose config";
    fn validate(&self) -> Result<()> {
        ReposeConfig::validate(self)
    }
}

/// What a repose run reports.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ReposeResult {
    /// Angle of repose: mean over views and flanks (deg).
    pub angle_deg: f64,
    /// Standard deviation over views and flanks (deg).
    pub angle_sd_deg: f64,
    /// Mean of the two flanks per view (deg).
    pub angles_by_view: Vec<f64>,
    /// Cross-check from the 3D free surface (deg).
    pub surface_angle_deg: f64,
    /// Pile height (m).
    pub pile_height_m: f64,
    /// Pile base radius (m).
    pub pile_base_radius_m: f64,
    /// Horizontal radius about the pile axis that holds 95 % of the seed centres (m).
    #[serde(default)]
    pub pile_r95_centres_m: f64,
    /// Seeds created.
    pub seeds: usize,
    /// Seeds that left the plate.
    pub seeds_lost: usize,
    /// Steps taken.
    pub steps: u64,
    /// Time step (s).
    pub time_step_s: f64,
    /// Stability estimate of the step (s).
    pub stable_time_step_s: f64,
    /// Simulated time (s).
    pub sim_time_s: f64,
    /// Wall-clock time (s).
    pub wall_time_s: f64,
    /// Time the lift started (s).
    pub lift_start_s: f64,
    /// Whether the pile came to rest before the time cap.
    pub settled: bool,
    /// Spheres per seed (all, surface).
    pub spheres: [usize; 2],
    /// The contact options used (rolling model, lever arm, direction, attractive-force rule).
    pub contact: ContactOptions,
}

/// Phases of the experiment, for progress reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Factory filling and settling in the cylinder.
    Fill,
    /// Cylinder rising.
    Lift,
    /// Pile coming to rest: after the lift, or once the rising rim is above every seed.
    Settle,
}

/// A progress report: phase, simulated time, the phase's time cap, seeds.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// Phase.
    pub phase: Phase,
    /// Simulated time (s).
    pub time: f64,
    /// Simulated time at which the run will end at the latest (s).
    pub end_at_most: f64,
    /// Seeds in the world.
    pub seeds: usize,
    /// Mean kinetic energy per seed (J).
    pub kinetic_energy_per_seed: f64,
}

/// Build the simulation of the experiment: materials, plate, cylinder, seed type; returns it
/// with the seed type, the cylinder, the time step and the stable time step (s).
pub fn build_world(
    cfg: &ReposeConfig,
    clump: &ClumpModel,
) -> Result<(Simulation, SeedTypeId, PartId, f64, f64)> {
    let (w, types, cyl, dt, stable) = build_world_mixed(cfg, std::slice::from_ref(clump))?;
    Ok((w, types[0], cyl, dt, stable))
}

/// Build the simulation with one seed type per clump (a size distribution); the time step
/// follows the lightest clump and the skin the smallest sphere.
pub fn build_world_mixed(
    cfg: &ReposeConfig,
    clumps: &[ClumpModel],
) -> Result<(Simulation, Vec<SeedTypeId>, PartId, f64, f64)> {
    let clump = clumps
        .iter()
        .min_by(|a, b| a.mass.total_cmp(&b.mass))
        .ok_or_else(|| Error::invalid("repose: at least one clump"))?;
    let (dt, stable) = seed_wall_time_step(
        &cfg.time_step,
        clump,
        &cfg.seed_material,
        &cfg.steel,
        &cfg.seed_steel,
        cfg.contact.attractive,
    )?;
    let skin = cfg.skin_fraction * clump.min_radius();
    let mut w = Simulation::new(SimulationConfig {
        domain: Domain::laboratory(),
        time_step: dt,
        skin,
        contact: cfg.contact,
        ..SimulationConfig::default()
    })?;
    let seed_name = cfg.seed_material.name.clone();
    w.add_material(cfg.seed_material.clone())?;
    w.add_material(cfg.steel.clone())?;
    w.set_interaction(cfg.seed_seed.clone())?;
    w.set_interaction(cfg.seed_steel.clone())?;
    let h = cfg.plate_half_size;
    w.add_wall(
        "plate",
        WallShape::Plane {
            point: Vec3::zeros(),
            normal: Vec3::z(),
            half_extents: Some([h, h]),
        },
        &cfg.steel.name,
        Motion::fixed(),
    )?;
    let cyl = w.add_wall(
        "cylinder",
        WallShape::CylinderInner {
            base: Vec3::zeros(),
            axis: Vec3::z(),
            radius: 0.5 * cfg.cylinder.inner_diameter,
            height: cfg.cylinder.height,
        },
        &cfg.steel.name,
        Motion::fixed(),
    )?;
    let types = clumps
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let name = match clumps.len() {
                1 => "seed".to_string(),
                _ => format!("seed-{k}"),
            };
            w.add_seed_type(&name, c.clone(), &seed_name)
        })
        .collect::<Result<Vec<_>>>()?;
    Ok((w, types, cyl, dt, stable))
}

/// Remove the seeds that fell off the plate (below it, or more than 50 mm beyond its edge);
/// returns how many.
pub fn remove_lost(sim: &mut Simulation, plate_half: f64) -> usize {
    let w = sim.world();
    let lost: Vec<BodyId> = w
        .alive_seeds()
        .filter(|&i| {
            let p = w.bodies.pos[i.index()];
            p.z < -0.02 || p.x.abs() > plate_half + 0.05 || p.y.abs() > plate_half + 0.05
        })
        .collect();
    for &i in &lost {
        sim.remove_seed(i);
    }
    lost.len()
}

/// Height of the highest seed's bounding sphere top (m): once the lifted cylinder's rim is
/// above it, the rest of the lift touches nothing and the pile may be declared at rest.
fn pile_top(w: &World) -> f64 {
    let b = &w.bodies;
    w.alive_seeds()
        .map(|i| i.index())
        .map(|i| b.pos[i].z + w.seed_types[b.seed_type[i] as usize].bounding_radius)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The pile as the measurement sees it: every surface sphere of every seed.
pub fn pile_spheres(w: &World) -> Vec<PileSphere> {
    w.alive_seeds()
        .flat_map(|i| {
            w.seed_spheres(i)
                .map(|(x, r)| PileSphere {
                    center: [x.x, x.y, x.z],
                    radius: r,
                })
                .collect::<Vec<_>>()
        })
        .collect()
}

/// The horizontal distance from `axis` (x, y in m) within which a share `q` of the seed
/// centres lie (m; 0 without seeds).
pub fn centre_radius_quantile(w: &World, axis: [f64; 2], q: f64) -> f64 {
    let mut d: Vec<f64> = w
        .alive_seeds()
        .map(|i| w.bodies.pos[i.index()])
        .map(|p| (p.x - axis[0]).hypot(p.y - axis[1]))
        .collect();
    d.sort_by(f64::total_cmp);
    match d.len() {
        0 => 0.0,
        n => d[((q * n as f64).ceil() as usize).clamp(1, n) - 1],
    }
}

/// Run the experiment; writes VTK frames, `series.csv`, `pile.png`, `result.json` (with the
/// provenance) and `config.toml` into `out_dir` when given. `progress` is called at every check.
pub fn run_repose(
    cfg: &ReposeConfig,
    clump: &ClumpModel,
    out_dir: Option<&Path>,
    progress: &mut dyn FnMut(&Progress),
) -> Result<(ReposeResult, Measurement)> {
    run_repose_mixed(cfg, std::slice::from_ref(clump), out_dir, progress)
}

/// [`run_repose`] with seeds drawn uniformly from several clumps (a size distribution).
pub fn run_repose_mixed(
    cfg: &ReposeConfig,
    clumps: &[ClumpModel],
    out_dir: Option<&Path>,
    progress: &mut dyn FnMut(&Progress),
) -> Result<(ReposeResult, Measurement)> {
    cfg.validate()?;
    let start = Instant::now();
    let (mut sim, types, cyl, dt, stable) = build_world_mixed(cfg, clumps)?;
    let clump = &clumps[0];
    let factory = sim.add_factory_mixed(&types, cfg.factory_config(), cfg.seed)?;
    let mut vtk = match out_dir {
        Some(d) if cfg.vtk_interval > 0.0 => Some(VtkWriter::new(&d.join("vtk"))?),
        _ => None,
    };
    let mut series = match out_dir {
        Some(d) => {
            std::fs::create_dir_all(d).map_err(|e| Error::io(d, e))?;
            Some(TimeSeries::create(&d.join("series.csv"))?)
        }
        None => None,
    };
    let check_every = ((cfg.settle.check_interval / dt).round() as u64).max(1);
    let vtk_every = ((cfg.vtk_interval / dt).round() as u64).max(1);
    let lift_time = cfg.cylinder.lift_height / cfg.cylinder.lift_speed;
    let mut phase = Phase::Fill;
    let mut lift_start = f64::NAN;
    let mut lost = 0;
    let mut calm_checks = 0;
    let mut settled = false;
    let mut next_spheres = cfg.vtk_sphere_interval;
    loop {
        let last = sim.step()?;
        if let Some(v) = vtk.as_mut().filter(|_| sim.steps() % vtk_every == 0) {
            let spheres = cfg.vtk_sphere_interval > 0.0 && sim.time() >= next_spheres - 0.5 * dt;
            if spheres {
                next_spheres += cfg.vtk_sphere_interval;
            }
            v.write(sim.world(), spheres)?;
        }
        if sim.steps() % check_every != 0 {
            continue;
        }
        crate::stop::check("repose run", sim.time())?;
        lost += remove_lost(&mut sim, cfg.plate_half_size);
        let w = sim.world();
        let n = w.seed_count().max(1);
        let ke = w.kinetic_energy() / n as f64;
        if let Some(s) = series.as_mut() {
            s.push(&SeriesRow {
                time_s: w.time,
                kinetic_energy_j: ke * n as f64,
                contacts: last.contacts,
                wall_contacts: last.wall_contacts,
                max_overlap_m: last.max_overlap,
                seeds: w.seed_count(),
                sleeping: w.sleeping_seeds(),
                listed_pairs: w.listed_pairs(),
                blocks_built: w.contacts.blocks_built,
                steps: w.steps,
                wall_s: start.elapsed().as_secs_f64(),
            })?;
        }
        let calm = ke < cfg.settle.kinetic_energy_per_seed;
        calm_checks = if calm { calm_checks + 1 } else { 0 };
        let end_at_most = match phase {
            Phase::Fill => cfg.settle.fill_cap + lift_time + cfg.settle.final_cap,
            _ => lift_start + lift_time + cfg.settle.final_cap,
        };
        progress(&Progress {
            phase,
            time: w.time,
            end_at_most,
            seeds: w.seed_count(),
            kinetic_energy_per_seed: ke,
        });
        match phase {
            Phase::Fill => {
                let filled = sim.factory_done(factory);
                if (filled && calm_checks >= 3) || w.time >= cfg.settle.fill_cap {
                    lift_start = w.time;
                    let lift = Motion::translate(
                        [0.0, 0.0, cfg.cylinder.lift_speed],
                        w.time,
                        w.time + lift_time,
                    );
                    sim.set_part_motion(cyl, lift)?;
                    phase = Phase::Lift;
                    if let Some(v) = vtk.as_mut() {
                        v.write(sim.world(), true)?; // the filled cylinder, every sphere
                    }
                }
            }
            Phase::Lift => {
                let rim = sim.part_displacement(cyl).z;
                if w.time >= lift_start + lift_time || rim > pile_top(w) + w.skin {
                    phase = Phase::Settle;
                }
            }
            Phase::Settle => {
                if calm_checks >= 3 {
                    settled = true;
                    break;
                }
                if w.time >= lift_start + lift_time + cfg.settle.final_cap {
                    break;
                }
            }
        }
    }
    let w = sim.world();
    if let Some(v) = vtk.as_mut() {
        v.write(w, true)?; // the pile, every sphere
    }
    let mut mcfg = cfg.measure.clone();
    mcfg.plate_z_m = 0.0;
    let m = measure_pile(&pile_spheres(w), &mcfg)?;
    let result = ReposeResult {
        angle_deg: m.angle_deg,
        angle_sd_deg: m.angle_sd_deg,
        angles_by_view: m.angles_by_view.clone(),
        surface_angle_deg: m.surface.angle_deg,
        pile_height_m: m.pile_height_m,
        pile_base_radius_m: m.pile_base_radius_m,
        pile_r95_centres_m: centre_radius_quantile(w, m.axis_xy_m, 0.95),
        seeds: sim.factory_created(factory),
        seeds_lost: lost,
        steps: w.steps,
        time_step_s: dt,
        stable_time_step_s: stable,
        sim_time_s: w.time,
        wall_time_s: start.elapsed().as_secs_f64(),
        lift_start_s: lift_start,
        settled,
        spheres: [clump.spheres.len(), clump.surface_spheres().count()],
        contact: cfg.contact,
    };
    if let Some(d) = out_dir {
        crate::measure::write_picture(&d.join("pile.png"), &m)?;
        write_record(d, &result, cfg)?;
    }
    Ok((result, m))
}

/// `result.json` as a run writes it: the result and its provenance.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ReposeRecord {
    /// What the run measured.
    #[serde(flatten)]
    pub result: ReposeResult,
    /// The complete config, version, commit, seed and threads of the run.
    pub provenance: Provenance<ReposeConfig>,
}

/// Write `result.json` (the result with its provenance) and `config.toml` (the config alone,
/// for `clumpdem repose --config`; left out when TOML cannot hold it: a seed above 2^63 - 1).
fn write_record(dir: &Path, result: &ReposeResult, cfg: &ReposeConfig) -> Result<()> {
    let record = ReposeRecord {
        result: result.clone(),
        provenance: Provenance::of(cfg.clone(), cfg.seed),
    };
    let json = serde_json::to_string_pretty(&record).map_err(|e| Error::invalid(e.to_string()))?;
    crate::output::write_atomic(&dir.join("result.json"), json.as_bytes())?;
    if let Ok(body) = to_toml(cfg) {
        let text = format!(
            "# The config of the run in result.json beside this file (clumpdem {} {}):\n\
             # `clumpdem repose --config config.toml` runs it again.\n{body}",
            record.provenance.version, record.provenance.commit
        );
        crate::output::write_atomic(&dir.join("config.toml"), text.as_bytes())?;
    }
    Ok(())
}

/// The seed model a config names (a plain x, y, z, r file gets the seed material's density).
pub fn load_clump(cfg: &ReposeConfig) -> Result<ClumpModel> {
    cfg.clump.load(cfg.seed_material.density)
}
