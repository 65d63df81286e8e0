//! Our side of the side-by-side comparison with LIGGGHTS 3.8 (`benches/peers/`).
//!
//! The hollow-cylinder repose scene of `ReposeConfig` (80 mm x 150 mm steel cylinder on a steel
//! plate, 450 seeds at 2000 /s, the paper's calibrated optimum), but on a FIXED schedule so that
//! both codes take exactly the same steps: fill and settle until `--t-lift`, lift the cylinder at
//! `--lift-speed` for `--lift-height`, let the pile settle until `--t-end`. (The `repose`
//! experiment instead starts the lift when the bed is calm; the two codes would then not run the
//! same number of steps.)
//!
//! Subcommands (all print one JSON object on stdout):
//!
//! * `clump --spheres N --out FILE.csv` writes the N-sphere peanut chain (the test helper
//!   `chain_peanut`, mirrored) as `x,y,z,r` rows, and prints the mass and principal inertia of
//!   the sphere union at 1390 kg/m^3 (voxel integration), to be used by both codes.
//! * `run --clump FILE.csv [--seed S] [--t-lift T] [--t-end T] [--lift-speed V]
//!   [--lift-height H] [--attractive clamp|allow] [--dt S] [--out DIR]` runs our side; writes
//!   `DIR/bed.csv` (spheres at the start of the lift) and `DIR/final.csv` (final spheres), and
//!   prints steps, time step, wall times, sphere-steps per second, bed height and angle.
//! * `measure --spheres FILE.csv [--bed FILE.csv]` applies OUR measurement
//!   (`clumpdem::measure::measure_pile`) and our bed-height rule to a sphere list (e.g. one
//!   converted from a LIGGGHTS dump).
//!
//! Run: `cargo run --release --example peer_scene -- run --clump out/peers/clump-11.csv`.
//! Single-threaded: the engine has no intra-run threads (yet); `RAYON_NUM_THREADS` only affects
//! the measurement.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{anyhow, bail, Context, Result};
use clumpdem::clump::{ClumpModel, ClumpSphere};
use clumpdem::experiments::repose::{build_world, pile_spheres, remove_lost, ReposeConfig};
use clumpdem::material::AttractiveForce;
use clumpdem::measure::{measure_pile, MeasureConfig, PileSphere};
use clumpdem::world::Motion;
use serde_json::json;

/// Peanut kernel half axes (m): the paper's 17.16 x 8.09 x 7.41 mm.
const HALF_AXES: (f64, f64, f64) = (8.58e-3, 4.045e-3, 3.705e-3);
const DENSITY: f64 = 1390.0;

/// Command-line options as `--key value` pairs after the subcommand.
struct Opts(Vec<(String, String)>);

impl Opts {
    fn parse(args: &[String]) -> Result<Self> {
        let mut v = Vec::new();
        let mut it = args.iter();
        while let Some(k) = it.next() {
            let key = k
                .strip_prefix("--")
                .ok_or_else(|| anyhow!("expected --option, got `{k}`"))?;
            let val = it.next().ok_or_else(|| anyhow!("--{key} needs a value"))?;
            v.push((key.to_string(), val.clone()));
        }
        Ok(Opts(v))
    }
    fn get(&self, k: &str) -> Option<&str> {
        self.0
            .iter()
            .rev()
            .find(|(a, _)| a == k)
            .map(|(_, b)| b.as_str())
    }
    fn f64_or(&self, k: &str, d: f64) -> Result<f64> {
        match self.get(k) {
            Some(s) => s.parse().with_context(|| format!("--{k} = `{s}`")),
            None => Ok(d),
        }
    }
    fn req(&self, k: &str) -> Result<&str> {
        self.get(k).ok_or_else(|| anyhow!("--{k} is required"))
    }
}

/// The chain peanut of `tests/common/mod.rs::chain_peanut` (sphere centres and radii only).
fn chain_spheres(n: usize) -> Vec<[f64; 4]> {
    let (a, b, c) = HALF_AXES;
    let r0 = 0.5 * (b + c);
    let span = a - 0.8 * r0;
    (0..n)
        .map(|k| {
            let x = -span + 2.0 * span * k as f64 / (n - 1) as f64;
            let r = r0 * (1.0 - (x / a).powi(2)).sqrt().max(0.45);
            [x, 0.0, 0.0, r]
        })
        .collect()
}

/// Mass, centre of mass and inertia tensor (about the centre) of the union of spheres at
/// `DENSITY`, by voxels of edge `h`.
fn union_mass_properties(sph: &[[f64; 4]], h: f64) -> (f64, [f64; 3], [[f64; 3]; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for s in sph {
        for k in 0..3 {
            lo[k] = lo[k].min(s[k] - s[3]);
            hi[k] = hi[k].max(s[k] + s[3]);
        }
    }
    let n: Vec<usize> = (0..3)
        .map(|k| ((hi[k] - lo[k]) / h).ceil() as usize)
        .collect();
    let dv = h * h * h;
    let (mut m, mut s1, mut s2) = (0.0, [0.0; 3], [[0.0; 3]; 3]);
    for i in 0..n[0] {
        for j in 0..n[1] {
            for l in 0..n[2] {
                let p = [
                    lo[0] + (i as f64 + 0.5) * h,
                    lo[1] + (j as f64 + 0.5) * h,
                    lo[2] + (l as f64 + 0.5) * h,
                ];
                let inside = sph.iter().any(|s| {
                    (p[0] - s[0]).powi(2) + (p[1] - s[1]).powi(2) + (p[2] - s[2]).powi(2)
                        <= s[3] * s[3]
                });
                if inside {
                    m += dv;
                    for a in 0..3 {
                        s1[a] += dv * p[a];
                        for b in 0..3 {
                            s2[a][b] += dv * p[a] * p[b];
                        }
                    }
                }
            }
        }
    }
    let com = [s1[0] / m, s1[1] / m, s1[2] / m];
    let mut inertia = [[0.0; 3]; 3];
    for a in 0..3 {
        for b in 0..3 {
            // second moment about the centre of mass
            let c = s2[a][b] - m * com[a] * com[b];
            inertia[a][b] = -c;
        }
    }
    let tr =
        (s2[0][0] + s2[1][1] + s2[2][2]) - m * (com[0].powi(2) + com[1].powi(2) + com[2].powi(2));
    for a in 0..3 {
        inertia[a][a] += tr;
    }
    for row in inertia.iter_mut() {
        for x in row.iter_mut() {
            *x *= DENSITY;
        }
    }
    (DENSITY * m, com, inertia)
}

fn read_spheres(path: &Path) -> Result<Vec<[f64; 4]>> {
    let text = std::fs::read_to_string(path).with_context(|| path.display().to_string())?;
    let mut v = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') || line.starts_with('x') {
            continue;
        }
        let f: Vec<f64> = line
            .split(|c| c == ',' || c == ' ' || c == '\t')
            .filter(|s| !s.is_empty())
            .map(|s| s.parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .with_context(|| format!("{}:{}", path.display(), k + 1))?;
        if f.len() != 4 {
            bail!("{}:{}: expected x,y,z,r", path.display(), k + 1);
        }
        v.push([f[0], f[1], f[2], f[3]]);
    }
    Ok(v)
}

fn write_spheres(path: &Path, sph: &[PileSphere]) -> Result<()> {
    let mut s = String::from("x,y,z,r\n");
    for p in sph {
        s += &format!(
            "{:.9e},{:.9e},{:.9e},{:.9e}\n",
            p.center[0], p.center[1], p.center[2], p.radius
        );
    }
    std::fs::write(path, s).with_context(|| path.display().to_string())
}

/// The clump model of a CSV: mass properties of the union; the chain lies on a principal axis.
fn clump_model(path: &Path) -> Result<ClumpModel> {
    let sph = read_spheres(path)?;
    let (mass, com, inertia) = union_mass_properties(&sph, 5e-5);
    let off = inertia[0][1].abs() + inertia[0][2].abs() + inertia[1][2].abs();
    if off > 1e-3 * inertia[0][0] || com.iter().any(|c| c.abs() > 1e-5) {
        bail!(
            "{}: body frame is not principal / centred (com {com:?})",
            path.display()
        );
    }
    Ok(ClumpModel {
        name: path.file_stem().unwrap().to_string_lossy().into_owned(),
        spheres: sph
            .iter()
            .map(|s| ClumpSphere {
                center: [s[0], s[1], s[2]],
                radius: s[3],
                surface: true,
            })
            .collect(),
        mass,
        principal_inertia: [inertia[0][0], inertia[1][1], inertia[2][2]],
    })
}

/// Bed height of the spheres inside the cylinder (radius `rc` about the z axis):
/// `2 x` the volume-weighted mean sphere-centre height (a uniform column of height H has its
/// centroid at H/2) and the 95th percentile of the sphere tops.
fn bed_height(sph: &[PileSphere], rc: f64) -> serde_json::Value {
    let inside: Vec<&PileSphere> = sph
        .iter()
        .filter(|s| s.center[0].hypot(s.center[1]) < rc && s.center[2] > -0.01)
        .collect();
    let w: f64 = inside.iter().map(|s| s.radius.powi(3)).sum();
    let zc: f64 = inside
        .iter()
        .map(|s| s.radius.powi(3) * s.center[2])
        .sum::<f64>()
        / w;
    let mut tops: Vec<f64> = inside.iter().map(|s| s.center[2] + s.radius).collect();
    tops.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let p95 = tops[((tops.len() as f64 * 0.95) as usize).min(tops.len() - 1)];
    json!({
        "bed_height_centroid_m": 2.0 * zc,
        "bed_top_p95_m": p95,
        "spheres_in_cylinder": inside.len(),
    })
}

fn measure_json(sph: &[PileSphere], cfg: &MeasureConfig) -> Result<serde_json::Value> {
    let mut c = cfg.clone();
    c.plate_z_m = 0.0;
    let m = match measure_pile(sph, &c) {
        Ok(m) => m,
        Err(e) => return Ok(json!({ "error": e.to_string(), "spheres": sph.len() })),
    };
    Ok(json!({
        "angle_deg": m.angle_deg,
        "angle_sd_deg": m.angle_sd_deg,
        "angles_by_view": m.angles_by_view,
        "surface_angle_deg": m.surface.angle_deg,
        "pile_height_m": m.pile_height_m,
        "pile_base_radius_m": m.pile_base_radius_m,
        "spheres": sph.len(),
    }))
}

fn cmd_clump(o: &Opts) -> Result<()> {
    let n: usize = o.req("spheres")?.parse()?;
    if n < 2 {
        bail!("--spheres must be >= 2");
    }
    let out = PathBuf::from(o.req("out")?);
    if let Some(d) = out.parent() {
        std::fs::create_dir_all(d)?;
    }
    let sph = chain_spheres(n);
    let mut s = String::from("x,y,z,r\n");
    for p in &sph {
        s += &format!("{:.9e},{:.9e},{:.9e},{:.9e}\n", p[0], p[1], p[2], p[3]);
    }
    std::fs::write(&out, s)?;
    let m = clump_model(&out)?;
    println!(
        "{}",
        json!({
            "file": out,
            "spheres": n,
            "mass_kg": m.mass,
            "inertia_kgm2": m.principal_inertia,
            "min_radius_m": m.min_radius(),
            "density": DENSITY,
        })
    );
    Ok(())
}

fn cmd_run(o: &Opts) -> Result<()> {
    let clump = clump_model(Path::new(o.req("clump")?))?;
    let mut cfg =
        ReposeConfig::from_toml(include_str!("../assets/presets/peanut_verification.toml"))?;
    cfg.vtk_interval = 0.0;
    cfg.seed = o.f64_or("seed", 1.0)? as u64;
    cfg.cylinder.lift_speed = o.f64_or("lift-speed", 0.1)?;
    cfg.cylinder.lift_height = o.f64_or("lift-height", 0.15)?;
    cfg.contact.attractive = match o.get("attractive").unwrap_or("clamp") {
        "clamp" => AttractiveForce::Clamp,
        "allow" => AttractiveForce::Allow,
        x => bail!("--attractive `{x}`: clamp or allow"),
    };
    cfg.contact.sleep.speed = o.f64_or("sleep-speed", 0.0)?;
    cfg.contact.sleep.calm_time = o.f64_or("sleep-calm-time", 0.01)?;
    if let Some(dt) = o.get("dt") {
        cfg.time_step.rule = clumpdem::material::TimeStepRule::Fixed;
        cfg.time_step.fixed = dt.parse()?;
    }
    let t_lift = o.f64_or("t-lift", 1.0)?;
    let t_end = o.f64_or("t-end", 3.0)?;
    let lift_time = cfg.cylinder.lift_height / cfg.cylinder.lift_speed;
    if t_lift + lift_time > t_end {
        bail!("t-lift + lift time {lift_time} s > t-end");
    }
    let out = o.get("out").map(PathBuf::from);
    if let Some(d) = &out {
        std::fs::create_dir_all(d)?;
    }
    cfg.validate()?;

    let start = Instant::now();
    let (mut w, st, cyl, dt, _stable) = build_world(&cfg, &clump)?;
    let n_lift = (t_lift / dt).round() as u64;
    let n_total = (t_end / dt).round() as u64;
    let factory = w.add_factory(st, cfg.factory_config(), cfg.seed)?;
    // the step loop alone, as LIGGGHTS's "Loop time" (which leaves out its setup too)
    let loop_start = Instant::now();
    let mut bed = json!(null);
    let mut ke_at_lift = f64::NAN;
    let mut wall_fill = 0.0;
    let mut lost = 0usize;
    let h = cfg.plate_half_size;
    while w.steps() < n_total {
        w.step()?;
        if w.steps() % 1000 == 0 {
            // the repose experiment's rule: seeds below or beyond the plate are removed
            lost += remove_lost(&mut w, h);
        }
        if w.steps() == n_lift {
            let sph = pile_spheres(w.world());
            bed = bed_height(&sph, 0.5 * cfg.cylinder.inner_diameter);
            ke_at_lift = w.kinetic_energy() / w.seed_count().max(1) as f64;
            if let Some(d) = &out {
                write_spheres(&d.join("bed.csv"), &sph)?;
            }
            wall_fill = start.elapsed().as_secs_f64();
            let lift = Motion::translate(
                [0.0, 0.0, cfg.cylinder.lift_speed],
                w.time(),
                w.time() + lift_time,
            );
            w.set_part_motion(cyl, lift)?;
        }
    }
    let wall = start.elapsed().as_secs_f64();
    let loop_time = loop_start.elapsed().as_secs_f64();
    let sph = pile_spheres(w.world());
    if let Some(d) = &out {
        write_spheres(&d.join("final.csv"), &sph)?;
    }
    let m = measure_json(&sph, &cfg.measure)?;
    let created = w.factory_created(factory);
    let spheres_total = created * clump.spheres.len();
    println!(
        "{}",
        json!({
            "code": "clumpdem",
            "seed": cfg.seed,
            "attractive": o.get("attractive").unwrap_or("clamp"),
            "clump_spheres": clump.spheres.len(),
            "clump_mass_kg": clump.mass,
            "seeds": created,
            "seeds_lost": lost,
            "time_step_s": dt,
            "steps": w.steps(),
            "lift_step": n_lift,
            "sim_time_s": w.time(),
            "wall_time_s": wall,
            "loop_time_s": loop_time,
            "wall_fill_s": wall_fill,
            "sphere_steps_per_s": spheres_total as f64 * w.steps() as f64 / loop_time,
            "ke_per_seed_at_lift_j": ke_at_lift,
            "bed": bed,
            "final": m,
        })
    );
    Ok(())
}

fn cmd_measure(o: &Opts) -> Result<()> {
    let to_pile = |v: Vec<[f64; 4]>| -> Vec<PileSphere> {
        v.into_iter()
            .map(|s| PileSphere {
                center: [s[0], s[1], s[2]],
                radius: s[3],
            })
            .collect()
    };
    let fin = to_pile(read_spheres(Path::new(o.req("spheres")?))?);
    let cfg = ReposeConfig::default();
    let m = measure_json(&fin, &cfg.measure)?;
    let bed = match o.get("bed") {
        Some(p) => bed_height(
            &to_pile(read_spheres(Path::new(p))?),
            0.5 * cfg.cylinder.inner_diameter,
        ),
        None => json!(null),
    };
    println!("{}", json!({ "bed": bed, "final": m }));
    Ok(())
}

fn main() -> Result<()> {
    clumpdem::study::schedule::run_parallel_loops_here();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (cmd, rest) = args
        .split_first()
        .ok_or_else(|| anyhow!("usage: peer_scene clump|run|measure --option value ..."))?;
    let o = Opts::parse(rest)?;
    match cmd.as_str() {
        "clump" => cmd_clump(&o),
        "run" => cmd_run(&o),
        "measure" => cmd_measure(&o),
        x => bail!("unknown subcommand `{x}`: clump, run or measure"),
    }
}
