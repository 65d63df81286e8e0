//! Hopper-discharge benchmark: a flat-bottomed steel hopper with a central orifice, filled with
//! N seeds on a jittered lattice, settled on the closed gate, then discharging under gravity.
//! Times K steps of the flowing hopper and prints the cost per step and per seed-step, the
//! touching sphere pairs, the peak memory and the discharge rate over the steady window
//! (null when K steps end before it), with Beverloo's rate for the measured bulk density.
//!
//! Run: `cargo run --release --example hopper -- --seeds 4500 --clump chain-11 --json`
//! (`--steps K` times K steps from the opening; `--threads T`; see `docs/hopper.md`).

use std::time::Instant;

use clap::Parser;
use clumpdem::api::PhaseTimes;
use clumpdem::experiments::hopper::{Hopper, HopperClump, HopperConfig};
use serde::Serialize;

/// Command line of the hopper benchmark.
#[derive(Parser, Debug)]
#[command(about = "Hopper discharge: cost per step at hopper scale and the discharge rate")]
struct Args {
    /// Number of seeds.
    #[arg(long, default_value_t = 4500)]
    seeds: usize,
    /// Seed model: chain-N, peanut-N (368, 607, 1176, 2823, 9772) or sphere-D (D in mm).
    #[arg(long, default_value = "chain-11")]
    clump: String,
    /// Steps timed from the opening of the gate [default: to the end of the steady window].
    #[arg(long)]
    steps: Option<u64>,
    /// Worker threads [default: every core].
    #[arg(long)]
    threads: Option<usize>,
    /// Settling time on the closed gate (s) [default: the config's 0.3 s].
    #[arg(long)]
    settle_time: Option<f64>,
    /// Start of the rate's window after the opening (s) [default: the config's 0.1 s].
    #[arg(long)]
    flow_start: Option<f64>,
    /// Length of the rate's window (s) [default: the config's 0.2 s].
    #[arg(long)]
    flow_window: Option<f64>,
    /// Orifice diameter (mm) [default: six volume-equivalent seed diameters].
    #[arg(long)]
    orifice_mm: Option<f64>,
    /// Hopper diameter (mm) [default: sized for the seeds, see `HopperConfig::for_seeds`].
    #[arg(long)]
    diameter_mm: Option<f64>,
    /// Static friction of both interactions [default: the calibrated set].
    #[arg(long)]
    static_friction: Option<f64>,
    /// Rolling friction of both interactions [default: the calibrated set].
    #[arg(long)]
    rolling_friction: Option<f64>,
    /// Cylinder height (m) [default: sized for the seeds].
    #[arg(long)]
    height: Option<f64>,
    /// Lattice spacing in seed widths [default: 1.5, 1.1 for spheres].
    #[arg(long)]
    lattice_spacing: Option<f64>,
    /// Lattice jitter as a fraction of the spacing [default: 0.05].
    #[arg(long)]
    jitter: Option<f64>,
    /// Random seed of the lattice.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Time each stage of the timed steps (`step_profiled`) and report it per touching pair.
    #[arg(long)]
    profile: bool,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// Largest difference of the two halves' rates, as a fraction of the window's rate, for a
/// steady flow.
const STEADY: f64 = 0.2;

/// What the benchmark prints.
#[derive(Serialize, Debug)]
struct Report {
    seeds: usize,
    clump: String,
    spheres_per_seed: usize,
    threads: usize,
    steps: u64,
    time_step_s: f64,
    ms_per_step: f64,
    ns_per_seed_step: f64,
    seeds_in_hopper_mean: f64,
    touching_pairs: f64,
    touching_pairs_per_seed: f64,
    peak_memory_bytes: Option<u64>,
    peak_memory_bytes_per_sphere: Option<f64>,
    /// Seed-seed and seed-wall pair blocks after the timed steps.
    pair_blocks: [usize; 2],
    /// Listed sphere pairs (seed-seed plus seed-wall) after the timed steps.
    listed_pairs: usize,
    discharge_rate_kg_s: Option<f64>,
    discharge_halves_kg_s: Option<[f64; 2]>,
    discharge_steady: Option<bool>,
    beverloo_rate_kg_s: f64,
    bulk_density_kg_m3: f64,
    bed_height_m: f64,
    hopper_diameter_m: f64,
    orifice_diameter_m: f64,
    seed_diameter_m: f64,
    fill_s: f64,
    settle_steps: u64,
    settle_s: f64,
    /// With `--profile`: each stage's time per touching pair and step (ns), in step order.
    stages_ns_per_touching_pair: Option<Vec<(&'static str, f64)>>,
    /// With `--profile`: the bytes each stage must at least move per touching pair and step
    /// (`sim::traffic::bytes_per_step`, the bed after the timed steps).
    stages_bytes_per_touching_pair: Option<Vec<(&'static str, f64)>>,
    /// With `--profile`: the bandwidth those bytes achieve in each stage's time (GB/s).
    stages_gb_s: Option<Vec<(&'static str, f64)>>,
    /// With `--profile`: this machine's STREAM triad on the benchmark's threads (GB/s), the
    /// DRAM bound to set the stages' bandwidth against (measured after the peak memory).
    stream_triad_gb_s: Option<f64>,
}

fn main() -> anyhow::Result<()> {
    let a = Args::parse();
    let threads = match a.threads {
        Some(t) => {
            rayon::ThreadPoolBuilder::new()
                .num_threads(t.max(1))
                .use_current_thread()
                .build_global()?;
            t.max(1)
        }
        None => {
            clumpdem::study::schedule::run_parallel_loops_here();
            rayon::current_num_threads()
        }
    };
    let mut cfg = HopperConfig::for_seeds(a.seeds, HopperClump::parse(&a.clump)?);
    cfg.seed = a.seed;
    if let Some(t) = a.settle_time {
        cfg.settle_time = t;
    }
    if let Some(t) = a.flow_start {
        cfg.flow_start = t;
    }
    if let Some(t) = a.flow_window {
        cfg.flow_window = t;
    }
    if let Some(d) = a.orifice_mm {
        cfg.hopper.orifice_diameter = 1e-3 * d;
    }
    if let Some(d) = a.diameter_mm {
        cfg.hopper.diameter = 1e-3 * d;
    }
    if let Some(x) = a.lattice_spacing {
        cfg.lattice.spacing = x;
    }
    if let Some(x) = a.jitter {
        cfg.lattice.jitter = x;
    }
    if let Some(h) = a.height {
        cfg.hopper.height = h;
    }
    for it in [&mut cfg.seed_seed, &mut cfg.seed_steel] {
        if let Some(m) = a.static_friction {
            it.static_friction = m;
        }
        if let Some(m) = a.rolling_friction {
            it.rolling_friction = m;
        }
    }
    let start = Instant::now();
    let mut hopper = Hopper::build(&cfg)?;
    hopper.fill()?;
    let fill_s = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let settle_steps = hopper.settle()?;
    let settle_s = start.elapsed().as_secs_f64();
    let bed = hopper.bed();
    let (_, t1) = cfg.window();
    let dt = hopper.time_step;
    let steps = a
        .steps
        .unwrap_or(((t1 - hopper.sim.time()) / dt).ceil().max(1.0) as u64);
    let (mut pairs, mut seeds) = (0usize, 0usize);
    let mut times = PhaseTimes::default();
    let start = Instant::now();
    for _ in 0..steps {
        let s = match a.profile {
            true => hopper.step_profiled(&mut times)?,
            false => hopper.step()?,
        };
        pairs += s.contacts + s.wall_contacts;
        seeds += hopper.sim.seed_count();
    }
    let wall = start.elapsed().as_secs_f64();
    let discharge = hopper.discharge();
    let peak = peak_memory_bytes();
    let spheres = hopper.model.spheres.len();
    let n = steps.max(1) as f64;
    let traffic = a
        .profile
        .then(|| stage_traffic(&times, hopper.sim.world(), threads));
    let lists = &hopper.sim.world().contacts;
    let seeds_mean = seeds as f64 / n;
    let r = Report {
        seeds: a.seeds,
        clump: a.clump.clone(),
        spheres_per_seed: spheres,
        threads,
        steps,
        time_step_s: dt,
        ms_per_step: 1e3 * wall / n,
        ns_per_seed_step: 1e9 * wall / n / seeds_mean.max(1.0),
        seeds_in_hopper_mean: seeds_mean,
        touching_pairs: pairs as f64 / n,
        touching_pairs_per_seed: pairs as f64 / n / seeds_mean.max(1.0),
        peak_memory_bytes: peak,
        peak_memory_bytes_per_sphere: peak.map(|p| p as f64 / (a.seeds * spheres) as f64),
        pair_blocks: [lists.seed_blocks.len(), lists.wall_blocks.len()],
        listed_pairs: lists.listed_pairs(),
        discharge_rate_kg_s: discharge.map(|d| d.rate_kg_s),
        discharge_halves_kg_s: discharge.map(|d| [d.first_half_kg_s, d.second_half_kg_s]),
        discharge_steady: discharge
            .map(|d| (d.first_half_kg_s - d.second_half_kg_s).abs() <= STEADY * d.rate_kg_s),
        beverloo_rate_kg_s: hopper.beverloo(bed.bulk_density),
        bulk_density_kg_m3: bed.bulk_density,
        bed_height_m: bed.bed_height,
        hopper_diameter_m: cfg.hopper.diameter,
        orifice_diameter_m: cfg.hopper.orifice_diameter,
        seed_diameter_m: hopper.seed_diameter(),
        fill_s,
        settle_steps,
        settle_s,
        stages_ns_per_touching_pair: a.profile.then(|| times.ns_per_touching_pair()),
        stages_bytes_per_touching_pair: traffic.as_ref().map(|t| t.0.clone()),
        stages_gb_s: traffic.as_ref().map(|t| t.1.clone()),
        stream_triad_gb_s: traffic.as_ref().map(|t| t.2),
    };
    if a.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        print_text(&r);
    }
    Ok(())
}

fn print_text(r: &Report) {
    println!(
        "hopper: {} seeds of {} ({} spheres), D = {:.0} mm, orifice {:.0} mm, {} threads",
        r.seeds,
        r.clump,
        r.spheres_per_seed,
        1e3 * r.hopper_diameter_m,
        1e3 * r.orifice_diameter_m,
        r.threads
    );
    println!(
        "bed: {:.0} mm tall, bulk density {:.0} kg/m^3; settled in {} steps ({:.1} s)",
        1e3 * r.bed_height_m,
        r.bulk_density_kg_m3,
        r.settle_steps,
        r.settle_s
    );
    println!(
        "flow: {} steps of {:.2e} s: {:.3} ms per step, {:.0} ns per seed-step, {:.0} touching pairs",
        r.steps, r.time_step_s, r.ms_per_step, r.ns_per_seed_step, r.touching_pairs
    );
    match r.discharge_rate_kg_s {
        Some(w) => println!(
            "discharge rate {:.4} kg/s (Beverloo C = 0.58, k = 1.5: {:.4} kg/s)",
            w, r.beverloo_rate_kg_s
        ),
        None => println!("discharge rate: the steps end before the steady window"),
    }
    if let Some(p) = r.peak_memory_bytes {
        println!("peak memory {:.1} MB", p as f64 / 1e6);
    }
    let bytes = r.stages_bytes_per_touching_pair.clone().unwrap_or_default();
    let gb_s = r.stages_gb_s.clone().unwrap_or_default();
    for (k, (name, ns)) in r.stages_ns_per_touching_pair.iter().flatten().enumerate() {
        print!("  {name:<18} {ns:8.1} ns per touching pair and step");
        match (bytes.get(k), gb_s.get(k), r.stream_triad_gb_s) {
            (Some((_, b)), Some((_, g)), Some(t)) => println!(
                ", {b:6.0} bytes: {g:5.2} GB/s ({:.0} % of the {t:.2} GB/s triad)",
                100.0 * g / t
            ),
            _ => println!(),
        }
    }
}

/// Per stage: the bytes it must at least move per touching pair and step in `world`, and the
/// bandwidth that achieves in its time (GB/s); then the STREAM triad on `threads` threads.
type StageTraffic = (Vec<(&'static str, f64)>, Vec<(&'static str, f64)>, f64);

/// The stages' memory traffic against the machine's bandwidth (`StageTraffic`).
fn stage_traffic(
    times: &PhaseTimes,
    world: &clumpdem::world::World,
    threads: usize,
) -> StageTraffic {
    let pairs = times.touching as f64 / times.steps.max(1) as f64;
    let bytes = clumpdem::sim::traffic::bytes_per_touching_pair(world, pairs);
    let ns = times.ns_per_touching_pair();
    let per_pair: Vec<(&'static str, f64)> = (ns.iter().zip(bytes))
        .map(|(&(name, _), b)| (name, b))
        .collect();
    let gb_s = (per_pair.iter().zip(&ns))
        .map(|(&(name, b), &(_, t))| (name, if t > 0.0 { b / t } else { 0.0 }))
        .collect();
    let (_, triad) = clumpdem::sim::traffic::stream(threads);
    (per_pair, gb_s, triad)
}

/// Peak resident memory of this process (VmHWM of /proc/self/status), where Linux gives it.
fn peak_memory_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(1024 * kb)
}
