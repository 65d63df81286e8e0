//! The paper's sphere-count study (Table 9): the repose test at several clump resolutions with
//! the calibrated parameters, timed, as a resumable campaign.

use std::path::Path;

use crate::error::{Error, Result};
use crate::experiments::repose::{load_clump, run_repose, ClumpSource, ReposeConfig};
use crate::plot::{Chart, Mark, Style};
use crate::study::campaign::{run_campaign, CampaignConfig, Point, Record};

/// The physical angle of repose (deg), Table 1 / text.
pub const PHYSICAL_ANGLE_DEG: f64 = 24.57;

/// Table 9 of the paper: (spheres, EDEM minutes, angle deg).
pub const PAPER_TABLE9: [(usize, f64, f64); 5] = [
    (368, 30.0, 27.08),
    (607, 50.0, 26.15),
    (1176, 80.0, 25.43),
    (2823, 260.0, 25.11),
    (9772, 530.0, 24.87),
];

/// One row of the study.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SphereStudyRow {
    /// Spheres per seed.
    pub spheres: usize,
    /// Mean angle of repose over replicates (deg).
    pub angle_deg: f64,
    /// Standard deviation over replicates (deg).
    pub angle_sd_deg: f64,
    /// Replicates.
    pub replicates: usize,
    /// Relative error vs the physical 24.57 deg (%).
    pub relative_error_pct: f64,
    /// Mean wall time of one run (s), from the runs' timings: in `sphere_study.md`, not in the
    /// data file `sphere_study.csv`.
    #[serde(skip)]
    pub wall_time_s: f64,
    /// Mean steps of one run.
    pub steps: f64,
    /// Time step (s).
    pub time_step_s: f64,
    /// The paper's EDEM angle at this count, if it has one (deg).
    pub paper_angle_deg: Option<f64>,
    /// The paper's EDEM run time at this count (min).
    pub paper_minutes: Option<f64>,
}

/// The responses of a run, in the campaign CSV's order (its wall time is in the timings
/// sidecar `runs.timings.csv`).
pub const RESPONSES: [&str; 3] = ["angle_deg", "steps", "time_step_s"];

/// The design points: one per count, run ids from 0.
pub fn points(counts: &[usize]) -> Vec<Point> {
    counts
        .iter()
        .enumerate()
        .map(|(k, &n)| Point::new(k as u32, vec![("spheres".into(), n as f64)]))
        .collect()
}

/// The campaign settings of the study (the config's seed is the campaign seed).
pub fn campaign_config(cfg: &ReposeConfig, replicates: u32, threads: usize) -> CampaignConfig {
    CampaignConfig {
        replicates,
        seed: cfg.seed,
        threads,
        responses: RESPONSES.iter().map(|s| s.to_string()).collect(),
        ..CampaignConfig::default()
    }
}

/// The complete config of the run of point `p` with `seed`: the peanut (or the chain, when the
/// config's clump is a chain) with the point's spheres.
pub fn run_config(cfg: &ReposeConfig, p: &Point, seed: u64) -> ReposeConfig {
    let mut c = cfg.clone();
    let spheres = p.get("spheres").unwrap_or(0.0) as usize;
    c.clump = match cfg.clump {
        ClumpSource::Chain { .. } => ClumpSource::Chain { spheres },
        _ => ClumpSource::Peanut { spheres },
    };
    c.seed = seed;
    c
}

/// Run the study into `out_dir` (campaign CSV `runs.csv` with its wall times in
/// `runs.timings.csv`, resumable, shared by processes started on the same folder;
/// `sphere_study.csv`, `sphere_study.md` with the mean wall time per run, `sphere_study.svg`).
/// The counts are spheres per seed of the peanut model, or of the coarse chain when the
/// config's clump is a chain (`[clump] kind = "chain"`: a cheap study).
pub fn sphere_study(
    cfg: &ReposeConfig,
    counts: &[usize],
    replicates: u32,
    threads: usize,
    out_dir: &Path,
) -> Result<Vec<SphereStudyRow>> {
    std::fs::create_dir_all(out_dir).map_err(|e| Error::io(out_dir, e))?;
    let cc = campaign_config(cfg, replicates, threads);
    let outcome = run_campaign(
        &points(counts),
        &cc,
        &out_dir.join("runs.csv"),
        |p, _rep, seed| {
            let c = run_config(cfg, p, seed);
            let clump = load_clump(&c)?;
            let (r, _) = run_repose(&c, &clump, None, &mut |_| {})?;
            crate::study::plan::repose_responses(&r, &RESPONSES)
        },
    )?;
    summarise(counts, &outcome.records, out_dir)
}

/// The study's rows from its finished runs, written to `out_dir` (`sphere_study.csv`, `.md`,
/// `.svg`).
pub fn summarise(
    counts: &[usize],
    records: &[Record],
    out_dir: &Path,
) -> Result<Vec<SphereStudyRow>> {
    let rows: Vec<SphereStudyRow> = counts
        .iter()
        .enumerate()
        .map(|(k, &n)| {
            let recs: Vec<&Record> = records.iter().filter(|r| r.run == k as u32).collect();
            let col = |j: usize| recs.iter().map(|r| r.responses[j]).collect::<Vec<f64>>();
            let walls: Vec<f64> = recs.iter().map(|r| r.wall_time_s).collect();
            let (angle, sd) = crate::measure::fit::mean_sd(&col(0));
            let mean = |j: usize| crate::measure::fit::mean_sd(&col(j)).0;
            let paper = PAPER_TABLE9.iter().find(|t| t.0 == n);
            SphereStudyRow {
                spheres: n,
                angle_deg: angle,
                angle_sd_deg: sd,
                replicates: recs.len(),
                relative_error_pct: 100.0 * (angle - PHYSICAL_ANGLE_DEG).abs() / PHYSICAL_ANGLE_DEG,
                wall_time_s: crate::measure::fit::mean_sd(&walls).0,
                steps: mean(1),
                time_step_s: mean(2),
                paper_angle_deg: paper.map(|t| t.2),
                paper_minutes: paper.map(|t| t.1),
            }
        })
        .collect();
    write_outputs(&rows, out_dir)?;
    Ok(rows)
}

/// Write the summary CSV, the Markdown table next to the paper's, and the plot (each file
/// whole: two processes that shared the campaign both write them).
fn write_outputs(rows: &[SphereStudyRow], dir: &Path) -> Result<()> {
    let mut w = csv::Writer::from_writer(vec![]);
    for r in rows {
        w.serialize(r).map_err(|e| Error::invalid(e.to_string()))?;
    }
    let table = w.into_inner().map_err(|e| Error::invalid(e.to_string()))?;
    crate::output::write_atomic(&dir.join("sphere_study.csv"), &table)?;
    let opt = |x: Option<f64>, d: usize| x.map_or("-".to_string(), |v| format!("{v:.d$}"));
    let mut md = String::from("| spheres | angle (deg) | sd | reps | error vs 24.57 (%) | wall time per run (s) | steps | time step (s) | EDEM angle (deg) | EDEM time (min) |\n|---|---|---|---|---|---|---|---|---|---|\n");
    for r in rows {
        md += &format!(
            "| {} | {:.2} | {:.2} | {} | {:.2} | {:.0} | {:.0} | {:.2e} | {} | {} |\n",
            r.spheres,
            r.angle_deg,
            r.angle_sd_deg,
            r.replicates,
            r.relative_error_pct,
            r.wall_time_s,
            r.steps,
            r.time_step_s,
            opt(r.paper_angle_deg, 2),
            opt(r.paper_minutes, 0)
        );
    }
    crate::output::write_atomic(&dir.join("sphere_study.md"), md.as_bytes())?;
    let ours: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| ((r.spheres as f64).log10(), r.angle_deg))
        .collect();
    let paper: Vec<(f64, f64)> = PAPER_TABLE9
        .iter()
        .map(|t| ((t.0 as f64).log10(), t.2))
        .collect();
    let chart = Chart::new(640, 420)
        .title("Angle of repose vs spheres per seed")
        .x_label("log10(spheres per seed)")
        .y_label("angle of repose (deg)")
        .with(Mark::line(ours.clone(), Style::color(0).label("clumpdem")))
        .with(Mark::scatter(ours, Style::color(0)))
        .with(Mark::line(
            paper,
            Style::color(1).dashed().label("EDEM (paper Table 9)"),
        ))
        .with(Mark::line(
            vec![(2.5, PHYSICAL_ANGLE_DEG), (4.0, PHYSICAL_ANGLE_DEG)],
            Style::color(2).label("physical 24.57"),
        ));
    crate::output::write_atomic(&dir.join("sphere_study.svg"), chart.to_svg().as_bytes())
}
