//! A precision seeder for peanuts: a vertical cell wheel under a seed box drops seeds through a
//! tube; the outlet sensor's time stamps times the forward speed give the seed spacing, from
//! which the ISO 7256-1 indices follow. A sweep over wheel speed (ground drive: the forward
//! speed scales with the rpm, the nominal spacing stays 120 mm) shows how the indices change.
//!
//! Run: `cargo run --release --example seeder` (add `-- --quick` for a short smoke run, `--rpm N`
//! for one wheel speed only, `--quiet` to hide the progress bars, which are shown only on a
//! terminal).
//! Writes into `out/seeder/`: `rpm-N/result.json`, VTK frames of the 40 rpm run in
//! `rpm-40/vtk/`, `spacing_histogram.svg`, `indices_vs_rpm.svg`, `sweep.csv` (its wall times in
//! `sweep.timings.csv`); the meshes go to
//! `assets/seeder/` as STL and are loaded from there.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

use clumpdem::experiments::seeder::{
    run_seeder, sweep_config, sweep_values, write_sweep, SeederConfig, SeederResult, SweepRow,
};
use clumpdem::plot::{Chart, Mark, Style};

const SWEEP_RPM: [f64; 3] = [25.0, 40.0, 60.0];
const VTK_RPM: f64 = 40.0;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let sweep: Vec<f64> = match args.iter().position(|a| a == "--rpm") {
        Some(k) => vec![args
            .get(k + 1)
            .and_then(|v| v.parse().ok())
            .filter(|v: &f64| *v > 0.0)
            .ok_or_else(|| anyhow::anyhow!("--rpm: a wheel speed > 0 (rpm)"))?],
        None => SWEEP_RPM.to_vec(),
    };
    let out = PathBuf::from("out/seeder");
    let base = SeederConfig::default();
    let nominal = base.nominal_spacing();
    println!(
        "clumpdem seeder: vertical cell wheel, {} cells, D = {:.0} mm, peanut clump of {} spheres",
        base.wheel.cells,
        1e3 * base.wheel.outer_diameter,
        base.clump_spheres
    );
    println!(
        "ground drive: nominal spacing {:.0} mm; sweep over {:?} rpm",
        1e3 * nominal,
        sweep
    );
    let start = Instant::now();
    let configs: Vec<SeederConfig> = sweep
        .iter()
        .map(|&rpm| {
            // about 60 seeds metered at every speed, after a warm-up of one revolution
            let mut c = sweep_config(&base, rpm, if quick { 8.0 } else { 60.0 });
            c.vtk_interval = if rpm == VTK_RPM { 0.05 } else { 0.0 };
            c
        })
        .collect();
    let quiet = args.iter().any(|a| a == "--quiet");
    let results = run_all(&configs, &out, &bars(&configs, quiet))?;
    let wall = start.elapsed().as_secs_f64();
    print_table(&results);
    println!("sweep wall time {wall:.0} s on 2 threads");
    write_outputs(&results, &out)?;
    Ok(())
}

/// One progress bar per run on stderr (simulated time, seeds at the outlet, ETA), hidden when
/// stderr is not a terminal or with `quiet`.
fn bars(configs: &[SeederConfig], quiet: bool) -> Vec<ProgressBar> {
    if quiet || !std::io::stderr().is_terminal() {
        return configs.iter().map(|_| ProgressBar::hidden()).collect();
    }
    let multi = MultiProgress::with_draw_target(ProgressDrawTarget::stderr());
    let style = ProgressStyle::with_template("{prefix} [{bar:30}] {msg} (ETA {eta})")
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
    configs
        .iter()
        .map(|c| {
            let b = multi.add(ProgressBar::new((1e3 * c.duration) as u64));
            b.set_style(style.clone());
            b.set_prefix(format!("{:>3} rpm", c.rpm));
            b.set_message("waiting");
            b
        })
        .collect()
}

/// Run every config, two at a time (one per core), each showing its progress on its bar.
fn run_all(
    configs: &[SeederConfig],
    out: &Path,
    bars: &[ProgressBar],
) -> anyhow::Result<Vec<SeederResult>> {
    let results = clumpdem::study::schedule::runs_at_a_time(configs.len(), 2, |k| {
        let (c, bar) = (&configs[k], &bars[k]);
        let dir = out.join(format!("rpm-{}", c.rpm));
        let mut show = |t: f64, counted: usize| {
            bar.set_position((1e3 * t) as u64);
            bar.set_message(format!(
                "t = {t:.2} s simulated, {counted} seeds at the outlet"
            ));
        };
        let r = run_seeder(c, &dir.join("meshes"), Some(&dir), &mut show);
        bar.finish_and_clear();
        if let Ok(r) = &r {
            println!(
                "  {:>4} rpm: {} seeds at the outlet, {:.1} s simulated in {:.0} s",
                c.rpm, r.counted, r.sim_time_s, r.wall_time_s
            );
        }
        r
    })?;
    Ok(results.into_iter().collect::<clumpdem::Result<_>>()?)
}

fn print_table(results: &[SeederResult]) {
    println!();
    println!("| rpm | forward speed (km/h) | spacings | quality of feed (%) | multiples (%) | misses (%) | precision (%) | CV singles (%) | mean spacing (mm) | crushed (of created) | wall time (s) |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for r in results {
        let i = &r.indices;
        println!(
            "| {:.0} | {:.2} | {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.0} | {} of {} | {:.0} |",
            r.rpm,
            3.6 * r.forward_speed,
            i.spacings,
            i.quality_of_feed,
            i.multiple,
            i.miss,
            i.precision,
            i.cv_singles,
            1e3 * i.mean_spacing,
            r.crushed.len(),
            r.created,
            r.wall_time_s
        );
    }
    for r in results {
        if r.left_uncounted > 0 {
            println!(
                "warning: {} rpm: {} seeds left the domain without passing the outlet",
                r.rpm, r.left_uncounted
            );
        }
    }
}

/// Histogram bins of spacing / nominal: width 0.1 up to 3, the last bin open.
fn histogram(r: &SeederResult) -> (Vec<String>, Vec<f64>, Vec<String>) {
    let bins = 30;
    let mut counts = vec![0.0; bins];
    for x in &r.spacings {
        let k = ((x / r.nominal_spacing) / 0.1).floor() as usize;
        counts[k.min(bins - 1)] += 1.0;
    }
    let labels = (0..bins)
        .map(|k| {
            if k % 5 == 0 {
                format!("{:.1}", 0.1 * k as f64)
            } else {
                String::new()
            }
        })
        .collect();
    let colors = (0..bins)
        .map(|k| {
            let x = 0.1 * (k as f64 + 0.5);
            let c = if x <= 0.5 {
                2 // multiples: red
            } else if x <= 1.5 {
                0 // singles: blue
            } else {
                1 // misses: orange
            };
            clumpdem::plot::PALETTE[c].to_string()
        })
        .collect();
    (labels, counts, colors)
}

fn write_outputs(results: &[SeederResult], out: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(out)?;
    let main = results
        .iter()
        .find(|r| r.rpm == VTK_RPM)
        .unwrap_or(&results[0]);
    let (categories, values, colors) = histogram(main);
    let chart = Chart::new(640, 400)
        .title(format!(
            "Seed spacing, {:.0} rpm, {:.2} km/h ({} spacings; red multiples, blue singles, orange misses)",
            main.rpm,
            3.6 * main.forward_speed,
            main.spacings.len()
        ))
        .x_label("spacing / nominal spacing (bins of 0.1)")
        .y_label("count")
        .with(Mark::Bars {
            categories,
            values,
            colors,
            value_labels: None,
        });
    chart.save(out.join("spacing_histogram.svg"))?;
    let rpm: Vec<f64> = results.iter().map(|r| r.rpm).collect();
    let series = |f: fn(&SeederResult) -> f64, i: usize, label: &str| {
        Mark::line(
            rpm.iter().zip(results).map(|(&x, r)| (x, f(r))).collect(),
            Style::color(i).label(label),
        )
    };
    Chart::new(640, 400)
        .title("ISO 7256-1 indices against wheel speed (nominal spacing 120 mm)")
        .x_label("wheel speed (rpm)")
        .y_label("%")
        .with(series(|r| r.indices.quality_of_feed, 0, "quality of feed"))
        .with(series(|r| r.indices.multiple, 2, "multiples"))
        .with(series(|r| r.indices.miss, 1, "misses"))
        .with(series(|r| r.indices.precision, 4, "precision"))
        .save(out.join("indices_vs_rpm.svg"))?;
    let rows: Vec<SweepRow> = results
        .iter()
        .map(|r| SweepRow {
            rpm: r.rpm,
            values: sweep_values(r),
            wall_time_s: r.wall_time_s,
        })
        .collect();
    write_sweep(out, &rows)?;
    println!(
        "wrote {0}/spacing_histogram.svg, {0}/indices_vs_rpm.svg, {0}/sweep.csv (wall times in {0}/sweep.timings.csv), {0}/rpm-*/result.json, VTK in {0}/rpm-{1}/vtk/ (meshes: out/seeder/rpm-*/meshes/*.stl)",
        out.display(),
        VTK_RPM
    );
    Ok(())
}
