//! `clumpdem campaign`: a calibration, a sphere-count study, a diagnosis or a seeder sweep as a
//! plan plus results, run one run per process (a Slurm job array, GNU parallel, `xargs -P`,
//! shells over ssh) and merged into the files the local command writes: the data files byte for
//! byte (their wall times in timings files beside them).
//!
//! `plan` writes the runs of a campaign (of a calibration or a diagnosis: its first stage) into
//! `<out>/campaign/`; `run-one` makes one; `status` counts them; `list` prints a `run-one`
//! command per run left; `merge` writes the local command's CSVs and report; `next` plans the
//! next stage of a calibration or a diagnosis from the merged results; `slurm` writes (and
//! submits) a job array and a dependent job that merges and submits the next stage.

use super::{calibrate, diagnose, outln, sphere_study, ConfigArgs};
use anyhow::{bail, Context, Result};
use clap::Parser;
use clumpdem::experiments::seeder::{self, SeederConfig, SweepRow, SWEEP_COLUMNS};
use clumpdem::study::campaign::{run_seed, Record};
use clumpdem::study::campaign::{Point, Response};
use clumpdem::study::chain::{self, PendingRun, Stage, Tally};
use clumpdem::study::closed_loop::staged::{self, PlannedSimulation, Replay};
use clumpdem::study::closed_loop::{cache::fnv1a, MeasuredData, Simulator};
use clumpdem::study::plan::{self, NewRun, PlannedRun, RunOutcome, RunState, Task};
use clumpdem::study::sphere_study as study;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The subcommands of `clumpdem campaign`.
#[derive(clap::Subcommand)]
pub enum Command {
    /// Plan a campaign into the command's --out folder (its first stage, for a calibration or a
    /// diagnosis): `clumpdem campaign plan calibrate --quick --out DIR`.
    Plan {
        /// The campaign: the command and its arguments, as for a local run.
        #[command(subcommand)]
        kind: Kind,
    },
    /// Make run INDEX of the campaign in DIR and write its result (nothing when it is done or
    /// running elsewhere).
    RunOne {
        /// Campaign output folder.
        dir: PathBuf,
        /// Run index (as `status` and `list` show it; a job array's task id).
        index: usize,
    },
    /// Count the runs done, running, failed and missing, per stage; list the failed.
    Status {
        /// Campaign output folder.
        dir: PathBuf,
    },
    /// Print one `run-one` command per run left (for `parallel` or `xargs -P`).
    List {
        /// Campaign output folder.
        dir: PathBuf,
        /// The clumpdem binary the commands call (default: this one).
        #[arg(long, value_name = "PATH")]
        bin: Option<PathBuf>,
    },
    /// Write the local command's CSVs and, once every run is finished, its report.
    Merge {
        /// Campaign output folder.
        dir: PathBuf,
    },
    /// Merge, then plan the next stage of a calibration or a diagnosis from the merged results.
    Next {
        /// Campaign output folder.
        dir: PathBuf,
    },
    /// Write an sbatch script for a job array of the runs left (one run per task) and, with
    /// --submit, submit it and a dependent job that merges and submits the next stage.
    Slurm(SlurmArgs),
}

/// The campaigns `plan` knows.
#[derive(clap::Subcommand)]
pub enum Kind {
    /// The calibration chain (`clumpdem calibrate`'s arguments).
    Calibrate(calibrate::Args),
    /// The sphere-count study (`clumpdem sphere-study`'s arguments).
    SphereStudy(sphere_study::Args),
    /// A diagnosis (`clumpdem diagnose`'s arguments): its simulations, stage by stage.
    Diagnose(diagnose::Args),
    /// The seeder sweep over wheel speed: one run per speed, merged into `sweep.csv`.
    Seeder(SeederArgs),
}

/// Arguments of `clumpdem campaign plan seeder`.
#[derive(clap::Args)]
pub struct SeederArgs {
    /// The seeder config (`clumpdem config seeder` prints the defaults); no VTK frames.
    #[command(flatten)]
    cfg: ConfigArgs,
    /// Wheel speeds of the sweep, rpm, comma separated (each a run; ground drive: the forward
    /// speed keeps the nominal spacing).
    #[arg(long, value_name = "RPM,RPM,...", value_delimiter = ',', default_value = "25,40,60",
        value_parser = positive_rpm)]
    rpm: Vec<f64>,
    /// Seeds metered per speed after the warm-up of one revolution.
    #[arg(long, value_name = "N", default_value_t = 60, allow_negative_numbers = true,
        value_parser = super::at_least::<u32>(1))]
    seeds: u32,
    /// Output folder: `sweep.csv`, `sweep.timings.csv`, `rpm-<speed>/` per run.
    #[arg(long, value_name = "DIR", default_value = "out/seeder-sweep")]
    out: PathBuf,
}

/// A wheel speed flag: a number in (0, 1000] rpm.
fn positive_rpm(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v > 0.0 && v <= 1000.0 => Ok(v),
        _ => Err("wheel speed (rpm): allowed (0, 1000]".into()),
    }
}

/// Parses a campaign's stored arguments.
#[derive(Parser)]
#[command(name = "clumpdem campaign plan")]
struct Stored {
    #[command(subcommand)]
    kind: Kind,
}

/// Arguments of `clumpdem campaign slurm`.
#[derive(clap::Args, Clone)]
pub struct SlurmArgs {
    /// Campaign output folder.
    dir: PathBuf,
    /// Slurm partition (default: the cluster's).
    #[arg(long)]
    partition: Option<String>,
    /// Time limit of one run (Slurm format, e.g. 02:00:00; default: the partition's).
    #[arg(long)]
    time: Option<String>,
    /// CPUs of one task (RAYON_NUM_THREADS of the run).
    #[arg(long, default_value_t = 2, allow_negative_numbers = true,
        value_parser = super::at_least::<u32>(1))]
    cpus_per_task: u32,
    /// Tasks of the array running at once (`--array=...%N`; default: no limit).
    #[arg(long, allow_negative_numbers = true, value_parser = super::at_least::<u32>(1))]
    max_parallel: Option<u32>,
    /// Submit the array and the dependent merge / next-stage job with sbatch.
    #[arg(long)]
    submit: bool,
    /// Only runs from this index on (the dependent job submits the stage it planned; runs of
    /// earlier arrays that failed or were killed are submitted again by the user's command).
    #[arg(long, value_name = "INDEX")]
    from_index: Option<usize>,
    /// The clumpdem binary the jobs call (default: this one).
    #[arg(long, value_name = "PATH")]
    bin: Option<PathBuf>,
}

/// What is planned in `<dir>/campaign/plan.toml`: the command and its arguments.
#[derive(serde::Serialize, serde::Deserialize, PartialEq, Debug)]
struct PlanFile {
    /// Arguments after `campaign plan`, paths made absolute.
    args: Vec<String>,
}

/// Run `clumpdem campaign`.
pub fn run(c: Command) -> Result<()> {
    match c {
        Command::Plan { kind } => plan_cmd(kind),
        Command::RunOne { dir, index } => run_one(&dir, index),
        Command::Status { dir } => status(&dir),
        Command::List { dir, bin } => list(&dir, bin),
        Command::Merge { dir } => advance(&dir, false).map(|_| ()),
        Command::Next { dir } => advance(&dir, true).map(|_| ()),
        Command::Slurm(a) => slurm(&a),
    }
}

/// The `--out` folder of a campaign.
fn out_of(kind: &Kind) -> &Path {
    match kind {
        Kind::Calibrate(a) => &a.out,
        Kind::SphereStudy(a) => &a.out,
        Kind::Diagnose(a) => &a.out,
        Kind::Seeder(a) => &a.out,
    }
}

/// The flags whose value is a path.
macro_rules! PATH_FLAGS {
    () => {
        "--out" | "--config" | "--levels" | "--measured"
    };
}

/// The arguments after `campaign plan` on this command line, with the values of path flags
/// (`--out`, `--config`, `--levels`, `--measured`) made absolute, so the plan runs from any
/// folder.
fn stored_args() -> Result<Vec<String>> {
    let argv: Vec<String> = std::env::args().collect();
    let at = argv
        .iter()
        .position(|a| a == "plan")
        .context("campaign plan: no `plan` on the command line")?;
    let mut out = vec![];
    let mut path_next = false;
    for a in &argv[at + 1..] {
        let abs = |p: &str| -> Result<String> {
            Ok(std::path::absolute(p)
                .with_context(|| format!("path {p}"))?
                .display()
                .to_string())
        };
        if path_next {
            out.push(abs(a)?);
            path_next = false;
            continue;
        }
        match a.split_once('=') {
            Some((f @ PATH_FLAGS!(), v)) => out.push(format!("{f}={}", abs(v)?)),
            _ => {
                path_next = matches!(a.as_str(), PATH_FLAGS!());
                out.push(a.clone());
            }
        }
    }
    Ok(out)
}

/// The plan file of a campaign folder.
fn plan_path(dir: &Path) -> PathBuf {
    plan::campaign_dir(dir).join("plan.toml")
}

/// The campaign planned in `dir`, its output folder set to `dir`.
fn load(dir: &Path) -> Result<Kind> {
    let path = plan_path(dir);
    let text = clumpdem::config::read_text("campaign plan", &path)?;
    let p: PlanFile = toml::from_str(&text).with_context(|| format!("{}", path.display()))?;
    let mut s = Stored::try_parse_from(std::iter::once("plan".to_string()).chain(p.args))
        .with_context(|| format!("{}: the stored arguments", path.display()))?;
    let out = dir.to_path_buf();
    match &mut s.kind {
        Kind::Calibrate(a) => a.out = out,
        Kind::SphereStudy(a) => a.out = out,
        Kind::Diagnose(a) => a.out = out,
        Kind::Seeder(a) => a.out = out,
    }
    Ok(s.kind)
}

/// `campaign plan`: store the arguments, then plan the first runs.
fn plan_cmd(kind: Kind) -> Result<()> {
    let dir = out_of(&kind).to_path_buf();
    let args = PlanFile {
        args: stored_args()?,
    };
    if args.args.iter().any(|a| a == "--print-config") {
        bail!("campaign plan: --print-config only prints; run `clumpdem calibrate --print-config` (or sphere-study, diagnose; `clumpdem config seeder`) instead");
    }
    let path = plan_path(&dir);
    match std::fs::read_to_string(&path) {
        Ok(t) => {
            let old: PlanFile =
                toml::from_str(&t).with_context(|| format!("{}", path.display()))?;
            if old != args {
                bail!(
                    "{}: this folder holds a campaign planned with other arguments ({}); plan \
                     into a new --out folder",
                    path.display(),
                    old.args.join(" ")
                );
            }
        }
        Err(_) => {
            std::fs::create_dir_all(plan::campaign_dir(&dir))
                .with_context(|| format!("create {}", dir.display()))?;
            clumpdem::output::write_atomic(&path, toml::to_string(&args)?.as_bytes())?;
        }
    }
    advance(&dir, true).map(|_| ())
}

/// The state of a campaign after a merge: complete, or the runs the next stage needs.
enum Advance {
    /// Every run is finished; the local command's outputs are written.
    Complete,
    /// These runs are needed next (planned when asked to).
    Pending(Vec<NewRun>),
}

/// Merge the finished runs into the local command's files; with `plan_next`, plan the runs
/// needed next. Prints what it did.
fn advance(dir: &Path, plan_next: bool) -> Result<Advance> {
    let state = match load(dir)? {
        Kind::Calibrate(a) => advance_calibration(dir, &a)?,
        Kind::SphereStudy(a) => advance_sphere_study(dir, &a)?,
        Kind::Diagnose(a) => advance_diagnosis(dir, &a)?,
        Kind::Seeder(a) => advance_seeder(dir, &a)?,
    };
    let Advance::Pending(new) = &state else {
        return Ok(state);
    };
    let stage = new.first().map_or("", |r| r.stage.as_str());
    if !plan_next {
        outln!(
            "merged; not finished: {} runs of stage {stage} are to be run (clumpdem campaign \
             next {} plans them)",
            new.len(),
            dir.display()
        );
        return Ok(state);
    }
    let indices = plan::add_runs(dir, new)?;
    let left = plan::to_run(dir)?.len();
    outln!(
        "planned stage {stage}: runs {}; {} runs of the campaign left to run",
        plan::index_ranges(&indices),
        left
    );
    Ok(state)
}

/// The runs a calibration chain asks for next, as planned runs.
fn pending_runs(s: &calibrate::Setup, demo: bool, pending: Vec<PendingRun>) -> Result<Vec<NewRun>> {
    pending
        .into_iter()
        .map(|p| {
            let config = s.run_config(demo, p.stage, &p.point, p.seed)?;
            let responses = s.campaign.responses.clone();
            Ok(NewRun::repose(
                p.stage.name(),
                p.point,
                p.replicate,
                p.seed,
                responses,
                config,
            ))
        })
        .collect()
}

/// Merge a calibration's stage files and replay the chain on them: the report when it is
/// finished, else the runs it waits for.
fn advance_calibration(dir: &Path, a: &calibrate::Args) -> Result<Advance> {
    let s = calibrate::setup(a)?.context("campaign: --print-config in a planned calibration")?;
    let runs = plan::read_runs(dir)?;
    for stage in Stage::all() {
        plan::merge_stage(dir, &runs, stage.name(), &chain::stage_csv(dir, stage))?;
    }
    let tally = Mutex::new(Tally::default());
    let pending = Mutex::new(vec![]);
    let cc = s.campaign.clone();
    let result = chain::calibrate(
        &s.chain,
        chain::replay_evaluator(dir, &cc, &tally, &pending),
    );
    let pending = pending.into_inner().unwrap_or_else(|e| e.into_inner());
    match result {
        Ok(r) => {
            let tally = tally.into_inner().unwrap_or_else(|e| e.into_inner());
            calibrate::finish(a, &s, &r, tally)?;
            Ok(Advance::Complete)
        }
        Err(e) if !pending.is_empty() && e.to_string().contains(chain::PENDING) => {
            Ok(Advance::Pending(pending_runs(&s, a.demo, pending)?))
        }
        Err(e) => Err(e.into()),
    }
}

/// Merge a sphere-count study's runs into `runs.csv`: its table when every run is finished,
/// else the runs left.
fn advance_sphere_study(dir: &Path, a: &sphere_study::Args) -> Result<Advance> {
    let cfg = sphere_study::config(a)?.context("campaign: --print-config in a planned study")?;
    let (counts, replicates, threads) = sphere_study::design(a);
    let cc = study::campaign_config(&cfg, replicates, threads);
    let all: Vec<NewRun> = study::points(counts)
        .into_iter()
        .flat_map(|p| (0..replicates).map(move |k| (p.clone(), k)))
        .map(|(p, k)| {
            let seed = run_seed(cc.seed, p.run, k);
            let config = Some(study::run_config(&cfg, &p, seed));
            NewRun::repose("sphere_study", p, k, seed, cc.responses.clone(), config)
        })
        .collect();
    let runs = plan::read_runs(dir)?;
    plan::merge_stage(dir, &runs, "sphere_study", &dir.join("runs.csv"))?;
    let records: Vec<Record> = plan::stage_records(dir, &runs, "sphere_study")?;
    let done: Vec<(u32, u32)> = records.iter().map(|r| (r.run, r.replicate)).collect();
    let left: Vec<NewRun> = all
        .into_iter()
        .filter(|n| !done.contains(&(n.point.run, n.replicate)))
        .collect();
    if !left.is_empty() {
        return Ok(Advance::Pending(left));
    }
    let rows = study::summarise(counts, &records, dir)?;
    sphere_study::print_table(dir, rows.len())?;
    Ok(Advance::Complete)
}

/// The stage of a diagnosis's first simulations.
const DIAGNOSE_FIRST: &str = "diagnose";

/// A diagnosis's simulation as a planned run of `stage`: run id `k`, its result the
/// simulator's disk-cache entry (relative to `dir`).
fn lab_run(
    sim: &Simulator,
    dir: &Path,
    stage: &str,
    k: usize,
    s: PlannedSimulation,
) -> Result<NewRun> {
    let file = sim
        .cache_file(&s.model, &s.run)
        .context("campaign: a diagnosis without a disk cache")?;
    let rel = file
        .strip_prefix(dir)
        .unwrap_or(&file)
        .display()
        .to_string();
    Ok(NewRun {
        stage: stage.into(),
        point: Point::new(k as u32, vec![]),
        replicate: 0,
        seed: 0,
        responses: vec![],
        config: None,
        task: Some(Task::Lab(s)),
        result_file: Some(rel),
    })
}

/// Whether a diagnosis's planned simulation is in its disk cache.
fn lab_done(dir: &Path, r: &NewRun) -> bool {
    r.result_file.as_ref().is_some_and(|f| dir.join(f).exists())
}

/// Replay a diagnosis on its cached simulations: its report when every simulation it asks for
/// is finished; else the first stage's simulations left, or the next request's.
fn advance_diagnosis(dir: &Path, a: &diagnose::Args) -> Result<Advance> {
    let cfg = diagnose::config(a)?.context("campaign: --print-config in a planned diagnosis")?;
    let data = MeasuredData::read(&a.measured)?;
    let sim = diagnose::simulator(&cfg, dir)?;
    let first = staged::first_simulations(&cfg, &data)?;
    let mut left = vec![];
    for (k, s) in first.into_iter().enumerate() {
        let r = lab_run(&sim, dir, DIAGNOSE_FIRST, k, s)?;
        if !lab_done(dir, &r) {
            left.push(r);
        }
    }
    if !left.is_empty() {
        return Ok(Advance::Pending(left));
    }
    match staged::next_simulations(&cfg, diagnose::simulator(&cfg, dir)?, &data)? {
        Replay::Finished(d) => {
            diagnose::report(a, &d, &data)?;
            Ok(Advance::Complete)
        }
        Replay::Pending(batch) => {
            // named by its simulations: the same request is the same stage in every replay
            let stage = format!("diagnose-{:016x}", fnv1a(&serde_json::to_string(&batch)?));
            let mut runs = vec![];
            for (k, s) in batch.into_iter().enumerate() {
                let r = lab_run(&sim, dir, &stage, k, s)?;
                if !lab_done(dir, &r) {
                    runs.push(r);
                }
            }
            Ok(Advance::Pending(runs))
        }
    }
}

/// Make a diagnosis's planned simulation into its disk cache (the diagnosis's lab).
fn run_lab(kind: &Kind, s: &PlannedSimulation) -> clumpdem::Result<Response> {
    let Kind::Diagnose(a) = kind else {
        return Err(clumpdem::Error::invalid(
            "campaign: a lab simulation planned in a campaign that is not a diagnosis",
        ));
    };
    let cfg = diagnose::config(a)
        .and_then(|c| c.context("--print-config"))
        .map_err(|e| clumpdem::Error::invalid(format!("{e:#}")))?;
    let sim = diagnose::simulator(&cfg, &a.out)
        .map_err(|e| clumpdem::Error::invalid(format!("{e:#}")))?;
    sim.simulate_one(&s.model, &s.run)?;
    Ok(Response::new())
}

/// The stage of a seeder sweep.
const SEEDER_STAGE: &str = "seeder";

/// The folder of a seeder run: `rpm-<speed>`.
fn rpm_dir(dir: &Path, rpm: f64) -> PathBuf {
    dir.join(format!("rpm-{rpm}"))
}

/// Make a seeder run: its meshes, `result.json` and side view in `rpm-<speed>/`; the sweep
/// table's values as responses.
fn run_seeder(dir: &Path, c: &SeederConfig) -> clumpdem::Result<Response> {
    let d = rpm_dir(dir, c.rpm);
    let r = seeder::run_seeder(c, &d.join("meshes"), Some(&d), &mut |_, _| {})?;
    Ok(SWEEP_COLUMNS
        .iter()
        .map(|n| n.to_string())
        .zip(seeder::sweep_values(&r))
        .collect())
}

/// Merge a seeder sweep into `sweep.csv` (the speeds in the order given) once every speed is
/// finished; else the runs left.
fn advance_seeder(dir: &Path, a: &SeederArgs) -> Result<Advance> {
    let base = a.cfg.resolve(&SeederConfig::default(), |c| {
        c.vtk_interval = 0.0;
        Ok(())
    })?;
    if a.cfg.print(&base)? {
        bail!("campaign: --print-config in a planned seeder sweep");
    }
    let runs = plan::read_runs(dir)?;
    // the finished runs, their responses checked against the plan
    let records = plan::stage_records(dir, &runs, SEEDER_STAGE)?;
    let mut rows = vec![];
    let mut left = vec![];
    for (k, &rpm) in a.rpm.iter().enumerate() {
        match records.iter().find(|r| r.run == k as u32) {
            Some(r) => rows.push(SweepRow {
                rpm,
                values: r.responses.clone(),
                wall_time_s: r.wall_time_s,
            }),
            None => {
                let cfg = seeder::sweep_config(&base, rpm, f64::from(a.seeds));
                let point = Point::new(k as u32, vec![("rpm".into(), rpm)]);
                let names = SWEEP_COLUMNS.iter().map(|s| s.to_string()).collect();
                left.push(NewRun {
                    task: Some(Task::Seeder(Box::new(cfg.clone()))),
                    ..NewRun::repose(SEEDER_STAGE, point, 0, cfg.seed, names, None)
                })
            }
        }
    }
    if !left.is_empty() {
        return Ok(Advance::Pending(left));
    }
    seeder::write_sweep(dir, &rows)?;
    outln!("wrote {} speeds to {}/sweep.csv", rows.len(), dir.display());
    Ok(Advance::Complete)
}

/// `campaign run-one`.
fn run_one(dir: &Path, index: usize) -> Result<()> {
    let kind = load(dir)?;
    let out = plan::run_one(dir, index, |r: &PlannedRun| match (&r.task, &r.config) {
        (Some(Task::Lab(s)), _) => run_lab(&kind, s),
        (Some(Task::Seeder(c)), _) => run_seeder(dir, c),
        (None, Some(cfg)) => plan::run_planned_repose(r, cfg),
        (None, None) => Ok(calibrate::demo_responses(&r.point(), r.seed)),
    })?;
    match out {
        RunOutcome::Ran(res) => {
            outln!("run {index} ({}): done in {:.2} s", res.id, res.wall_time_s)
        }
        RunOutcome::AlreadyDone => outln!("run {index}: already done"),
        RunOutcome::RunningElsewhere => outln!("run {index}: running in another process"),
    }
    Ok(())
}

/// `campaign status`: one line per stage, then the totals and the failed runs.
fn status(dir: &Path) -> Result<()> {
    load(dir)?;
    let runs = plan::read_runs(dir)?;
    let mut stages: Vec<String> = vec![];
    let mut counts: Vec<[usize; 4]> = vec![];
    let mut failed = vec![];
    for r in &runs {
        let i = match stages.iter().position(|s| *s == r.stage) {
            Some(i) => i,
            None => {
                stages.push(r.stage.clone());
                counts.push([0; 4]);
                stages.len() - 1
            }
        };
        let k = match plan::run_state(dir, r)? {
            RunState::Done => 0,
            RunState::Running => 1,
            RunState::Failed(m) => {
                failed.push(format!("run {} ({}): {m}", r.index, r.id));
                2
            }
            RunState::Missing => 3,
        };
        counts[i][k] += 1;
    }
    let line = |c: &[usize; 4]| {
        format!(
            "done {}, running {}, failed {}, missing {}",
            c[0], c[1], c[2], c[3]
        )
    };
    let mut total = [0; 4];
    for (s, c) in stages.iter().zip(&counts) {
        outln!("{s}: {}", line(c));
        (0..4).for_each(|k| total[k] += c[k]);
    }
    outln!("total: {}", line(&total));
    for f in failed {
        outln!("failed: {f}");
    }
    Ok(())
}

/// A word for a POSIX shell: as is when safe, else in single quotes.
fn shell_word(s: &str) -> String {
    let safe = |c: char| c.is_ascii_alphanumeric() || "/._-+=:,@".contains(c);
    match !s.is_empty() && s.chars().all(safe) {
        true => s.to_string(),
        false => format!("'{}'", s.replace('\'', r"'\''")),
    }
}

/// The binary jobs call: `--bin`, else this one.
fn binary(bin: Option<PathBuf>) -> Result<String> {
    let b = match bin {
        Some(b) => std::path::absolute(b)?,
        None => std::env::current_exe().context("the clumpdem binary's path")?,
    };
    Ok(shell_word(&b.display().to_string()))
}

/// The campaign folder as an absolute path in shell form.
fn dir_word(dir: &Path) -> Result<String> {
    Ok(shell_word(&std::path::absolute(dir)?.display().to_string()))
}

/// `campaign list`.
fn list(dir: &Path, bin: Option<PathBuf>) -> Result<()> {
    load(dir)?;
    let (b, d) = (binary(bin)?, dir_word(dir)?);
    for r in plan::to_run(dir)? {
        outln!("{b} campaign run-one {d} {}", r.index);
    }
    Ok(())
}

/// The `#SBATCH` lines shared by the array and the next-stage job.
fn sbatch_common(a: &SlurmArgs) -> String {
    let mut s = String::new();
    if let Some(p) = &a.partition {
        s += &format!("#SBATCH --partition={p}\n");
    }
    if let Some(t) = &a.time {
        s += &format!("#SBATCH --time={t}\n");
    }
    s
}

/// The job array script of runs `indices`.
fn array_script(a: &SlurmArgs, name: &str, indices: &[usize]) -> Result<String> {
    let (b, d) = (binary(a.bin.clone())?, dir_word(&a.dir)?);
    let logs = std::path::absolute(plan::campaign_dir(&a.dir).join("logs"))?;
    let limit = a.max_parallel.map_or(String::new(), |m| format!("%{m}"));
    Ok(format!(
        "#!/bin/bash\n\
         #SBATCH --job-name={name}\n\
         #SBATCH --array={}{limit}\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --cpus-per-task={}\n\
         {}\
         #SBATCH --output={logs}/%A_%a.out\n\
         #SBATCH --error={logs}/%A_%a.err\n\
         # one run of the campaign per task; the task id is the run index\n\
         export RAYON_NUM_THREADS=\"${{SLURM_CPUS_PER_TASK:-1}}\"\n\
         exec {b} campaign run-one {d} \"$SLURM_ARRAY_TASK_ID\"\n",
        plan::index_ranges(indices),
        a.cpus_per_task,
        sbatch_common(a),
        logs = shell_word(&logs.display().to_string()),
    ))
}

/// The job that runs after the array: merge and plan the next stage, then submit its runs.
fn next_script(a: &SlurmArgs, name: &str, from: usize) -> Result<String> {
    let (b, d) = (binary(a.bin.clone())?, dir_word(&a.dir)?);
    let logs = std::path::absolute(plan::campaign_dir(&a.dir).join("logs"))?;
    let mut again = vec![format!("--cpus-per-task {}", a.cpus_per_task)];
    if let Some(p) = &a.partition {
        again.push(format!("--partition {}", shell_word(p)));
    }
    if let Some(t) = &a.time {
        again.push(format!("--time {}", shell_word(t)));
    }
    if let Some(m) = a.max_parallel {
        again.push(format!("--max-parallel {m}"));
    }
    Ok(format!(
        "#!/bin/bash\n\
         #SBATCH --job-name={name}-next\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --cpus-per-task=1\n\
         {}\
         #SBATCH --output={logs}/next_%j.out\n\
         # merge the finished runs, plan the next stage, submit its runs (those from {from} on)\n\
         set -e\n\
         {b} campaign next {d}\n\
         exec {b} campaign slurm {d} --submit --from-index {from} --bin {b} {}\n",
        sbatch_common(a),
        again.join(" "),
        logs = shell_word(&logs.display().to_string()),
    ))
}

/// Submit a script with `sbatch --parsable` (and extra arguments); returns the job id.
fn sbatch(script: &Path, extra: &[String]) -> Result<String> {
    let out = std::process::Command::new("sbatch")
        .arg("--parsable")
        .args(extra)
        .arg(script)
        .output()
        .context("run sbatch (is Slurm installed and on PATH?)")?;
    if !out.status.success() {
        bail!(
            "sbatch {}: {}",
            script.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let id = text.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() {
        bail!("sbatch {}: no job id in its answer", script.display());
    }
    Ok(id)
}

/// `campaign slurm`.
fn slurm(a: &SlurmArgs) -> Result<()> {
    load(&a.dir)?;
    let from = a.from_index.unwrap_or(0);
    let todo: Vec<usize> = plan::to_run(&a.dir)?
        .iter()
        .map(|r| r.index)
        .filter(|i| *i >= from)
        .collect();
    if todo.is_empty() {
        outln!("nothing to submit: no run left (clumpdem campaign status shows the campaign)");
        return Ok(());
    }
    let cdir = plan::campaign_dir(&a.dir);
    let (sdir, logs) = (cdir.join("slurm"), cdir.join("logs"));
    for d in [&sdir, &logs] {
        std::fs::create_dir_all(d).with_context(|| format!("create {}", d.display()))?;
    }
    let dir_name = std::path::absolute(&a.dir)?
        .file_name()
        .map_or("campaign".into(), |n| n.to_string_lossy().to_string());
    let name = format!("clumpdem-{dir_name}");
    let (first, last) = (todo[0], todo[todo.len() - 1]);
    let array = sdir.join(format!("array_{first}-{last}.sh"));
    let next = sdir.join(format!("next_{first}-{last}.sh"));
    let after = plan::read_runs(&a.dir)?.last().map_or(0, |r| r.index + 1);
    clumpdem::output::write_atomic(&array, array_script(a, &name, &todo)?.as_bytes())?;
    clumpdem::output::write_atomic(&next, next_script(a, &name, after)?.as_bytes())?;
    if !a.submit {
        outln!(
            "wrote {} ({} runs) and {}; submit with: sbatch {} and sbatch \
             --dependency=afterany:<array job id> {}",
            array.display(),
            todo.len(),
            next.display(),
            array.display(),
            next.display()
        );
        return Ok(());
    }
    let job = sbatch(&array, &[])?;
    let dep = sbatch(&next, &[format!("--dependency=afterany:{job}")])?;
    outln!(
        "submitted array job {job} ({} runs: {}) and merge/next job {dep}",
        todo.len(),
        plan::index_ranges(&todo)
    );
    Ok(())
}
