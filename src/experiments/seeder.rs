//! A precision seeder for peanuts: a vertical cell wheel (seed roller with cells on its rim)
//! whose rising side runs through the seed mass of a narrow seed box (gravity cleaning: extra
//! seeds roll back off the rising cells, there is no rigid cut-off to pinch seeds), tips the
//! seeds out over the top on its descending side, and a drop tube with a sensor disc at its
//! outlet. The seed spacing along the
//! row is the time between outlet crossings times the forward speed; the ISO 7256-1 indices
//! (quality of feed, multiples, misses, precision) are computed from the spacings.
//!
//! Frame: the wheel axle is the y axis through the origin; z is up; the top of the wheel moves
//! towards +x: the -x side rises through the seed box, seeds leave the cells on the +x side and
//! fall into the tube below it. Angles on the wheel are measured from +z towards +x. The meshes are generated here, written as STL (millimetres) and loaded back
//! through the STL route of [`crate::api`]. See `docs/seeder.md`.

use std::f64::consts::PI;
use std::path::Path;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::api::{
    Domain, FactoryConfig, MeshOptions, Motion, Region, SensorId, SensorShape, Simulation,
    SimulationConfig,
};
use crate::clump::ClumpModel;
use crate::error::{check_positive, check_range, Error, Result};
use crate::material::{seed_wall_time_step, Interaction, Material, TimeStepConfig};
use crate::measure::fit::mean_sd;
use crate::output::VtkWriter;
use crate::world::ContactOptions;
use crate::Vec3;

/// The cell wheel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelConfig {
    /// Outer (land) diameter (m).
    pub outer_diameter: f64,
    /// Axial width (m).
    pub width: f64,
    /// Number of cells on the rim.
    pub cells: usize,
    /// Length of a cell floor along the rim (m); the trailing wall is radial (a shelf on the
    /// rising side).
    pub cell_floor: f64,
    /// Extra length of the cell opening at the rim from the drafted leading wall (m): the seed
    /// slides out over it on the descending side.
    pub leading_draft: f64,
    /// Radial depth of a cell (m).
    pub cell_depth: f64,
}

/// The seed box and cheeks around the wheel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HousingConfig {
    /// Width of the slot between the two cheek plates (m); the wheel runs inside it.
    pub slot_width: f64,
    /// x of the seed box back wall (m).
    pub box_back_x: f64,
    /// Height of the seed box top above the axle (m).
    pub box_top: f64,
    /// Height of the box floor at the back wall above the axle (m); the floor slopes down to
    /// the seal below the wheel.
    pub floor_back_z: f64,
    /// Wheel angle where the box floor meets the rim (deg from +z towards +x).
    pub seal_angle_deg: f64,
    /// Radial gap between the rim and the box floor at the seal (m), smaller than a seed.
    pub seal_gap: f64,
    /// Height of the seed box outlet (the factory region, 15 mm tall, above the rising
    /// upper-left quarter of the wheel) above the wheel top (m). The region stays out of the
    /// wheel: a factory only avoids mesh surfaces, it does not know a closed mesh's inside.
    pub outlet_height: f64,
}

/// The funnel and drop tube below the descending side of the wheel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TubeConfig {
    /// Inner diameter of the tube (m).
    pub diameter: f64,
    /// Length of the tube below the funnel (m).
    pub length: f64,
    /// Diameter of the funnel mouth (m).
    pub funnel_diameter: f64,
    /// Height of the funnel (m).
    pub funnel_height: f64,
    /// Gap between the wheel's lowest point and the tube top (m).
    pub top_gap: f64,
    /// x of the tube axis (m): under the descending side of the wheel.
    pub axis_x: f64,
}

/// The whole experiment (defaults: the device of `docs/seeder.md`, the paper's calibrated
/// peanut parameters).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SeederConfig {
    /// Wheel speed (rpm).
    pub rpm: f64,
    /// Forward speed of the seeder (m/s); nominal spacing = speed / (cells * rpm / 60).
    pub forward_speed: f64,
    /// The cell wheel.
    pub wheel: WheelConfig,
    /// Seed box, cheeks and shroud.
    pub housing: HousingConfig,
    /// Drop tube.
    pub tube: TubeConfig,
    /// Spheres of the coarse peanut clump (`ClumpModel::chain_peanut`).
    pub clump_spheres: usize,
    /// Seed material.
    pub seed_material: Material,
    /// Wheel, housing and tube material.
    pub steel: Material,
    /// Seed-seed interaction (calibrated: mu_s 0.43, mu_r 0.50; e 0.6).
    pub seed_seed: Interaction,
    /// Seed-steel interaction (mu_r 0.12 calibrated; mu_s 0.53, e 0.485).
    pub seed_steel: Interaction,
    /// Time step rule.
    pub time_step: TimeStepConfig,
    /// Verlet skin as a fraction of the smallest sphere radius.
    pub skin_fraction: f64,
    /// Contact-law options.
    pub contact: ContactOptions,
    /// Seeds the box outlet delivers per cell passing (the factory rate over the metering
    /// rate); the seeds the cells do not take collect behind the wheel.
    pub feed_ratio: f64,
    /// Simulated time (s).
    pub duration: f64,
    /// Spacings of seeds crossing the outlet before this time are not used (s).
    pub warmup: f64,
    /// Interval of VTK frames (s); 0 for none.
    pub vtk_interval: f64,
    /// Random seed of the factory.
    pub seed: u64,
}

impl Default for SeederConfig {
    fn default() -> Self {
        SeederConfig {
            rpm: 40.0,
            forward_speed: 0.64,
            wheel: WheelConfig {
                outer_diameter: 0.120,
                width: 0.011,
                cells: 8,
                cell_floor: 0.022,
                leading_draft: 0.006,
                cell_depth: 0.009,
            },
            housing: HousingConfig {
                slot_width: 0.012,
                box_back_x: -0.085,
                box_top: 0.09,
                floor_back_z: -0.01,
                seal_angle_deg: 220.0,
                seal_gap: 0.002,
                outlet_height: 0.012,
            },
            tube: TubeConfig {
                diameter: 0.044,
                length: 0.10,
                funnel_diameter: 0.08,
                funnel_height: 0.02,
                top_gap: 0.006,
                axis_x: 0.06,
            },
            clump_spheres: 5,
            seed_material: Material::peanut(),
            steel: Material::steel(),
            seed_seed: Interaction::peanut_peanut(),
            seed_steel: Interaction::peanut_steel(),
            time_step: TimeStepConfig::default(),
            skin_fraction: 0.5,
            // the wheel is kinematic (no torque limit): a seed jammed between a rising cell and
            // seeds wedged across the slot is squeezed until it would break (about 30-40 N at
            // half a sphere radius of overlap); such a seed, moving slower than 0.6 m/s (1.5 x
            // the rim speed at 60 rpm), is counted as crushed and removed. A faster one, an
            // impact, still stops the run.
            contact: ContactOptions {
                max_overlap_fraction: 0.5,
                crush_speed: 0.6,
                ..ContactOptions::default()
            },
            feed_ratio: 1.5,
            duration: 6.0,
            warmup: 1.2,
            vtk_interval: 0.0,
            seed: 1,
        }
    }
}

impl crate::config::Config for SeederConfig {
    const ROLE: &'static str = "seeder config";
    fn validate(&self) -> Result<()> {
        SeederConfig::validate(self)
    }
}

impl SeederConfig {
    /// Read a TOML config: any subset of the fields, over the defaults (unknown fields are
    /// errors).
    pub fn from_toml(text: &str) -> Result<Self> {
        crate::config::from_toml(text)
    }

    /// Check every field; errors name the field and its allowed range.
    pub fn validate(&self) -> Result<()> {
        check_positive("rpm", self.rpm)?;
        check_positive("forward_speed", self.forward_speed)?;
        let w = &self.wheel;
        // the slot bounds the wheel's width: checked first
        check_positive("housing.slot_width", self.housing.slot_width)?;
        check_positive("wheel.outer_diameter", w.outer_diameter)?;
        check_range(
            "wheel.width",
            w.width,
            0.0,
            self.housing.slot_width,
            false,
            false,
        )?;
        check_range("wheel.cells", w.cells as f64, 1.0, 64.0, true, true)?;
        let r = 0.5 * w.outer_diameter;
        check_range("wheel.cell_depth", w.cell_depth, 0.0, 0.8 * r, false, false)?;
        let r_i = r - w.cell_depth;
        check_positive("wheel.cell_floor", w.cell_floor)?;
        check_positive("wheel.leading_draft", w.leading_draft)?;
        let pitch = 2.0 * PI * r / w.cells as f64;
        let opening = w.cell_floor * r / r_i + w.leading_draft;
        if opening > 0.9 * pitch {
            return Err(Error::invalid(format!(
                "wheel: cell opening {opening:.4} m (cell_floor at the rim + leading_draft) exceeds 0.9 of the cell pitch {pitch:.4} m"
            )));
        }
        let h = &self.housing;
        check_range(
            "housing.box_back_x",
            h.box_back_x,
            -10.0 * r,
            -1.1 * r,
            true,
            false,
        )?;
        check_range("housing.box_top", h.box_top, 0.5 * r, 10.0 * r, false, true)?;
        check_range(
            "housing.floor_back_z",
            h.floor_back_z,
            -r,
            h.box_top,
            true,
            false,
        )?;
        check_range(
            "housing.seal_angle_deg",
            h.seal_angle_deg,
            180.0,
            260.0,
            true,
            true,
        )?;
        check_range("housing.seal_gap", h.seal_gap, 0.0, 0.5 * r, false, true)?;
        check_range(
            "housing.outlet_height",
            h.outlet_height,
            0.005,
            h.box_top - r,
            true,
            true,
        )?;
        check_positive("tube.diameter", self.tube.diameter)?;
        check_positive("tube.length", self.tube.length)?;
        check_range(
            "tube.funnel_diameter",
            self.tube.funnel_diameter,
            self.tube.diameter,
            f64::INFINITY,
            true,
            false,
        )?;
        check_positive("tube.funnel_height", self.tube.funnel_height)?;
        check_positive("tube.top_gap", self.tube.top_gap)?;
        check_range(
            "clump_spheres",
            self.clump_spheres as f64,
            2.0,
            50.0,
            true,
            true,
        )?;
        self.seed_material.validate("seed_material")?;
        self.steel.validate("steel")?;
        self.seed_seed.validate("seed_seed")?;
        self.seed_steel.validate("seed_steel")?;
        self.time_step.validate("time_step")?;
        check_range("skin_fraction", self.skin_fraction, 0.0, 2.0, false, true)?;
        self.contact.validate("contact")?;
        check_range("feed_ratio", self.feed_ratio, 0.0, 20.0, false, true)?;
        check_positive("duration", self.duration)?;
        check_range("warmup", self.warmup, 0.0, self.duration, true, false)?;
        check_range(
            "vtk_interval",
            self.vtk_interval,
            0.0,
            f64::INFINITY,
            true,
            false,
        )
    }

    /// Seeds the wheel meters per second at full feed (cells x rev/s).
    pub fn seed_rate(&self) -> f64 {
        self.wheel.cells as f64 * self.rpm / 60.0
    }

    /// Nominal (theoretical) seed spacing along the row (m).
    pub fn nominal_spacing(&self) -> f64 {
        self.forward_speed / self.seed_rate()
    }

    /// z of the tube outlet, where the sensor disc is (m).
    pub fn outlet_z(&self) -> f64 {
        self.tube_top_z() - self.tube.funnel_height - self.tube.length
    }

    fn tube_top_z(&self) -> f64 {
        -(0.5 * self.wheel.outer_diameter + self.tube.top_gap)
    }

    /// The domain box: around the device, open below the tube outlet.
    pub fn domain(&self) -> Domain {
        let r = 0.5 * self.wheel.outer_diameter;
        let half_x = (2.0 * r).max(-self.housing.box_back_x + 0.02);
        let half_y = (0.5 * self.tube.diameter).max(self.housing.slot_width) + 0.02;
        Domain::new(
            [-half_x, -half_y, self.outlet_z() - 0.01],
            [half_x, half_y, self.housing.box_top + 0.05],
        )
    }
}

/// A point on the wheel plane at angle `deg` (from +z towards +x) and radius `r`: (x, z).
fn polar(deg: f64, r: f64) -> (f64, f64) {
    let a = deg.to_radians();
    (r * a.sin(), r * a.cos())
}

/// The wheel's rim profile in the x-z plane, in order of increasing angle: lands at the outer
/// radius, cells with a radial trailing wall, a floor at the inner radius and a drafted leading
/// wall (every point at its own angle, so the profile is star-shaped about the axle).
pub fn wheel_profile(w: &WheelConfig) -> Vec<(f64, f64)> {
    let r_o = 0.5 * w.outer_diameter;
    let r_i = r_o - w.cell_depth;
    let pitch = 360.0 / w.cells as f64;
    let floor = (w.cell_floor / r_i).to_degrees();
    let draft = (w.leading_draft / r_o).to_degrees();
    let arc = |out: &mut Vec<(f64, f64)>, a0: f64, a1: f64, r: f64, n: usize| {
        for k in 0..n {
            out.push(polar(a0 + (a1 - a0) * k as f64 / n as f64, r));
        }
    };
    let mut pts = Vec::new();
    for c in 0..w.cells {
        let a = c as f64 * pitch; // top of the trailing wall
        let b = a + 0.5; // its foot: 0.5 deg on, nearly radial
        arc(&mut pts, b, b + floor, r_i, 4);
        arc(&mut pts, b + floor + draft, a + pitch, r_o, 6);
    }
    pts
}

/// The closed wheel surface: the profile extruded over the width, capped by fans from the axle.
pub fn wheel_triangles(w: &WheelConfig) -> Vec<[Vec3; 3]> {
    let p = wheel_profile(w);
    let (y0, y1) = (-0.5 * w.width, 0.5 * w.width);
    let v = |q: (f64, f64), y: f64| Vec3::new(q.0, y, q.1);
    let (c0, c1) = (Vec3::new(0.0, y0, 0.0), Vec3::new(0.0, y1, 0.0));
    let mut tris = Vec::with_capacity(4 * p.len());
    for k in 0..p.len() {
        let (a, b) = (p[k], p[(k + 1) % p.len()]);
        tris.push([v(a, y0), v(b, y0), v(b, y1)]);
        tris.push([v(a, y0), v(b, y1), v(a, y1)]);
        tris.push([c0, v(b, y0), v(a, y0)]);
        tris.push([c1, v(a, y1), v(b, y1)]);
    }
    tris
}

/// An open polyline in the x-z plane extruded over y in [-h, h] (a strip of quads).
fn strip(line: &[(f64, f64)], h: f64) -> Vec<[Vec3; 3]> {
    let v = |q: (f64, f64), y: f64| Vec3::new(q.0, y, q.1);
    line.windows(2)
        .flat_map(|s| {
            let (a, b) = (s[0], s[1]);
            [[v(a, -h), v(b, -h), v(b, h)], [v(a, -h), v(b, h), v(a, h)]]
        })
        .collect()
}

/// Points of an arc at radius `r` from `a0` to `a1` degrees, about every 3 degrees, ends included.
fn arc_points(a0: f64, a1: f64, r: f64) -> Vec<(f64, f64)> {
    let n = ((a1 - a0).abs() / 3.0).ceil().max(1.0) as usize;
    (0..=n)
        .map(|k| polar(a0 + (a1 - a0) * k as f64 / n as f64, r))
        .collect()
}

/// The fixed seed box as an open surface: back wall from the box top down to the floor, floor
/// sloping down to the seal under the wheel, a short lip along the rim past the seal.
pub fn housing_triangles(cfg: &SeederConfig) -> Vec<[Vec3; 3]> {
    let h = &cfg.housing;
    let r_s = 0.5 * cfg.wheel.outer_diameter + h.seal_gap;
    let mut line = vec![(h.box_back_x, h.box_top), (h.box_back_x, h.floor_back_z)];
    line.extend(arc_points(h.seal_angle_deg, h.seal_angle_deg - 9.0, r_s));
    strip(&line, 0.5 * h.slot_width)
}

/// The funnel and tube as one open surface of revolution about a vertical axis (48 facets).
pub fn tube_triangles(cfg: &SeederConfig) -> Vec<[Vec3; 3]> {
    let t = &cfg.tube;
    let top = cfg.tube_top_z();
    let rings = [
        (0.5 * t.funnel_diameter, top),
        (0.5 * t.diameter, top - t.funnel_height),
        (0.5 * t.diameter, cfg.outlet_z()),
    ];
    let n = 48;
    let p = |k: usize, (r, z): (f64, f64)| {
        let a = std::f64::consts::TAU * (k % n) as f64 / n as f64;
        Vec3::new(t.axis_x + r * a.cos(), r * a.sin(), z)
    };
    let mut tris = Vec::with_capacity(4 * n);
    for w in rings.windows(2) {
        for k in 0..n {
            let (a0, a1, b0, b1) = (p(k, w[0]), p(k + 1, w[0]), p(k, w[1]), p(k + 1, w[1]));
            tris.push([a0, b0, b1]);
            tris.push([a0, b1, a1]);
        }
    }
    tris
}

/// The parts of a built seeder.
#[derive(Clone, Copy, Debug)]
pub struct SeederParts {
    /// The outlet sensor disc.
    pub outlet: SensorId,
    /// The cell wheel.
    pub wheel: crate::api::PartId,
}

/// Write the device's meshes as STL (millimetres) into `dir`: `wheel.stl`, `housing.stl`, `tube.stl`.
pub fn write_meshes(cfg: &SeederConfig, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let mm = |t: Vec<[Vec3; 3]>| -> Vec<[Vec3; 3]> {
        t.into_iter().map(|t| t.map(|v| v * 1e3)).collect()
    };
    let write = |name: &str, t: Vec<[Vec3; 3]>| {
        let bytes = crate::world::stl::stl_bytes(name, &mm(t));
        crate::output::write_file(&dir.join(format!("{name}.stl")), &bytes)
    };
    write("wheel", wheel_triangles(&cfg.wheel))?;
    write("tube", tube_triangles(cfg))?;
    write("housing", housing_triangles(cfg))
}

/// Build the simulation: materials, the STL parts from `mesh_dir` (written there first), the
/// cheek plates, the tube, the box-filling factory and the outlet sensor.
pub fn build(cfg: &SeederConfig, mesh_dir: &Path) -> Result<(Simulation, SeederParts)> {
    cfg.validate()?;
    let clump = ClumpModel::chain_peanut(cfg.clump_spheres);
    let (dt, _) = seed_wall_time_step(
        &cfg.time_step,
        &clump,
        &cfg.seed_material,
        &cfg.steel,
        &cfg.seed_steel,
        cfg.contact.attractive,
    )?;
    let mut sim = Simulation::new(SimulationConfig {
        domain: cfg.domain(),
        time_step: dt,
        skin: cfg.skin_fraction * clump.min_radius(),
        contact: cfg.contact,
        ..SimulationConfig::default()
    })?;
    sim.add_material(cfg.seed_material.clone())?;
    sim.add_material(cfg.steel.clone())?;
    sim.set_interaction(cfg.seed_seed.clone())?;
    sim.set_interaction(cfg.seed_steel.clone())?;
    let steel = cfg.steel.name.as_str();
    let peanut = sim.add_seed_type("peanut", clump, &cfg.seed_material.name)?;
    write_meshes(cfg, mesh_dir)?;
    let mm = MeshOptions::millimetres();
    sim.add_part_stl(
        "housing",
        mesh_dir.join("housing.stl"),
        &mm,
        steel,
        Motion::fixed(),
    )?;
    let r = 0.5 * cfg.wheel.outer_diameter;
    let h = &cfg.housing;
    let (z_lo, z_hi) = (cfg.tube_top_z() - 0.004, h.box_top);
    let x_half = -h.box_back_x + 0.01;
    // the cheeks are two-sided triangle pairs (not one-sided plates): seeds bouncing up out
    // of the funnel meet their lower edge from outside the slot
    for (name, side) in [("cheek_left", -1.0), ("cheek_right", 1.0)] {
        let y = side * 0.5 * h.slot_width;
        let c = |x: f64, z: f64| Vec3::new(x, y, z);
        let quad = [
            [c(-x_half, z_lo), c(x_half, z_lo), c(x_half, z_hi)],
            [c(-x_half, z_lo), c(x_half, z_hi), c(-x_half, z_hi)],
        ];
        sim.add_part_triangles(name, &quad, &MeshOptions::default(), steel, Motion::fixed())?;
    }
    // a front cover closes the slot beyond the funnel mouth: seeds thrown off the top of the
    // wheel fall into the funnel
    let x_cover = cfg.tube.axis_x + 0.5 * cfg.tube.funnel_diameter - 0.002;
    let c = |y: f64, z: f64| Vec3::new(x_cover, y, z);
    let hs = 0.5 * h.slot_width;
    let cover = [
        [c(-hs, z_lo), c(hs, z_lo), c(hs, z_hi)],
        [c(-hs, z_lo), c(hs, z_hi), c(-hs, z_hi)],
    ];
    sim.add_part_triangles(
        "front_cover",
        &cover,
        &MeshOptions::default(),
        steel,
        Motion::fixed(),
    )?;
    sim.add_part_stl(
        "tube",
        mesh_dir.join("tube.stl"),
        &mm,
        steel,
        Motion::fixed(),
    )?;
    // the wheel is added last: its placement is checked against every part above
    let wheel = sim.add_part_stl(
        "wheel",
        mesh_dir.join("wheel.stl"),
        &mm.closed(),
        steel,
        Motion::rotate_rpm([0.0, 1.0, 0.0], [0.0; 3], cfg.rpm, 0.0),
    )?;
    sim.check_motion(60.0 / cfg.rpm, 4 * cfg.wheel.cells)?;
    let half_y = (0.5 * h.slot_width - 0.5 * cfg.wheel.width).max(0.0005);
    let rate = cfg.feed_ratio * cfg.seed_rate();
    sim.add_factory(
        peanut,
        FactoryConfig {
            region: Region::Box {
                min: [-0.9 * r, -half_y, r + h.outlet_height],
                max: [-0.5 * r, half_y, r + h.outlet_height + 0.015],
            },
            rate,
            total: (rate * cfg.duration).ceil() as usize + 1,
            velocity: [0.0, 0.0, -0.2],
            start: 0.0,
            attempts: 5,
        },
        cfg.seed,
    )?;
    let outlet = sim.add_sensor(
        "outlet",
        SensorShape::Plane {
            point: [cfg.tube.axis_x, 0.0, cfg.outlet_z()],
            normal: [0.0, 0.0, 1.0],
            radius: Some(0.5 * cfg.tube.diameter),
        },
    )?;
    Ok((sim, SeederParts { outlet, wheel }))
}

/// The ISO 7256-1 indices of a set of spacings (Kachman and Smith 1995).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct IsoIndices {
    /// Number of spacings.
    pub spacings: usize,
    /// Quality of feed index: spacings in (0.5, 1.5] x nominal (%).
    pub quality_of_feed: f64,
    /// Multiple index: spacings <= 0.5 x nominal (%).
    pub multiple: f64,
    /// Miss index: spacings > 1.5 x nominal (%).
    pub miss: f64,
    /// Precision: standard deviation of the singles' spacings over the nominal spacing (%).
    pub precision: f64,
    /// Coefficient of variation of the singles' spacings: SD over their mean (%).
    pub cv_singles: f64,
    /// Mean spacing of all spacings (m).
    pub mean_spacing: f64,
}

/// The ISO 7256-1 indices of `spacings` (m) against the nominal spacing `nominal` (m).
pub fn iso_indices(spacings: &[f64], nominal: f64) -> IsoIndices {
    let n = spacings.len();
    if n == 0 {
        return IsoIndices::default();
    }
    let pct = |k: usize| 100.0 * k as f64 / n as f64;
    let singles: Vec<f64> = spacings
        .iter()
        .copied()
        .filter(|&x| x > 0.5 * nominal && x <= 1.5 * nominal)
        .collect();
    let multiples = spacings.iter().filter(|&&x| x <= 0.5 * nominal).count();
    let (mean_s, sd_s) = if singles.len() > 1 {
        mean_sd(&singles)
    } else {
        (f64::NAN, f64::NAN)
    };
    IsoIndices {
        spacings: n,
        quality_of_feed: pct(singles.len()),
        multiple: pct(multiples),
        miss: pct(n - singles.len() - multiples),
        precision: 100.0 * sd_s / nominal,
        cv_singles: 100.0 * sd_s / mean_s,
        mean_spacing: spacings.iter().sum::<f64>() / n as f64,
    }
}

/// What a seeder run reports.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SeederResult {
    /// Wheel speed (rpm).
    pub rpm: f64,
    /// Forward speed (m/s).
    pub forward_speed: f64,
    /// Nominal spacing (m).
    pub nominal_spacing: f64,
    /// The indices of the spacings after the warm-up.
    pub indices: IsoIndices,
    /// Spacings used (m), in order.
    pub spacings: Vec<f64>,
    /// Outlet crossing times, all (s).
    pub outlet_times: Vec<f64>,
    /// Seeds counted at the outlet.
    pub counted: usize,
    /// Seeds created by the factory.
    pub created: usize,
    /// Seeds removed because they left the domain.
    pub left_domain: usize,
    /// Seeds that left the domain without being counted at the outlet (a leak: should be 0).
    pub left_uncounted: usize,
    /// Steps.
    pub steps: u64,
    /// Time step (s).
    pub time_step_s: f64,
    /// Simulated time (s).
    pub sim_time_s: f64,
    /// Wall-clock time (s).
    pub wall_time_s: f64,
    /// Seeds crushed in a jam between the wheel and the seed mass and removed, in order.
    pub crushed: Vec<crate::api::CrushedSeed>,
}

/// Run the seeder for `cfg.duration`; meshes go to `mesh_dir`, VTK frames (when
/// `cfg.vtk_interval` > 0), `side_view.png` (the last instant) and `result.json` to `out_dir`
/// when given. `progress` gets the
/// simulated time and the outlet count about every 0.05 s.
pub fn run_seeder(
    cfg: &SeederConfig,
    mesh_dir: &Path,
    out_dir: Option<&Path>,
    progress: &mut dyn FnMut(f64, usize),
) -> Result<SeederResult> {
    let start = Instant::now();
    let (mut sim, parts) = build(cfg, mesh_dir)?;
    let mut vtk = match out_dir {
        Some(d) if cfg.vtk_interval > 0.0 => Some(VtkWriter::new(&d.join("vtk"))?),
        _ => None,
    };
    let interval = if cfg.vtk_interval > 0.0 {
        cfg.vtk_interval.min(0.05)
    } else {
        0.05
    };
    let mut next_frame = 0.0;
    let steps = sim.run_for_observed(cfg.duration, interval, |s| {
        progress(s.time(), s.sensor(parts.outlet).count());
        if let Some(v) = vtk.as_mut() {
            if s.time() + 0.5 * s.time_step() >= next_frame {
                s.write_vtk(v)?;
                next_frame += cfg.vtk_interval;
            }
        }
        Ok(())
    })?;
    if let Some(d) = out_dir {
        write_side_view(cfg, &sim, &d.join("side_view.png"), 480)?;
    }
    finish(cfg, &sim, parts, steps, start, out_dir)
}

/// Summarise a finished run.
fn finish(
    cfg: &SeederConfig,
    sim: &Simulation,
    parts: SeederParts,
    steps: u64,
    start: Instant,
    out_dir: Option<&Path>,
) -> Result<SeederResult> {
    let events = sim.sensor(parts.outlet).events();
    let mut times: Vec<f64> = events.iter().map(|e| e.time).collect();
    times.sort_by(f64::total_cmp);
    let used: Vec<f64> = times.iter().copied().filter(|&t| t >= cfg.warmup).collect();
    let spacings: Vec<f64> = used
        .windows(2)
        .map(|w| (w[1] - w[0]) * cfg.forward_speed)
        .collect();
    let counted: std::collections::BTreeSet<usize> = events.iter().map(|e| e.seed).collect();
    let left = sim.left_domain();
    let result = SeederResult {
        rpm: cfg.rpm,
        forward_speed: cfg.forward_speed,
        nominal_spacing: cfg.nominal_spacing(),
        indices: iso_indices(&spacings, cfg.nominal_spacing()),
        spacings,
        outlet_times: times,
        counted: events.len(),
        created: sim.seeds_created(),
        left_domain: left.len(),
        left_uncounted: left
            .iter()
            .filter(|l| !counted.contains(&l.seed.index()))
            .count(),
        crushed: sim.crushed().to_vec(),
        steps,
        time_step_s: sim.time_step(),
        sim_time_s: sim.time(),
        wall_time_s: start.elapsed().as_secs_f64(),
    };
    if let Some(d) = out_dir {
        let json =
            serde_json::to_string_pretty(&result).map_err(|e| Error::invalid(e.to_string()))?;
        crate::output::write_file(&d.join("result.json"), json.as_bytes())?;
    }
    Ok(result)
}

/// The config of one wheel speed of a sweep (ground drive): `base` at `rpm`, the forward speed
/// that keeps the nominal spacing, a warm-up of 0.6 s plus one revolution and `seeds` seeds
/// metered after it.
pub fn sweep_config(base: &SeederConfig, rpm: f64, seeds: f64) -> SeederConfig {
    let mut c = base.clone();
    c.rpm = rpm;
    c.forward_speed = base.nominal_spacing() * c.wheel.cells as f64 * rpm / 60.0;
    c.warmup = 0.6 + 60.0 / rpm;
    c.duration = c.warmup + seeds / c.seed_rate();
    c
}

/// The columns of the sweep table `sweep.csv` after `rpm` (its wall times are in
/// `sweep.timings.csv`).
pub const SWEEP_COLUMNS: [&str; 9] = [
    "forward_speed_m_s",
    "spacings",
    "quality_of_feed",
    "multiple",
    "miss",
    "precision",
    "cv_singles",
    "created",
    "crushed",
];

/// The values of a run in the columns [`SWEEP_COLUMNS`].
pub fn sweep_values(r: &SeederResult) -> Vec<f64> {
    let i = &r.indices;
    vec![
        r.forward_speed,
        i.spacings as f64,
        i.quality_of_feed,
        i.multiple,
        i.miss,
        i.precision,
        i.cv_singles,
        r.created as f64,
        r.crushed.len() as f64,
    ]
}

/// One row of a sweep: the wheel speed, the values of [`SWEEP_COLUMNS`], the run's wall time.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRow {
    /// Wheel speed, rpm.
    pub rpm: f64,
    /// Values of [`SWEEP_COLUMNS`], in order.
    pub values: Vec<f64>,
    /// Wall-clock time of the run, s.
    pub wall_time_s: f64,
}

/// Write `dir/sweep.csv` (`rpm` and [`SWEEP_COLUMNS`], one row per speed in the given order; no
/// wall-clock value, so the same sweep gives the same bytes) and `dir/sweep.timings.csv`
/// (`rpm, wall_time_s`).
pub fn write_sweep(dir: &Path, rows: &[SweepRow]) -> Result<()> {
    let mut csv = format!("rpm,{}\n", SWEEP_COLUMNS.join(","));
    let mut times = String::from("rpm,wall_time_s\n");
    for r in rows {
        let cells: Vec<String> = std::iter::once(r.rpm)
            .chain(r.values.iter().copied())
            .map(|v| format!("{v}"))
            .collect();
        csv += &(cells.join(",") + "\n");
        times += &format!("{},{}\n", r.rpm, r.wall_time_s);
    }
    crate::output::write_atomic(&dir.join("sweep.csv"), csv.as_bytes())?;
    crate::output::write_atomic(&dir.join("sweep.timings.csv"), times.as_bytes())
}

/// Draw a side view (x right, z up, looking along +y) of the device and the seeds at the
/// simulation's current time into a PNG of `width` pixels.
pub fn write_side_view(
    cfg: &SeederConfig,
    sim: &Simulation,
    path: &Path,
    width: u32,
) -> Result<()> {
    let d = cfg.domain();
    let (x0, x1, z0, z1) = (d.min[0], d.max[0], d.min[2], d.max[2]);
    let scale = width as f64 / (x1 - x0);
    let height = ((z1 - z0) * scale).ceil() as u32;
    let mut img = image::RgbImage::from_pixel(width, height, image::Rgb([255, 255, 255]));
    let px = |x: f64, z: f64| ((x - x0) * scale, (z1 - z) * scale);
    let line = |img: &mut image::RgbImage, a: (f64, f64), b: (f64, f64), c: [u8; 3]| {
        let (pa, pb) = (px(a.0, a.1), px(b.0, b.1));
        let n = ((pb.0 - pa.0).abs().max((pb.1 - pa.1).abs()).ceil() as usize).max(1);
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let (u, v) = (pa.0 + t * (pb.0 - pa.0), pa.1 + t * (pb.1 - pa.1));
            if u >= 0.0 && v >= 0.0 && (u as u32) < img.width() && (v as u32) < img.height() {
                img.put_pixel(u as u32, v as u32, image::Rgb(c));
            }
        }
    };
    let angle = cfg.rpm * 6.0 * sim.time(); // degrees turned
    let wheel: Vec<(f64, f64)> = wheel_profile(&cfg.wheel)
        .into_iter()
        .map(|(x, z)| {
            let r = (x * x + z * z).sqrt();
            polar(x.atan2(z).to_degrees() + angle, r)
        })
        .collect();
    for k in 0..wheel.len() {
        line(
            &mut img,
            wheel[k],
            wheel[(k + 1) % wheel.len()],
            [40, 40, 40],
        );
    }
    let h = &cfg.housing;
    let r_s = 0.5 * cfg.wheel.outer_diameter + h.seal_gap;
    let mut housing = vec![(h.box_back_x, h.box_top), (h.box_back_x, h.floor_back_z)];
    housing.extend(arc_points(h.seal_angle_deg, h.seal_angle_deg - 9.0, r_s));
    for w in housing.windows(2) {
        line(&mut img, w[0], w[1], [40, 40, 40]);
    }
    let t = &cfg.tube;
    let top = cfg.tube_top_z();
    for side in [-1.0, 1.0] {
        let p = |r: f64, z: f64| (t.axis_x + side * r, z);
        let mid = top - t.funnel_height;
        line(
            &mut img,
            p(0.5 * t.funnel_diameter, top),
            p(0.5 * t.diameter, mid),
            [40, 40, 40],
        );
        line(
            &mut img,
            p(0.5 * t.diameter, mid),
            p(0.5 * t.diameter, cfg.outlet_z()),
            [40, 40, 40],
        );
    }
    let sensor = cfg.outlet_z();
    line(
        &mut img,
        (t.axis_x - 0.5 * t.diameter, sensor),
        (t.axis_x + 0.5 * t.diameter, sensor),
        [220, 40, 40],
    );
    for s in sim.seeds() {
        for (c, r) in sim.seed_spheres(s.id) {
            let (u, v) = px(c.x, c.z);
            let rp = r * scale;
            let (ulo, uhi) = ((u - rp).floor().max(0.0) as u32, (u + rp).ceil() as u32);
            let (vlo, vhi) = ((v - rp).floor().max(0.0) as u32, (v + rp).ceil() as u32);
            for i in ulo..uhi.min(width) {
                for j in vlo..vhi.min(height) {
                    let (du, dv) = (i as f64 + 0.5 - u, j as f64 + 0.5 - v);
                    if du * du + dv * dv <= rp * rp {
                        img.put_pixel(i, j, image::Rgb([196, 140, 80]));
                    }
                }
            }
        }
    }
    if let Some(p) = path.parent() {
        std::fs::create_dir_all(p).map_err(|e| Error::io(p, e))?;
    }
    img.save(path)
        .map_err(|e| Error::invalid(format!("{}: {e}", path.display())))
}
