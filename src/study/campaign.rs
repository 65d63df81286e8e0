//! Campaigns: every design point run with replicates, a few at a time, each finished run
//! appended to a CSV at once, resumable after an interruption.
//!
//! The CSV has the columns `run, replicate, seed, <factors...>, <responses...>`, one row per
//! finished `(run, replicate)`, in plan order (sorted by run, then replicate), and holds no
//! wall-clock value: the same campaign gives the same file byte for byte, whatever the order,
//! the number of threads or processes, or the machines that ran it. The file is written whole
//! and atomically after each finished run. The wall time of each run goes to the sidecar
//! `<stem>.timings.csv` (columns `run, replicate, wall_time_s`, same order, written with the
//! data file; a run with no line there counts 0 s). On restart the file is read back: finished
//! pairs are skipped, a truncated last line (a row appended by another writer killed mid-write)
//! is cut off, and rows that do not belong to this
//! campaign (other columns, other factor values, other seeds, a pair twice) are an error, so a
//! finished run is never lost or repeated. The seed of a `(run, replicate)` depends only on the
//! campaign seed, so results do not depend on the order or number of threads.
//!
//! Several processes may work on one campaign at once (two `clumpdem sphere-study` on one
//! `--out` folder): each claims a run before it starts it, under a lock file next to the CSV
//! (`<csv>.lock`), in a claims folder (`<csv>.claims`, one locked file per run in flight), so
//! they share the runs and none is run twice. The system releases a killed process's locks,
//! so its claims are taken over (with a note) by the next process that looks; each process
//! returns once every run is finished, waiting for the runs the others have in flight.

use super::schedule::pull_runs;
use crate::table::Table;
use crate::{Error, Result};
use indicatif::{ProgressBar, ProgressStyle};
use std::collections::{BTreeMap, BTreeSet};
use std::fs::{File, OpenOptions, TryLockError};
use std::io::{IsTerminal, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// A design point: a run id and actual factor values (in a fixed order).
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Run id (unique within a campaign).
    pub run: u32,
    /// `(factor, actual value)` pairs; every point of a campaign has the same factors in order.
    pub factors: Vec<(String, f64)>,
}

impl Point {
    /// A point from a run id and `(name, value)` pairs.
    pub fn new(run: u32, factors: Vec<(String, f64)>) -> Self {
        Point { run, factors }
    }

    /// Value of a factor.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.factors.iter().find(|(n, _)| n == name).map(|p| p.1)
    }

    /// Factor names in order.
    pub fn names(&self) -> Vec<String> {
        self.factors.iter().map(|p| p.0.clone()).collect()
    }
}

/// The responses of one run, keyed by name (must be the campaign's `responses`).
pub type Response = BTreeMap<String, f64>;

/// How to run a campaign.
#[derive(Debug, Clone)]
pub struct CampaignConfig {
    /// Replicates per point (the paper repeats each run three times).
    pub replicates: u32,
    /// Campaign seed; each run's seed is derived from it by [`run_seed`].
    pub seed: u64,
    /// Runs at a time (worker threads).
    pub threads: usize,
    /// Response names, in CSV column order.
    pub responses: Vec<String>,
    /// Show a progress bar (only ever on a terminal).
    pub progress: bool,
    /// Go on with the other runs after a failure (the campaign still ends in an error).
    pub keep_going: bool,
    /// When set, no new run starts; runs in flight finish and are saved.
    pub stop: Option<Arc<AtomicBool>>,
}

impl Default for CampaignConfig {
    fn default() -> Self {
        CampaignConfig {
            replicates: 3,
            seed: 0,
            threads: 2,
            responses: vec!["angle_deg".into()],
            progress: true,
            keep_going: false,
            stop: None,
        }
    }
}

/// One finished run, as in the CSV.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Run id.
    pub run: u32,
    /// Replicate index, from 0.
    pub replicate: u32,
    /// The seed the run was given.
    pub seed: u64,
    /// Factor values, in the campaign's order.
    pub factors: Vec<f64>,
    /// Response values, in the campaign's order.
    pub responses: Vec<f64>,
    /// Wall-clock time of the run, s (kept in the timings sidecar, not in the data CSV).
    pub wall_time_s: f64,
}

/// What a campaign call did.
#[derive(Debug, Clone)]
pub struct CampaignOutcome {
    /// All finished runs (from the CSV and from this call), sorted by (run, replicate).
    pub records: Vec<Record>,
    /// Finished runs this call did not run: found in the CSV, or written there meanwhile by
    /// another process working on the same campaign.
    pub resumed: usize,
    /// Runs finished by this call.
    pub ran: usize,
    /// Whether every (point, replicate) is finished.
    pub complete: bool,
    /// Notes (e.g. a truncated last line that was cut off).
    pub notes: Vec<String>,
}

impl CampaignOutcome {
    /// Mean, sample standard deviation and count of `response` per run id.
    pub fn summary(
        &self,
        responses: &[String],
        response: &str,
    ) -> Result<BTreeMap<u32, (f64, f64, usize)>> {
        let j = responses
            .iter()
            .position(|r| r == response)
            .ok_or_else(|| Error::invalid(format!("no response \"{response}\"")))?;
        let mut by_run: BTreeMap<u32, Vec<f64>> = BTreeMap::new();
        for r in &self.records {
            by_run.entry(r.run).or_default().push(r.responses[j]);
        }
        Ok(by_run.into_iter().map(|(k, v)| (k, mean_sd(&v))).collect())
    }
}

/// Mean, sample standard deviation (0 for one value) and count.
pub fn mean_sd(v: &[f64]) -> (f64, f64, usize) {
    if v.is_empty() {
        return (f64::NAN, 0.0, 0);
    }
    let (m, sd) = crate::measure::fit::mean_sd(v);
    (m, sd, v.len())
}

/// SplitMix64 finaliser (Steele, Lea & Flood 2014).
fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of `(run, replicate)` in a campaign seeded `seed`: independent of run order.
pub fn run_seed(seed: u64, run: u32, replicate: u32) -> u64 {
    splitmix64(splitmix64(splitmix64(seed) ^ u64::from(run)) ^ u64::from(replicate))
}

/// CSV header of a campaign.
fn header(factors: &[String], responses: &[String]) -> Vec<String> {
    let mut h: Vec<String> = ["run", "replicate", "seed"].map(String::from).to_vec();
    h.extend(factors.iter().cloned());
    h.extend(responses.iter().cloned());
    h
}

/// One CSV line (with newline) of a record; `{}` prints f64 so that it parses back exactly.
fn record_line(r: &Record) -> String {
    let mut cells = vec![
        r.run.to_string(),
        r.replicate.to_string(),
        r.seed.to_string(),
    ];
    cells.extend(r.factors.iter().chain(&r.responses).map(|v| format!("{v}")));
    cells.join(",") + "\n"
}

/// The header of a timings sidecar.
const TIMINGS_HEADER: &str = "run,replicate,wall_time_s";

/// The timings sidecar of a campaign CSV: `<stem>.timings.csv` next to it.
pub fn timings_path(csv_path: &Path) -> PathBuf {
    let stem = csv_path
        .file_stem()
        .map_or("campaign".into(), |s| s.to_string_lossy().to_string());
    csv_path.with_file_name(format!("{stem}.timings.csv"))
}

/// The wall times of a timings sidecar by `(run, replicate)` (a missing file has none).
fn read_timings(csv_path: &Path) -> Result<BTreeMap<(u32, u32), f64>> {
    let path = timings_path(csv_path);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(BTreeMap::new()),
        Err(e) => return Err(Error::io(&path, e)),
    };
    let table = Table::parse(&text, &path.display().to_string())?;
    let mut out = BTreeMap::new();
    for row in &table.rows {
        let parsed = match row.cells.len() {
            3 => table
                .integer(row, 0)
                .ok()
                .zip(table.integer(row, 1).ok())
                .zip(table.number(row, 2).ok())
                .map(|((run, rep), t)| ((run as u32, rep as u32), t)),
            _ => None,
        };
        let Some((key, t)) = parsed else {
            return Err(Error::invalid(format!(
                "{}: line {}: expected {TIMINGS_HEADER}, got \"{}\"",
                path.display(),
                row.line,
                row.cells.join(",")
            )));
        };
        out.insert(key, t);
    }
    Ok(out)
}

/// Write a campaign's data CSV (header `head`, rows in plan order) and its timings sidecar,
/// each whole and atomically.
fn write_files(csv_path: &Path, head: &[String], records: &[Record]) -> Result<()> {
    let mut sorted: Vec<&Record> = records.iter().collect();
    sorted.sort_by_key(|r| (r.run, r.replicate));
    let mut data = head.join(",") + "\n";
    let mut times = format!("{TIMINGS_HEADER}\n");
    for r in sorted {
        data += &record_line(r);
        times += &format!("{},{},{}\n", r.run, r.replicate, r.wall_time_s);
    }
    crate::output::write_atomic(csv_path, data.as_bytes())?;
    crate::output::write_atomic(&timings_path(csv_path), times.as_bytes())
}

/// Check that all points have the same factors and distinct run ids; return the factor names.
fn check_points(points: &[Point]) -> Result<Vec<String>> {
    let names = points.first().map(Point::names).unwrap_or_default();
    let mut seen = BTreeSet::new();
    for p in points {
        if p.names() != names {
            return Err(Error::invalid(format!(
                "campaign: run {} has factors {:?}, run {} has {:?}",
                p.run,
                p.names(),
                points[0].run,
                names
            )));
        }
        if !seen.insert(p.run) {
            return Err(Error::invalid(format!(
                "campaign: run id {} appears twice",
                p.run
            )));
        }
    }
    Ok(names)
}

/// Read the finished records of a campaign CSV; cut off a truncated last line.
fn read_existing(
    csv_path: &Path,
    points: &BTreeMap<u32, &Point>,
    expected_header: &[String],
    config: &CampaignConfig,
    notes: &mut Vec<String>,
) -> Result<Vec<Record>> {
    let text = match std::fs::read_to_string(csv_path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(vec![]),
        Err(e) => return Err(Error::io(csv_path, e)),
    };
    let complete_len = text.rfind('\n').map_or(0, |i| i + 1);
    if complete_len < text.len() {
        let f = std::fs::OpenOptions::new()
            .write(true)
            .open(csv_path)
            .map_err(|e| Error::io(csv_path, e))?;
        f.set_len(complete_len as u64)
            .map_err(|e| Error::io(csv_path, e))?;
        notes.push(format!(
            "{}: cut off a truncated last line ({:?}); that run will be run again",
            csv_path.display(),
            &text[complete_len..]
        ));
    }
    if text[..complete_len].trim().is_empty() {
        return Ok(vec![]);
    }
    let table = Table::parse(&text[..complete_len], &csv_path.display().to_string())?;
    if table.header != expected_header {
        return Err(Error::invalid(format!(
            "{}: columns {} differ from this campaign's {}: it belongs to another campaign",
            csv_path.display(),
            table.header.join(","),
            expected_header.join(",")
        )));
    }
    let nf = points.values().next().map_or(0, |p| p.factors.len());
    let timings = read_timings(csv_path)?;
    let mut seen = BTreeSet::new();
    let mut out = vec![];
    for row in &table.rows {
        let at = format!("{}: line {}", csv_path.display(), row.line);
        if row.cells.len() != expected_header.len() {
            return Err(Error::invalid(format!(
                "{at}: {} cells, expected {}",
                row.cells.len(),
                expected_header.len()
            )));
        }
        let num = |c: usize| table.number(row, c);
        let int = |c: usize| table.integer(row, c);
        let run = int(0)? as u32;
        let replicate = int(1)? as u32;
        let rec = Record {
            run,
            replicate,
            seed: int(2)?,
            factors: (3..3 + nf).map(num).collect::<Result<_>>()?,
            responses: (3 + nf..row.cells.len()).map(num).collect::<Result<_>>()?,
            wall_time_s: timings.get(&(run, replicate)).copied().unwrap_or(0.0),
        };
        let point = points.get(&run).ok_or_else(|| {
            Error::invalid(format!("{at}: run {run} is not a point of this campaign"))
        })?;
        let values: Vec<f64> = point.factors.iter().map(|p| p.1).collect();
        if rec.factors != values {
            return Err(Error::invalid(format!(
                "{at}: run {run} has factors {:?} in the file but {values:?} in this campaign",
                rec.factors
            )));
        }
        if rec.seed != run_seed(config.seed, run, replicate) {
            return Err(Error::invalid(format!(
                "{at}: run {run} replicate {replicate} has seed {}, not this campaign's",
                rec.seed
            )));
        }
        if !seen.insert((run, replicate)) {
            return Err(Error::invalid(format!(
                "{at}: run {run} replicate {replicate} appears twice"
            )));
        }
        out.push(rec);
    }
    Ok(out)
}

/// The finished records of a campaign CSV, checked against `points` and `config` as a resumed
/// campaign checks them (nothing is run or written; a missing file has none).
pub fn read_finished(
    points: &[Point],
    config: &CampaignConfig,
    csv_path: &Path,
) -> Result<Vec<Record>> {
    let names = check_points(points)?;
    let by_run: BTreeMap<u32, &Point> = points.iter().map(|p| (p.run, p)).collect();
    let mut notes = vec![];
    let mut recs = match std::fs::read_to_string(csv_path) {
        Ok(t) if !t.ends_with('\n') && !t.is_empty() => {
            return Err(Error::invalid(format!(
                "{}: the last line is cut short",
                csv_path.display()
            )))
        }
        Ok(_) => read_existing(
            csv_path,
            &by_run,
            &header(&names, &config.responses),
            config,
            &mut notes,
        )?,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => vec![],
        Err(e) => return Err(Error::io(csv_path, e)),
    };
    recs.sort_by_key(|r| (r.run, r.replicate));
    Ok(recs)
}

/// Write `records` as a whole campaign CSV and its timings sidecar (the files a campaign
/// writes: its columns, rows in plan order), atomically.
pub fn write_records(
    csv_path: &Path,
    factors: &[String],
    responses: &[String],
    records: &[Record],
) -> Result<()> {
    write_files(csv_path, &header(factors, responses), records)
}

/// The progress bar: hidden unless asked for and stderr is a terminal.
fn progress_bar(config: &CampaignConfig, total: usize, done: usize) -> ProgressBar {
    if !config.progress || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(total as u64);
    pb.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:30}] {pos}/{len} runs, eta {eta} {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    pb.set_position(done as u64);
    pb
}

/// Run `f(point, replicate, seed)` for every point and replicate not yet in `csv_path`,
/// `config.threads` at a time, appending each finished run to the CSV at once.
///
/// Returns all finished records; a failed or panicking run is not written (it runs again on
/// resume) and makes the call end in an error after the runs in flight are saved. Several
/// processes (or calls) on one CSV share its runs: each run is claimed before it starts, so no
/// run is done twice, and a call returns when every run is finished, by it or by the others.
pub fn run_campaign<F>(
    points: &[Point],
    config: &CampaignConfig,
    csv_path: &Path,
    f: F,
) -> Result<CampaignOutcome>
where
    F: Fn(&Point, u32, u64) -> Result<Response> + Sync,
{
    let all: Vec<u32> = points.iter().map(|p| p.run).collect();
    run_campaign_part(points, &all, config, csv_path, f)
}

/// How long a worker waits before it looks again when every run left is in flight in another
/// process.
const WAIT_FOR_OTHERS: Duration = Duration::from_millis(200);

/// `path` with `suffix` added to its file name (`runs.csv` -> `runs.csv.lock`).
fn sibling(path: &Path, suffix: &str) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(suffix);
    PathBuf::from(s)
}

/// The files a campaign shares with every process working on it: the CSV and its timings; the
/// lock file `<csv>.lock`, held while the CSV is read, a run claimed or the files rewritten with
/// a finished run; and the claims
/// folder `<csv>.claims`, with one file per run in flight that the process running it holds
/// locked (the system releases the lock when that process ends, however it ends, so the claim
/// of a killed process is taken over).
struct Shared<'a> {
    csv_path: &'a Path,
    lock_path: PathBuf,
    claims: PathBuf,
    by_run: BTreeMap<u32, &'a Point>,
    head: Vec<String>,
    config: &'a CampaignConfig,
    state: Mutex<SharedState>,
}

/// What the workers of one call share, behind one mutex.
struct SharedState {
    /// The open lock file.
    lock: File,
    /// This call's claims, open and locked.
    held: BTreeMap<(u32, u32), File>,
    /// Notes for the outcome.
    notes: Vec<String>,
}

/// What a worker does next.
enum Next {
    /// Run `todo[i]`: it is claimed.
    Run(usize),
    /// Every run left is in flight in other processes (one named): look again later.
    Wait(String),
    /// Nothing left for this worker.
    Done,
}

impl<'a> Shared<'a> {
    /// Open (creating) the CSV and the lock file of a campaign.
    fn open(
        csv_path: &'a Path,
        by_run: BTreeMap<u32, &'a Point>,
        head: Vec<String>,
        config: &'a CampaignConfig,
    ) -> Result<Self> {
        let lock_path = sibling(csv_path, ".lock");
        let lock = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&lock_path)
            .map_err(|e| Error::io(&lock_path, e))?;
        Ok(Shared {
            csv_path,
            claims: sibling(csv_path, ".claims"),
            lock_path,
            by_run,
            head,
            config,
            state: Mutex::new(SharedState {
                lock,
                held: BTreeMap::new(),
                notes: vec![],
            }),
        })
    }

    /// `f` with the campaign locked against every other process and worker.
    fn locked<T>(&self, f: impl FnOnce(&mut SharedState) -> Result<T>) -> Result<T> {
        let mut st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        st.lock.lock().map_err(|e| Error::io(&self.lock_path, e))?;
        let out = f(&mut st);
        let unlocked = st.lock.unlock().map_err(|e| Error::io(&self.lock_path, e));
        let out = out?;
        unlocked?;
        Ok(out)
    }

    /// The finished records in the CSV (locked): a truncated last line can only be left by a
    /// process that died while writing it, and is cut off; an empty file gets the header.
    fn read(&self, st: &mut SharedState) -> Result<Vec<Record>> {
        let recs = read_existing(
            self.csv_path,
            &self.by_run,
            &self.head,
            self.config,
            &mut st.notes,
        )?;
        let empty = std::fs::metadata(self.csv_path).map_or(true, |m| m.len() == 0);
        if empty {
            write_files(self.csv_path, &self.head, &[])?;
        }
        Ok(recs)
    }

    /// The claim file of `(run, replicate)`.
    fn claim_path(&self, key: (u32, u32)) -> PathBuf {
        self.claims.join(format!("run-{}-rep-{}", key.0, key.1))
    }

    /// Claim the first run of `todo` that is neither finished nor in flight; also returns how
    /// many of `todo` are finished.
    fn next(&self, todo: &[(&Point, u32)]) -> Result<(Next, usize)> {
        self.locked(|st| {
            let done: BTreeSet<(u32, u32)> = self
                .read(st)?
                .iter()
                .map(|r| (r.run, r.replicate))
                .collect();
            let finished = todo
                .iter()
                .filter(|(p, r)| done.contains(&(p.run, *r)))
                .count();
            let mut busy = None;
            for (i, (p, r)) in todo.iter().enumerate() {
                let key = (p.run, *r);
                if done.contains(&key) || st.held.contains_key(&key) {
                    continue;
                }
                std::fs::create_dir_all(&self.claims).map_err(|e| Error::io(&self.claims, e))?;
                let path = self.claim_path(key);
                let mut file = OpenOptions::new()
                    .read(true)
                    .write(true)
                    .create(true)
                    .truncate(false)
                    .open(&path)
                    .map_err(|e| Error::io(&path, e))?;
                let mut holder = String::new();
                file.read_to_string(&mut holder)
                    .map_err(|e| Error::io(&path, e))?;
                let holder = holder.trim().to_string();
                match file.try_lock() {
                    Ok(()) => {
                        let me = std::process::id().to_string();
                        if !holder.is_empty() && holder != me {
                            st.notes.push(format!(
                                "run {} replicate {}: taken over from process {holder}, which \
                                 ended before finishing it",
                                key.0, key.1
                            ));
                        }
                        file.set_len(0)
                            .and_then(|_| file.seek(SeekFrom::Start(0)))
                            .and_then(|_| file.write_all(me.as_bytes()))
                            .and_then(|_| file.flush())
                            .map_err(|e| Error::io(&path, e))?;
                        st.held.insert(key, file);
                        return Ok((Next::Run(i), finished));
                    }
                    Err(TryLockError::WouldBlock) => {
                        busy.get_or_insert_with(|| {
                            format!("run {} replicate {} in process {holder}", key.0, key.1)
                        });
                    }
                    Err(TryLockError::Error(e)) => return Err(Error::io(&path, e)),
                }
            }
            Ok((busy.map_or(Next::Done, Next::Wait), finished))
        })
    }

    /// Rewrite the CSV and its timings with a finished run added (rows in plan order) and drop
    /// its claim.
    fn finish(&self, rec: &Record) -> Result<()> {
        self.locked(|st| {
            let mut recs = self.read(st)?;
            recs.push(rec.clone());
            write_files(self.csv_path, &self.head, &recs)?;
            self.unclaim(st, (rec.run, rec.replicate));
            Ok(())
        })
    }

    /// Drop the claim of a run that did not finish: another worker or process may take it.
    fn release(&self, key: (u32, u32)) -> Result<()> {
        self.locked(|st| {
            self.unclaim(st, key);
            Ok(())
        })
    }

    /// Remove a claim file (locked) and unlock it.
    fn unclaim(&self, st: &mut SharedState, key: (u32, u32)) {
        if let Some(file) = st.held.remove(&key) {
            let _ = std::fs::remove_file(self.claim_path(key));
            drop(file);
        }
    }
}

impl Drop for Shared<'_> {
    /// A call ending in an error drops the claims it still holds.
    fn drop(&mut self) {
        let keys: Vec<(u32, u32)> = self
            .state
            .get_mut()
            .map(|st| st.held.keys().copied().collect())
            .unwrap_or_default();
        if !keys.is_empty() {
            let _ = self.locked(|st| {
                keys.iter().for_each(|k| self.unclaim(st, *k));
                Ok(())
            });
        }
    }
}

/// [`run_campaign`] for the runs `run_now` of a campaign whose planned points are `points`
/// (a sequential stage such as a path, evaluated a few points at a time): the CSV is checked
/// against every planned point, only the runs of `run_now` are run, and `complete` says
/// whether those are finished.
pub fn run_campaign_part<F>(
    points: &[Point],
    run_now: &[u32],
    config: &CampaignConfig,
    csv_path: &Path,
    f: F,
) -> Result<CampaignOutcome>
where
    F: Fn(&Point, u32, u64) -> Result<Response> + Sync,
{
    let names = check_points(points)?;
    let planned = points;
    if let Some(r) = run_now
        .iter()
        .find(|r| !planned.iter().any(|p| p.run == **r))
    {
        return Err(Error::invalid(format!(
            "campaign: run {r} is not a planned point"
        )));
    }
    let points: Vec<&Point> = points.iter().filter(|p| run_now.contains(&p.run)).collect();
    if config.responses.is_empty() {
        return Err(Error::invalid("campaign: no response names"));
    }
    crate::error::check_range("threads", config.threads as f64, 1.0, 1024.0, true, true)?;
    let head = header(&names, &config.responses);
    let by_run: BTreeMap<u32, &Point> = planned.iter().map(|p| (p.run, p)).collect();
    if let Some(dir) = csv_path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    let shared = Shared::open(csv_path, by_run, head, config)?;
    let todo: Vec<(&Point, u32)> = points
        .iter()
        .copied()
        .flat_map(|p| (0..config.replicates).map(move |r| (p, r)))
        .collect();
    // the first look checks the file (another campaign's is refused) and writes its header
    let before = shared.locked(|st| shared.read(st))?;
    let done: BTreeSet<(u32, u32)> = before.iter().map(|r| (r.run, r.replicate)).collect();
    let left = todo
        .iter()
        .filter(|(p, r)| !done.contains(&(p.run, *r)))
        .count();
    let bar = progress_bar(config, todo.len(), todo.len() - left);
    let failures = Mutex::new(Vec::<String>::new());
    let halt = AtomicBool::new(false);
    let ran = AtomicUsize::new(0);
    let stopped = || {
        halt.load(Ordering::SeqCst)
            || config
                .stop
                .as_ref()
                .is_some_and(|s| s.load(Ordering::SeqCst))
    };
    // each worker claims its next run (waiting while the only runs left are in flight in
    // other processes), then runs it in one pool shared by every worker's runs (a Table 9
    // study took 28:26 so against 34:32 with a pool per worker); none is claimed after a stop
    let next = || -> Option<Result<usize>> {
        loop {
            if stopped() {
                return None;
            }
            match shared.next(&todo) {
                Ok((Next::Run(i), finished)) => {
                    bar.set_position(finished as u64);
                    return Some(Ok(i));
                }
                Ok((Next::Wait(what), finished)) => {
                    bar.set_position(finished as u64);
                    bar.set_message(format!("waiting for {what}"));
                    std::thread::sleep(WAIT_FOR_OTHERS);
                }
                Ok((Next::Done, _)) => return None,
                Err(e) => {
                    halt.store(true, Ordering::SeqCst);
                    return Some(Err(e));
                }
            }
        }
    };
    let workers = config.threads.clamp(1, left.max(1));
    let io_results = pull_runs(workers, next, |job: Result<usize>| -> Result<()> {
        let (point, replicate) = todo[job?];
        let seed = run_seed(config.seed, point.run, replicate);
        let t0 = Instant::now();
        let out =
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(point, replicate, seed)));
        let result = match out {
            Ok(Ok(resp)) => order_responses(&resp, &config.responses),
            Ok(Err(e)) => Err(e),
            Err(p) => Err(Error::invalid(format!("panicked: {}", panic_message(&p)))),
        };
        match result {
            Ok(responses) => {
                let rec = Record {
                    run: point.run,
                    replicate,
                    seed,
                    factors: point.factors.iter().map(|p| p.1).collect(),
                    responses,
                    wall_time_s: t0.elapsed().as_secs_f64(),
                };
                shared
                    .finish(&rec)
                    .inspect_err(|_| halt.store(true, Ordering::SeqCst))?;
                ran.fetch_add(1, Ordering::SeqCst);
                bar.inc(1);
                bar.set_message(format!("run {} rep {}", point.run, replicate));
            }
            Err(e) => {
                shared.release((point.run, replicate))?;
                failures
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .push(format!("run {} replicate {replicate}: {e}", point.run));
                if !config.keep_going {
                    halt.store(true, Ordering::SeqCst);
                }
            }
        }
        Ok(())
    })?;
    bar.finish_and_clear();
    io_results.into_iter().collect::<Result<Vec<()>>>()?;
    // every finished run, this call's and the other processes'; the claims folder goes once
    // no run is in flight
    let mut records = shared.locked(|st| {
        let r = shared.read(st)?;
        let _ = std::fs::remove_dir(&shared.claims);
        Ok(r)
    })?;
    let notes = std::mem::take(&mut shared.state.lock().unwrap_or_else(|e| e.into_inner()).notes);
    drop(shared);
    records.sort_by_key(|r| (r.run, r.replicate));
    let failures = failures.into_inner().unwrap_or_else(|e| e.into_inner());
    let ran = ran.into_inner();
    let resumed = records.len() - ran;
    if !failures.is_empty() {
        return Err(Error::invalid(format!(
            "campaign stopped: {}; {} runs are finished and saved in {}: run again to resume",
            failures.join("; "),
            records.len(),
            csv_path.display()
        )));
    }
    let finished: BTreeSet<(u32, u32)> = records.iter().map(|r| (r.run, r.replicate)).collect();
    let complete = points
        .iter()
        .all(|p| (0..config.replicates).all(|r| finished.contains(&(p.run, r))));
    Ok(CampaignOutcome {
        records,
        resumed,
        ran,
        complete,
        notes,
    })
}

/// The responses in the campaign's order; error when one is missing or extra.
fn order_responses(resp: &Response, names: &[String]) -> Result<Vec<f64>> {
    if resp.len() != names.len() {
        return Err(Error::invalid(format!(
            "responses {:?} returned, expected {names:?}",
            resp.keys().collect::<Vec<_>>()
        )));
    }
    names
        .iter()
        .map(|n| {
            resp.get(n)
                .copied()
                .ok_or_else(|| Error::invalid(format!("response \"{n}\" not returned")))
        })
        .collect()
}

fn panic_message(p: &Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points() -> Vec<Point> {
        (1..=5)
            .map(|r| Point::new(r, vec![("E".into(), 0.1 * r as f64), ("G".into(), 0.47)]))
            .collect()
    }

    fn config(threads: usize) -> CampaignConfig {
        CampaignConfig {
            replicates: 3,
            seed: 42,
            threads,
            responses: vec!["angle_deg".into(), "mass".into()],
            progress: false,
            ..Default::default()
        }
    }

    /// A deterministic "simulation": depends only on the point and the seed.
    fn sim(p: &Point, _rep: u32, seed: u64) -> Result<Response> {
        let noise = (seed % 10_000) as f64 / 10_000.0;
        Ok(Response::from([
            (
                "angle_deg".to_string(),
                20.0 + 10.0 * p.get("E").unwrap() + noise,
            ),
            ("mass".to_string(), 1.0 / 3.0 + seed as f64 * 1e-20),
        ]))
    }

    fn tmp(name: &str) -> std::path::PathBuf {
        let d =
            std::env::temp_dir().join(format!("clumpdem-campaign-{}-{name}", std::process::id()));
        std::fs::remove_dir_all(&d).ok();
        std::fs::create_dir_all(&d).unwrap();
        d.join("runs.csv")
    }

    fn strip_time(r: &[Record]) -> Vec<Record> {
        r.iter()
            .map(|r| Record {
                wall_time_s: 0.0,
                ..r.clone()
            })
            .collect()
    }

    /// Pairs in the CSV file, in file order.
    fn pairs_in_file(p: &Path) -> Vec<(u32, u32)> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| {
                let c: Vec<&str> = l.split(',').collect();
                (c[0].parse().unwrap(), c[1].parse().unwrap())
            })
            .collect()
    }

    fn assert_each_once(p: &Path) {
        let mut v = pairs_in_file(p);
        v.sort();
        let want: Vec<(u32, u32)> = (1..=5).flat_map(|r| (0..3).map(move |k| (r, k))).collect();
        assert_eq!(v, want);
    }

    #[test]
    fn failure_then_resume_equals_uninterrupted() {
        let ref_path = tmp("ref");
        let reference = run_campaign(&points(), &config(2), &ref_path, sim).unwrap();
        assert!(reference.complete && reference.ran == 15);
        let path = tmp("fail");
        let count = AtomicUsize::new(0);
        let flaky = |p: &Point, r: u32, s: u64| {
            if count.fetch_add(1, Ordering::SeqCst) >= 6 {
                return Err(Error::invalid("engine blew up"));
            }
            sim(p, r, s)
        };
        let e = run_campaign(&points(), &config(2), &path, flaky)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("engine blew up") && e.contains("run again to resume"),
            "{e}"
        );
        let saved = pairs_in_file(&path).len();
        assert!((6..=7).contains(&saved), "{saved}");
        let resumed = run_campaign(&points(), &config(2), &path, sim).unwrap();
        assert_eq!(resumed.resumed, saved);
        assert_eq!(resumed.ran, 15 - saved);
        assert_each_once(&path);
        assert_eq!(strip_time(&resumed.records), strip_time(&reference.records));
        // the same bytes, rows in plan order; the wall times beside them, same rows
        assert_eq!(
            std::fs::read(&path).unwrap(),
            std::fs::read(&ref_path).unwrap()
        );
        assert_eq!(pairs_in_file(&path), pairs_in_file(&timings_path(&path)));
        assert!(timings_path(&path).ends_with("runs.timings.csv"));
        // a third call has nothing to do
        let again = run_campaign(&points(), &config(1), &path, |_, _, _| {
            panic!("must not run")
        })
        .unwrap();
        assert_eq!((again.ran, again.resumed), (0, 15));
    }

    #[test]
    fn panic_and_stop_flag_then_resume() {
        let reference = run_campaign(&points(), &config(1), &tmp("ref1"), sim).unwrap();
        let path = tmp("panic");
        let count = AtomicUsize::new(0);
        let panicky = |p: &Point, r: u32, s: u64| {
            if count.fetch_add(1, Ordering::SeqCst) == 4 {
                panic!("solver exploded");
            }
            sim(p, r, s)
        };
        // one thread: another would go on with new runs while the panic hook prints
        let e = run_campaign(&points(), &config(1), &path, panicky)
            .unwrap_err()
            .to_string();
        assert!(e.contains("panicked: solver exploded"), "{e}");
        assert_eq!(pairs_in_file(&path).len(), 4);
        let stop = Arc::new(AtomicBool::new(false));
        let cfg = CampaignConfig {
            stop: Some(stop.clone()),
            ..config(2)
        };
        let n = AtomicUsize::new(0);
        let stopping = |p: &Point, r: u32, s: u64| {
            if n.fetch_add(1, Ordering::SeqCst) == 2 {
                stop.store(true, Ordering::SeqCst);
            }
            sim(p, r, s)
        };
        let part = run_campaign(&points(), &cfg, &path, stopping).unwrap();
        assert!(
            !part.complete && part.ran >= 3,
            "{:?}",
            (part.complete, part.ran, part.resumed)
        );
        let full = run_campaign(&points(), &config(2), &path, sim).unwrap();
        assert!(full.complete);
        assert_each_once(&path);
        assert_eq!(strip_time(&full.records), strip_time(&reference.records));
    }

    #[test]
    fn truncated_last_line_is_cut_and_rerun() {
        let path = tmp("trunc");
        let cfg = CampaignConfig {
            replicates: 1,
            ..config(1)
        };
        let first = run_campaign(&points()[..2], &cfg, &path, sim).unwrap();
        assert_eq!(first.ran, 2);
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .unwrap();
        f.write_all(b"3,0,123456,0.30000000000000004,0.4").unwrap();
        drop(f);
        let out = run_campaign(&points(), &cfg, &path, sim).unwrap();
        assert!(
            out.notes[0].contains("truncated last line"),
            "{:?}",
            out.notes
        );
        assert_eq!((out.resumed, out.ran), (2, 3));
        let mut v = pairs_in_file(&path);
        v.sort();
        assert_eq!(v, (1..=5).map(|r| (r, 0)).collect::<Vec<_>>());
    }

    #[test]
    fn foreign_files_are_refused() {
        let path = tmp("foreign");
        std::fs::write(&path, "run,replicate,seed,E,angle_deg,wall_time_s\n").unwrap();
        let e = run_campaign(&points(), &config(1), &path, sim)
            .unwrap_err()
            .to_string();
        assert!(e.contains("another campaign"), "{e}");
        let path = tmp("otherseed");
        run_campaign(&points()[..1], &config(1), &path, sim).unwrap();
        let cfg = CampaignConfig {
            seed: 7,
            ..config(1)
        };
        let e = run_campaign(&points()[..1], &cfg, &path, sim)
            .unwrap_err()
            .to_string();
        assert!(e.contains("not this campaign's"), "{e}");
    }

    #[test]
    fn seeds_do_not_depend_on_order() {
        assert_eq!(run_seed(1, 2, 3), run_seed(1, 2, 3));
        assert_ne!(run_seed(1, 2, 3), run_seed(1, 3, 2));
        assert_ne!(run_seed(1, 2, 3), run_seed(2, 2, 3));
        let mut pts = points();
        let a = run_campaign(&pts, &config(2), &tmp("o1"), sim).unwrap();
        pts.reverse();
        let b = run_campaign(&pts, &config(1), &tmp("o2"), sim).unwrap();
        assert_eq!(strip_time(&a.records), strip_time(&b.records));
        let s = a.summary(&config(1).responses, "angle_deg").unwrap();
        assert_eq!(s[&3].2, 3);
        assert!((s[&3].0 - 23.0).abs() < 1.0);
    }

    /// A little slower than `sim`, so that two campaigns on one file interleave.
    fn slow_sim(p: &Point, rep: u32, seed: u64) -> Result<Response> {
        std::thread::sleep(Duration::from_millis(4));
        sim(p, rep, seed)
    }

    #[test]
    fn two_campaigns_on_one_file_share_the_runs() {
        let ref_path = tmp("share-ref");
        let reference = run_campaign(&points(), &config(1), &ref_path, sim).unwrap();
        let path = tmp("share");
        let (a, b) = std::thread::scope(|s| {
            let a = s.spawn(|| run_campaign(&points(), &config(2), &path, slow_sim));
            let b = s.spawn(|| run_campaign(&points(), &config(2), &path, slow_sim));
            (a.join().unwrap().unwrap(), b.join().unwrap().unwrap())
        });
        assert_each_once(&path);
        assert!(a.complete && b.complete);
        assert_eq!(a.ran + b.ran, 15, "{} + {}", a.ran, b.ran);
        assert_eq!((a.resumed, b.resumed), (15 - a.ran, 15 - b.ran));
        assert_eq!(strip_time(&a.records), strip_time(&reference.records));
        assert_eq!(strip_time(&b.records), strip_time(&reference.records));
        assert_eq!(
            std::fs::read(&path).unwrap(),
            std::fs::read(&ref_path).unwrap()
        );
        // the claims folder is gone, the lock file stays (it is never in the way)
        assert!(!sibling(&path, ".claims").exists());
        assert!(sibling(&path, ".lock").exists());
    }

    #[test]
    fn the_claim_of_an_ended_process_is_taken_over() {
        let path = tmp("stale");
        let claims = sibling(&path, ".claims");
        std::fs::create_dir_all(&claims).unwrap();
        // what a process killed while running run 2 replicate 1 leaves: its pid, no lock
        std::fs::write(claims.join("run-2-rep-1"), "4000001").unwrap();
        let out = run_campaign(&points(), &config(2), &path, sim).unwrap();
        assert!(out.complete && out.ran == 15);
        assert_eq!(
            out.notes,
            vec![
                "run 2 replicate 1: taken over from process 4000001, which ended before \
                 finishing it"
                    .to_string()
            ]
        );
        assert_each_once(&path);
        assert!(!claims.exists());
    }

    #[test]
    fn a_run_in_flight_elsewhere_is_waited_for_not_repeated() {
        let path = tmp("inflight");
        let cfg = config(2);
        let claims = sibling(&path, ".claims");
        std::fs::create_dir_all(&claims).unwrap();
        // another "process" holds run 3 replicate 2 (its own open file, locked)
        let held = File::create(claims.join("run-3-rep-2")).unwrap();
        held.lock().unwrap();
        std::fs::write(claims.join("run-3-rep-2"), "4000002").unwrap();
        std::thread::scope(|s| {
            let campaign = s.spawn(|| {
                run_campaign(&points(), &cfg, &path, |p, r, seed| {
                    assert!((p.run, r) != (3, 2), "a claimed run was run again");
                    sim(p, r, seed)
                })
            });
            // the other 14 runs get done; the campaign then waits for the claimed one
            while std::fs::read_to_string(&path).map_or(0, |t| t.lines().count()) < 15 {
                std::thread::sleep(Duration::from_millis(5));
            }
            std::thread::sleep(Duration::from_millis(50));
            assert!(!campaign.is_finished(), "returned with a run in flight");
            // the holder finishes its run the way a campaign does: locked, row, claim gone
            let lock = File::open(sibling(&path, ".lock")).unwrap();
            lock.lock().unwrap();
            let p3 = &points()[2];
            let seed = run_seed(cfg.seed, 3, 2);
            let resp = order_responses(&sim(p3, 2, seed).unwrap(), &cfg.responses).unwrap();
            let rec = Record {
                run: 3,
                replicate: 2,
                seed,
                factors: p3.factors.iter().map(|f| f.1).collect(),
                responses: resp,
                // a row appended without a timings line counts 0 s
                wall_time_s: 0.0,
            };
            let mut csv = OpenOptions::new().append(true).open(&path).unwrap();
            csv.write_all(record_line(&rec).as_bytes()).unwrap();
            std::fs::remove_file(claims.join("run-3-rep-2")).unwrap();
            drop(held);
            lock.unlock().unwrap();
            let out = campaign.join().unwrap().unwrap();
            assert!(out.complete);
            assert_eq!((out.ran, out.resumed), (14, 1));
            assert!(out.records.contains(&rec));
        });
        assert_each_once(&path);
    }
}
