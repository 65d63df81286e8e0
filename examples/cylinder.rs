//! The verification case on this engine: the paper's hollow-cylinder angle-of-repose test (450
//! seeds, cylinder 80 x 150 mm) with this engine's calibrated peanut parameter set
//! (`assets/presets/peanut368_calibrated.toml`, from `clumpdem calibrate`, see
//! docs/calibration.md) on the shipped 368-sphere peanut model. Prints the angle next to the
//! physical 24.57 deg and EDEM's 25.18 deg, and writes VTK frames, the CSV time series and the
//! picture.
//!
//! Run: `cargo run --release --example cylinder` (optional: a TOML config path as argument,
//! e.g. `assets/presets/peanut_verification.toml` for the paper's own optimum on 1176 spheres).

use std::path::PathBuf;

use clumpdem::experiments::repose::{load_clump, run_repose, Phase, ReposeConfig};
use indicatif::{ProgressBar, ProgressStyle};

const PHYSICAL_DEG: f64 = 24.57;
const EDEM_DEG: f64 = 25.18;

fn main() -> anyhow::Result<()> {
    clumpdem::sim::run_parallel_loops_here();
    let cfg = match std::env::args().nth(1) {
        Some(p) => ReposeConfig::from_toml(&clumpdem::config::read_text(
            "repose config",
            std::path::Path::new(&p),
        )?)?,
        None => {
            ReposeConfig::from_toml(include_str!("../assets/presets/peanut368_calibrated.toml"))?
        }
    };
    let out = PathBuf::from("out/cylinder");
    println!(
        "clumpdem: hollow-cylinder angle of repose, {} seeds, clump {:?}",
        cfg.seeds, cfg.clump
    );
    println!("output folder: {}", out.display());
    let clump = load_clump(&cfg)?;
    let bar = ProgressBar::new(1000);
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] [{bar:40}] {msg} (ETA {eta})")?
            .progress_chars("=> "),
    );
    let (r, _) = run_repose(&cfg, &clump, Some(&out), &mut |p| {
        let phase = match p.phase {
            Phase::Fill => "filling",
            Phase::Lift => "lifting",
            Phase::Settle => "settling",
        };
        bar.set_position((1000.0 * p.time / p.end_at_most).min(999.0) as u64);
        bar.set_message(format!("{phase} t = {:.2} s, {} seeds", p.time, p.seeds));
    })?;
    bar.finish_and_clear();
    let err = |x: f64| 100.0 * (r.angle_deg - x) / x;
    println!(
        "angle of repose (silhouettes, {} views): {:.2} +- {:.2} deg",
        r.angles_by_view.len(),
        r.angle_deg,
        r.angle_sd_deg
    );
    println!(
        "  vs physical {PHYSICAL_DEG} deg: {:+.2} %",
        err(PHYSICAL_DEG)
    );
    println!(
        "  vs EDEM verification {EDEM_DEG} deg: {:+.2} %",
        err(EDEM_DEG)
    );
    println!(
        "3D-surface cross-check: {:.2} deg; pile height {:.1} mm, base radius {:.1} mm",
        r.surface_angle_deg,
        1e3 * r.pile_height_m,
        1e3 * r.pile_base_radius_m
    );
    println!(
        "seeds {} (lost {}), {} steps of {:.3e} s, {:.2} s simulated, settled: {}",
        r.seeds, r.seeds_lost, r.steps, r.time_step_s, r.sim_time_s, r.settled
    );
    println!("wall time {:.1} s", r.wall_time_s);
    println!(
        "wrote {}/vtk/, {}/series.csv, {}/pile.png, {}/result.json",
        out.display(),
        out.display(),
        out.display(),
        out.display()
    );
    Ok(())
}
