//! Engine benchmark (figures printed, never asserted): a bed of seeds settled in the 80 mm
//! cylinder, then ms per step with the Verlet list vs rebuilding every step, ns per listed and
//! per touching sphere pair in the contact kernel, 1 vs 2 threads, peak memory; then the
//! machine's memory bandwidth (STREAM-like copy and triad) and the step's stages in ns per
//! touching pair, 1 and 2 threads alternated, each with its estimated memory traffic.
//!
//! `cargo bench --bench engine -- [--seeds 450] [--spheres 20] [--steps 1000] [--config F]
//! [--rounds 5]` (`--config`: a repose TOML for the materials, time step and skin; the seeds
//! and spheres still come from the flags, and sleeping is off).

use std::time::Instant;

use clumpdem::api::Simulation;
use clumpdem::clump::peanut_model;
use clumpdem::experiments::repose::{build_world, ReposeConfig};

#[path = "engine/traffic.rs"]
mod traffic;

fn arg(name: &str, default: usize) -> usize {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|k| args.get(k + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

/// Median ms per step over `blocks` blocks of `steps` steps.
fn ms_per_step(w: &mut Simulation, steps: usize, blocks: usize) -> f64 {
    let mut t = Vec::new();
    for _ in 0..blocks {
        let s = Instant::now();
        for _ in 0..steps {
            w.step().unwrap();
        }
        t.push(s.elapsed().as_secs_f64() * 1e3 / steps as f64);
    }
    median(t)
}

fn peak_rss_mb() -> f64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    s.lines()
        .find(|l| l.starts_with("VmHWM"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse::<f64>().ok())
        .unwrap_or(0.0)
        / 1024.0
}

/// The value of flag `name`, if given.
fn text_arg(name: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    let k = args.iter().position(|a| a == name)?;
    args.get(k + 1).cloned()
}

/// The repose config of `--config` (the defaults without it).
fn config() -> ReposeConfig {
    match text_arg("--config") {
        None => ReposeConfig::default(),
        Some(p) => ReposeConfig::from_toml(&std::fs::read_to_string(&p).expect("--config file"))
            .expect("--config"),
    }
}

fn settled_bed(seeds: usize, spheres: usize) -> Simulation {
    let mut cfg = config();
    cfg.seeds = seeds;
    // every seed awake: the bench times the contacts of a bed at rest, not their skipping
    cfg.contact.sleep = Default::default();
    let clump = peanut_model(spheres).expect("clump");
    let (mut w, st, _, _, _) = build_world(&cfg, &clump).unwrap();
    let f = w.add_factory(st, cfg.factory_config(), 1).unwrap();
    let t0 = Instant::now();
    while !(w.factory_done(f) && w.kinetic_energy() / (w.seed_count() as f64) < 1e-9)
        && w.time() < 2.0
    {
        w.step().unwrap();
    }
    println!(
        "settled {} seeds of {} spheres ({} surface) in {:.2} s simulated, {} steps, {:.1} s wall",
        w.seed_count(),
        clump.spheres.len(),
        clump.surface_spheres().count(),
        w.time(),
        w.steps(),
        t0.elapsed().as_secs_f64()
    );
    w
}

fn main() {
    let (seeds, spheres, steps) = (
        arg("--seeds", 450),
        arg("--spheres", 20),
        arg("--steps", 1000),
    );
    let pool = |n: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let mut w = pool(2).install(|| settled_bed(seeds, spheres));
    let lists = &w.world().contacts;
    let listed = lists.listed_pairs();
    let seed_listed: usize = lists.seed_blocks.iter().map(|b| b.pairs.len()).sum();
    println!(
        "blocks: {} seed-seed ({seed_listed} listed pairs), {} seed-wall ({} listed)",
        lists.seed_blocks.len(),
        lists.wall_blocks.len(),
        listed - seed_listed
    );
    let stats = w.compute_forces().unwrap();
    let active = stats.contacts + stats.wall_contacts;
    let kernel = |w: &mut Simulation, n: usize| {
        let s = Instant::now();
        for _ in 0..n {
            w.compute_forces().unwrap();
        }
        s.elapsed().as_secs_f64() / n as f64
    };
    for threads in [1, 2] {
        pool(threads).install(|| {
            let r0 = w.world().contacts.rebuilds;
            let ms = ms_per_step(&mut w, steps / 5, 5);
            let rebuilds = w.world().contacts.rebuilds - r0;
            let per_kernel = median((0..5).map(|_| kernel(&mut w, 200)).collect());
            w.set_rebuild_every_step(true);
            let ms_rebuild = ms_per_step(&mut w, 20, 5);
            w.set_rebuild_every_step(false);
            println!(
                "threads {threads}: {ms:.3} ms/step (Verlet list; {} partial rebuilds in {} steps) | rebuild every step {ms_rebuild:.3} ms/step, ratio {:.1}x",
                rebuilds,
                steps,
                ms_rebuild / ms
            );
            println!(
                "           contact kernel {:.3} ms: {:.1} ns per listed pair ({listed}), {:.1} ns per touching pair ({active})",
                per_kernel * 1e3,
                per_kernel * 1e9 / listed as f64,
                per_kernel * 1e9 / active.max(1) as f64
            );
        });
    }
    println!("peak memory {:.0} MB", peak_rss_mb());
    traffic::report(&mut w, steps, arg("--rounds", 5));
}
