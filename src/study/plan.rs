//! A campaign as a plan plus results, for runs made by other processes or machines (a Slurm job
//! array, GNU parallel, `xargs -P`, shells over ssh) on a shared folder.
//!
//! The campaign folder `DIR/campaign/` holds `runs/<index>.json`, one planned run each (its
//! stage, run id, replicate, seed, factor values, response names and the complete repose
//! config with its seed, or its [`Task`]: a diagnosis's simulation, a seeder run; JSON, which
//! holds every 64-bit seed), and `results/<index>.toml`, one finished run each, written
//! atomically by [`run_one`] (a diagnosis's simulation writes its disk-cache entry instead,
//! the run's `result_file`). A run in flight holds `locks/<index>.lock` locked (the system
//! releases the lock when its process ends, however it ends); a run that ended in an error
//! leaves `failed/<index>.txt` with the message. The results merge into the CSV a local campaign
//! writes ([`stage_records`], [`campaign::write_records`]): same seeds, same values, bit for bit.

use crate::experiments::repose::{load_clump, run_repose, ReposeConfig, ReposeResult};
use crate::experiments::seeder::SeederConfig;
use crate::study::campaign::{self, Point, Record, Response};
use crate::study::closed_loop::staged::PlannedSimulation;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fs::{File, OpenOptions, TryLockError};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One planned run: everything a process needs to make it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannedRun {
    /// Index in the campaign, from 0 (a job array's task id).
    pub index: usize,
    /// Stable id: `<stage>-run<run>-rep<replicate>`.
    pub id: String,
    /// Stage (a calibration stage's short name, or the study's name).
    pub stage: String,
    /// Run id within the stage (the design point).
    pub run: u32,
    /// Replicate index, from 0.
    pub replicate: u32,
    /// The seed of the run, as the local campaign gives it.
    pub seed: u64,
    /// `(factor, actual value)` of the design point, in the stage's order.
    pub factors: Vec<(String, f64)>,
    /// Response names, in the stage CSV's column order.
    pub responses: Vec<String>,
    /// The complete repose config of the run, its seed set (absent: an analytic stand-in, or
    /// the run's `task`).
    pub config: Option<ReposeConfig>,
    /// A run that is not a repose pile (absent: a repose pile or the analytic stand-in).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub task: Option<Task>,
    /// The file the run writes as its result, relative to the output folder (absent:
    /// `campaign/results/<index>.toml`, written by [`run_one`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub result_file: Option<String>,
}

/// What a run makes when it is not a repose pile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Task {
    /// A simulation of a diagnosis; its result is the diagnosis's disk-cache entry.
    Lab(PlannedSimulation),
    /// A seeder run with this complete config.
    Seeder(Box<SeederConfig>),
}

impl PlannedRun {
    /// The design point of the run.
    pub fn point(&self) -> Point {
        Point::new(self.run, self.factors.clone())
    }

    /// The key that identifies the run across plans: stage, run id, replicate.
    fn key(&self) -> (String, u32, u32) {
        (self.stage.clone(), self.run, self.replicate)
    }
}

/// A run to add to the plan (its index is given by [`add_runs`]).
#[derive(Debug, Clone, PartialEq)]
pub struct NewRun {
    /// Stage name.
    pub stage: String,
    /// Design point.
    pub point: Point,
    /// Replicate index.
    pub replicate: u32,
    /// Seed.
    pub seed: u64,
    /// Response names.
    pub responses: Vec<String>,
    /// Complete config (absent: an analytic stand-in, or the task).
    pub config: Option<ReposeConfig>,
    /// A run that is not a repose pile.
    pub task: Option<Task>,
    /// The file the run writes as its result, relative to the output folder.
    pub result_file: Option<String>,
}

impl NewRun {
    /// A run of `stage` at `point` with a repose config (or none: the analytic stand-in).
    pub fn repose(
        stage: &str,
        point: Point,
        replicate: u32,
        seed: u64,
        responses: Vec<String>,
        config: Option<ReposeConfig>,
    ) -> Self {
        NewRun {
            stage: stage.into(),
            point,
            replicate,
            seed,
            responses,
            config,
            task: None,
            result_file: None,
        }
    }
}

/// One finished run, as written by [`run_one`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// Index of the planned run.
    pub index: usize,
    /// Its stable id.
    pub id: String,
    /// `(response, value)` in the planned order.
    pub responses: Vec<(String, f64)>,
    /// Wall-clock time of the run, s.
    pub wall_time_s: f64,
}

/// Where a planned run stands.
#[derive(Debug, Clone, PartialEq)]
pub enum RunState {
    /// Its result is written.
    Done,
    /// A process is running it now.
    Running,
    /// Its last attempt ended in this error (it is run again by the next attempt).
    Failed(String),
    /// Not run yet, or its process was killed before it finished.
    Missing,
}

/// What [`run_one`] did.
#[derive(Debug, Clone, PartialEq)]
pub enum RunOutcome {
    /// Ran it and wrote its result.
    Ran(RunResult),
    /// Its result was already written: nothing done.
    AlreadyDone,
    /// Another process is running it: nothing done.
    RunningElsewhere,
}

/// The campaign folder inside an output folder.
pub fn campaign_dir(dir: &Path) -> PathBuf {
    dir.join("campaign")
}

/// A file of the campaign folder: `<dir>/campaign/<part>/<index, 5 digits><ext>`.
fn file(dir: &Path, part: &str, index: usize, ext: &str) -> PathBuf {
    campaign_dir(dir)
        .join(part)
        .join(format!("{index:05}{ext}"))
}

/// Parse a TOML file of the campaign folder, naming it in errors.
fn read_toml<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    toml::from_str(&text).map_err(|e| Error::invalid(format!("{}: {e}", path.display())))
}

/// Parse a JSON file of the campaign folder, naming it in errors.
fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    serde_json::from_str(&text).map_err(|e| Error::invalid(format!("{}: {e}", path.display())))
}

/// Serialise to TOML (as the campaign folder's files are written).
fn to_toml<T: Serialize>(what: &T, path: &Path) -> Result<String> {
    toml::to_string(what).map_err(|e| Error::invalid(format!("{}: {e}", path.display())))
}

/// The indices of the files `<index>.<ext>` in a campaign sub-folder.
fn indices(dir: &Path, part: &str, ext: &str) -> Result<Vec<usize>> {
    let d = campaign_dir(dir).join(part);
    let entries = match std::fs::read_dir(&d) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(vec![]),
        Err(e) => return Err(Error::io(&d, e)),
    };
    let mut out = vec![];
    for e in entries {
        let name = e.map_err(|e| Error::io(&d, e))?.file_name();
        let name = name.to_string_lossy();
        if let Some(i) = name.strip_suffix(ext).and_then(|s| s.parse::<usize>().ok()) {
            out.push(i);
        }
    }
    out.sort_unstable();
    Ok(out)
}

/// Every planned run, by index; each file is checked to hold the index of its name.
pub fn read_runs(dir: &Path) -> Result<Vec<PlannedRun>> {
    let mut runs = vec![];
    for i in indices(dir, "runs", ".json")? {
        let path = file(dir, "runs", i, ".json");
        let r: PlannedRun = read_json(&path)?;
        if r.index != i {
            return Err(Error::invalid(format!(
                "{}: holds run index {}, not {i}",
                path.display(),
                r.index
            )));
        }
        runs.push(r);
    }
    Ok(runs)
}

/// One planned run by index; an index not planned is refused with the planned range.
pub fn read_run(dir: &Path, index: usize) -> Result<PlannedRun> {
    let path = file(dir, "runs", index, ".json");
    if !path.exists() {
        let all = indices(dir, "runs", ".json")?;
        let range = match (all.first(), all.last()) {
            (Some(a), Some(b)) => format!("[{a}, {b}]"),
            _ => "none: nothing is planned (clumpdem campaign plan)".into(),
        };
        return Err(Error::OutOfRange {
            field: format!("run index (campaign {})", dir.display()),
            value: index.to_string(),
            range,
        });
    }
    read_json(&path)
}

/// `f` with the campaign's plan locked against every other process (`campaign/plan.lock`).
fn with_plan_lock<T>(dir: &Path, f: impl FnOnce() -> Result<T>) -> Result<T> {
    let d = campaign_dir(dir);
    std::fs::create_dir_all(&d).map_err(|e| Error::io(&d, e))?;
    let path = d.join("plan.lock");
    let lock = OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| Error::io(&path, e))?;
    lock.lock().map_err(|e| Error::io(&path, e))?;
    let out = f();
    lock.unlock().map_err(|e| Error::io(&path, e))?;
    out
}

/// Add runs to the plan and return their indices: a run already planned (same stage, run id
/// and replicate) keeps its index and must have the same seed, factors and config; a new one
/// gets the next index. Each run file is written atomically and read back to check that its
/// values survive the round trip exactly.
pub fn add_runs(dir: &Path, new: &[NewRun]) -> Result<Vec<usize>> {
    with_plan_lock(dir, || {
        let planned = read_runs(dir)?;
        let mut by_key: BTreeMap<(String, u32, u32), PlannedRun> =
            planned.into_iter().map(|r| (r.key(), r)).collect();
        let mut next = by_key.values().map(|r| r.index + 1).max().unwrap_or(0);
        let d = campaign_dir(dir).join("runs");
        std::fs::create_dir_all(&d).map_err(|e| Error::io(&d, e))?;
        let mut out = vec![];
        for n in new {
            let run = PlannedRun {
                index: next,
                id: format!("{}-run{}-rep{}", n.stage, n.point.run, n.replicate),
                stage: n.stage.clone(),
                run: n.point.run,
                replicate: n.replicate,
                seed: n.seed,
                factors: n.point.factors.clone(),
                responses: n.responses.clone(),
                config: n.config.clone(),
                task: n.task.clone(),
                result_file: n.result_file.clone(),
            };
            if let Some(old) = by_key.get(&run.key()) {
                let same = PlannedRun {
                    index: old.index,
                    ..run.clone()
                } == *old;
                if !same {
                    return Err(Error::invalid(format!(
                        "{}: run {} is planned with other values (seed, factors or config); \
                         plan into a new folder",
                        file(dir, "runs", old.index, ".json").display(),
                        old.id
                    )));
                }
                out.push(old.index);
                continue;
            }
            let path = file(dir, "runs", next, ".json");
            let text = serde_json::to_string_pretty(&run)
                .map_err(|e| Error::invalid(format!("{}: {e}", path.display())))?;
            let back: PlannedRun = serde_json::from_str(&text)
                .map_err(|e| Error::invalid(format!("{}: {e}", path.display())))?;
            if back != run {
                return Err(Error::invalid(format!(
                    "{}: the run does not read back exactly from JSON",
                    path.display()
                )));
            }
            crate::output::write_atomic(&path, text.as_bytes())?;
            out.push(next);
            by_key.insert(run.key(), run);
            next += 1;
        }
        Ok(out)
    })
}

/// The finished result of a run, if written.
pub fn read_result(dir: &Path, index: usize) -> Result<Option<RunResult>> {
    let path = file(dir, "results", index, ".toml");
    if !path.exists() {
        return Ok(None);
    }
    read_toml(&path).map(Some)
}

/// Whether the result of `run` is written (its result file, or its `results/` entry).
fn done(dir: &Path, run: &PlannedRun) -> bool {
    match &run.result_file {
        Some(f) => dir.join(f).exists(),
        None => file(dir, "results", run.index, ".toml").exists(),
    }
}

/// Open (creating) the lock file of a run.
fn open_lock(dir: &Path, index: usize) -> Result<(File, PathBuf)> {
    let path = file(dir, "locks", index, ".lock");
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).map_err(|e| Error::io(d, e))?;
    }
    let f = OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| Error::io(&path, e))?;
    Ok((f, path))
}

/// Where run `index` stands.
pub fn state(dir: &Path, index: usize) -> Result<RunState> {
    run_state(dir, &read_run(dir, index)?)
}

/// Where a planned run stands.
pub fn run_state(dir: &Path, run: &PlannedRun) -> Result<RunState> {
    let index = run.index;
    if done(dir, run) {
        return Ok(RunState::Done);
    }
    if file(dir, "locks", index, ".lock").exists() {
        let (f, path) = open_lock(dir, index)?;
        match f.try_lock() {
            Ok(()) => drop(f),
            Err(TryLockError::WouldBlock) => return Ok(RunState::Running),
            Err(TryLockError::Error(e)) => return Err(Error::io(&path, e)),
        }
    }
    let failed = file(dir, "failed", index, ".txt");
    Ok(match std::fs::read_to_string(&failed) {
        Ok(m) => RunState::Failed(m.trim().to_string()),
        Err(_) => RunState::Missing,
    })
}

/// Make run `index` with `simulate` unless it is done or in flight elsewhere: the run is locked
/// while it runs, its result written atomically (a killed run leaves nothing, and is missing);
/// an error is recorded in `failed/` and returned. A run with a `result_file` writes that file
/// itself, in `simulate`; the others get `results/<index>.toml`.
pub fn run_one<F>(dir: &Path, index: usize, simulate: F) -> Result<RunOutcome>
where
    F: FnOnce(&PlannedRun) -> Result<Response>,
{
    let run = read_run(dir, index)?;
    let (lock, lock_path) = open_lock(dir, index)?;
    match lock.try_lock() {
        Ok(()) => {}
        Err(TryLockError::WouldBlock) => return Ok(RunOutcome::RunningElsewhere),
        Err(TryLockError::Error(e)) => return Err(Error::io(&lock_path, e)),
    }
    if done(dir, &run) {
        return Ok(RunOutcome::AlreadyDone);
    }
    let failed = file(dir, "failed", index, ".txt");
    let t0 = Instant::now();
    let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| simulate(&run)))
        .unwrap_or_else(|_| Err(Error::invalid("the run panicked")))
        .and_then(|resp| ordered(&run, &resp));
    let wall_time_s = t0.elapsed().as_secs_f64();
    let responses = match out {
        Ok(r) => r,
        Err(e) => {
            if let Some(d) = failed.parent() {
                std::fs::create_dir_all(d).map_err(|e| Error::io(d, e))?;
            }
            crate::output::write_atomic(&failed, format!("{e}\n").as_bytes())?;
            return Err(Error::invalid(format!("run {index} ({}): {e}", run.id)));
        }
    };
    let result = RunResult {
        index,
        id: run.id.clone(),
        responses,
        wall_time_s,
    };
    if run.result_file.is_none() {
        let path = file(dir, "results", index, ".toml");
        if let Some(d) = path.parent() {
            std::fs::create_dir_all(d).map_err(|e| Error::io(d, e))?;
        }
        crate::output::write_atomic(&path, to_toml(&result, &path)?.as_bytes())?;
    }
    let _ = std::fs::remove_file(&failed);
    drop(lock);
    Ok(RunOutcome::Ran(result))
}

/// The responses of a run in its planned order; one missing is an error.
fn ordered(run: &PlannedRun, resp: &Response) -> Result<Vec<(String, f64)>> {
    run.responses
        .iter()
        .map(|n| {
            resp.get(n)
                .map(|v| (n.clone(), *v))
                .ok_or_else(|| Error::invalid(format!("{}: response \"{n}\" not returned", run.id)))
        })
        .collect()
}

/// The finished runs of `stage` as campaign records (the rows a local campaign writes).
pub fn stage_records(dir: &Path, runs: &[PlannedRun], stage: &str) -> Result<Vec<Record>> {
    let mut out = vec![];
    for r in runs.iter().filter(|r| r.stage == stage) {
        let Some(res) = read_result(dir, r.index)? else {
            continue;
        };
        let names: Vec<&String> = res.responses.iter().map(|p| &p.0).collect();
        if names != r.responses.iter().collect::<Vec<_>>() {
            return Err(Error::invalid(format!(
                "{}: responses {names:?}, planned {:?}",
                file(dir, "results", r.index, ".toml").display(),
                r.responses
            )));
        }
        out.push(Record {
            run: r.run,
            replicate: r.replicate,
            seed: r.seed,
            factors: r.factors.iter().map(|p| p.1).collect(),
            responses: res.responses.iter().map(|p| p.1).collect(),
            wall_time_s: res.wall_time_s,
        });
    }
    out.sort_by_key(|r| (r.run, r.replicate));
    Ok(out)
}

/// The value of a named response of a repose run: `angle_deg`, `pile_height_m`, `steps` or
/// `time_step_s` (no wall time: a campaign's data files are the same bytes however it ran; the
/// wall times go to its timings file).
pub fn repose_value(r: &ReposeResult, name: &str) -> Result<f64> {
    Ok(match name {
        "angle_deg" => r.angle_deg,
        "pile_height_m" => r.pile_height_m,
        "steps" => r.steps as f64,
        "time_step_s" => r.time_step_s,
        _ => {
            return Err(Error::invalid(format!(
                "unknown repose response \"{name}\" (angle_deg, pile_height_m, steps, \
                 time_step_s)"
            )))
        }
    })
}

/// The named responses of a repose run.
pub fn repose_responses(r: &ReposeResult, names: &[&str]) -> Result<Response> {
    names
        .iter()
        .map(|n| Ok((n.to_string(), repose_value(r, n)?)))
        .collect()
}

/// Make a planned repose run: its config's clump, the repose test, its responses.
pub fn run_planned_repose(run: &PlannedRun, cfg: &ReposeConfig) -> Result<Response> {
    let clump = load_clump(cfg)?;
    let (r, _) = run_repose(cfg, &clump, None, &mut |_| {})?;
    let names: Vec<&str> = run.responses.iter().map(String::as_str).collect();
    repose_responses(&r, &names)
}

/// The planned runs that are neither done nor in flight, by index.
pub fn to_run(dir: &Path) -> Result<Vec<PlannedRun>> {
    let mut out = vec![];
    for r in read_runs(dir)? {
        if matches!(run_state(dir, &r)?, RunState::Missing | RunState::Failed(_)) {
            out.push(r);
        }
    }
    Ok(out)
}

/// Write a job array's index list compactly: `0-3,7,9-10`.
pub fn index_ranges(indices: &[usize]) -> String {
    let mut parts: Vec<String> = vec![];
    let mut i = 0;
    while i < indices.len() {
        let mut j = i;
        while j + 1 < indices.len() && indices[j + 1] == indices[j] + 1 {
            j += 1;
        }
        parts.push(match j > i {
            true => format!("{}-{}", indices[i], indices[j]),
            false => indices[i].to_string(),
        });
        i = j + 1;
    }
    parts.join(",")
}

/// Write the stage CSV of `stage` in `dir` from the finished runs (the local campaign's file).
pub fn merge_stage(dir: &Path, runs: &[PlannedRun], stage: &str, csv_path: &Path) -> Result<usize> {
    let Some(first) = runs.iter().find(|r| r.stage == stage) else {
        return Ok(0);
    };
    let records = stage_records(dir, runs, stage)?;
    let factors: Vec<String> = first.factors.iter().map(|p| p.0.clone()).collect();
    campaign::write_records(csv_path, &factors, &first.responses, &records)?;
    Ok(records.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("clumpdem-plan-{}-{name}", std::process::id()));
        std::fs::remove_dir_all(&d).ok();
        d
    }

    fn new_run(run: u32, rep: u32) -> NewRun {
        NewRun::repose(
            "s",
            Point::new(run, vec![("E".into(), 0.1 + 0.2)]),
            rep,
            campaign::run_seed(7, run, rep),
            vec!["y".into()],
            Some(ReposeConfig::quick(10)),
        )
    }

    #[test]
    fn runs_keep_their_index_and_results_merge_into_the_local_rows() {
        let dir = tmp("merge");
        let a = add_runs(&dir, &[new_run(1, 0), new_run(1, 1)]).unwrap();
        let b = add_runs(&dir, &[new_run(1, 1), new_run(2, 0)]).unwrap();
        assert_eq!((a, b), (vec![0, 1], vec![1, 2]));
        let mut changed = new_run(2, 0);
        changed.seed += 1;
        assert!(add_runs(&dir, &[changed]).is_err());
        assert_eq!(
            read_runs(&dir).unwrap()[0].config,
            Some(ReposeConfig::quick(10))
        );
        let y = |r: &PlannedRun| Ok(Response::from([("y".to_string(), r.seed as f64 / 3.0)]));
        assert!(matches!(run_one(&dir, 2, y).unwrap(), RunOutcome::Ran(_)));
        assert_eq!(run_one(&dir, 2, y).unwrap(), RunOutcome::AlreadyDone);
        let e = run_one(&dir, 0, |_| Err(Error::invalid("boom"))).unwrap_err();
        assert!(e.to_string().contains("boom"));
        assert_eq!(state(&dir, 0).unwrap(), RunState::Failed("boom".into()));
        assert_eq!(state(&dir, 1).unwrap(), RunState::Missing);
        assert_eq!(
            to_run(&dir)
                .unwrap()
                .iter()
                .map(|r| r.index)
                .collect::<Vec<_>>(),
            [0, 1]
        );
        run_one(&dir, 0, y).unwrap();
        run_one(&dir, 1, y).unwrap();
        assert_eq!(state(&dir, 0).unwrap(), RunState::Done);
        let runs = read_runs(&dir).unwrap();
        let recs = stage_records(&dir, &runs, "s").unwrap();
        for r in &recs {
            assert_eq!(r.responses[0], r.seed as f64 / 3.0, "bit for bit");
        }
        assert_eq!(recs.len(), 3);
        let e = read_run(&dir, 9).unwrap_err().to_string();
        assert!(e.contains("[0, 2]"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_run_with_a_result_file_is_done_once_it_wrote_that_file() {
        let dir = tmp("result-file");
        let run = NewRun {
            responses: vec![],
            config: None,
            result_file: Some("simulations/0123.json".into()),
            ..new_run(1, 0)
        };
        assert_eq!(add_runs(&dir, &[run]).unwrap(), [0]);
        assert_eq!(state(&dir, 0).unwrap(), RunState::Missing);
        let write = |_: &PlannedRun| {
            std::fs::create_dir_all(dir.join("simulations")).unwrap();
            std::fs::write(dir.join("simulations/0123.json"), "{}").unwrap();
            Ok(Response::new())
        };
        assert!(matches!(
            run_one(&dir, 0, write).unwrap(),
            RunOutcome::Ran(_)
        ));
        assert_eq!(state(&dir, 0).unwrap(), RunState::Done);
        assert!(!file(&dir, "results", 0, ".toml").exists());
        assert_eq!(run_one(&dir, 0, write).unwrap(), RunOutcome::AlreadyDone);
        assert!(to_run(&dir).unwrap().is_empty());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn index_lists() {
        assert_eq!(index_ranges(&[0, 1, 2, 3, 7, 9, 10]), "0-3,7,9-10");
        assert_eq!(index_ranges(&[5]), "5");
        assert_eq!(index_ranges(&[]), "");
    }
}
