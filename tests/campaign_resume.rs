//! Campaign folders through the binary, on a tiny study (80 seeds of the cheap chain clump in
//! the small cylinder, a few seconds a run): a `clumpdem sphere-study` killed with SIGKILL once a run is saved and
//! started again finishes with every run exactly once and the rows of an uninterrupted study
//! in another folder; two processes started together on one folder share its runs. The
//! calibration chain (`clumpdem calibrate --demo`) killed the same way resumes to the result
//! of an uninterrupted calibration.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::Duration;

/// The study: a small repose config (the quick test's cylinder and factory, chain seeds).
const CONFIG: &str = r#"
seeds = 80
vtk_interval = 0.0

[clump]
kind = "chain"
spheres = 5

[cylinder]
inner_diameter = 0.05
height = 0.15
lift_speed = 0.2
lift_height = 0.08

[factory_region]
kind = "cylinder"
base = [0.0, 0.0, 0.06]
radius = 0.015
height = 0.06

[measure]
surface_cell_m = 0.004
"#;

/// Sphere counts of the study (each a run) and replicates of each.
const COUNTS: &str = "3,4";
const REPLICATES: usize = 2;

/// A fresh folder for one study.
fn folder(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "clumpdem-campaign-bin-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The config file, written once per test into its own folder.
fn config_file(dir: &Path) -> PathBuf {
    let p = dir.join("study.toml");
    std::fs::write(&p, CONFIG).unwrap();
    p
}

/// `clumpdem sphere-study` on the tiny study into `out`.
fn study(config: &Path, out: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_clumpdem"));
    c.arg("sphere-study")
        .arg("--config")
        .arg(config)
        .args(["--counts", COUNTS, "--replicates", &REPLICATES.to_string()])
        .args(["--threads", "1", "--out"])
        .arg(out)
        .env("RAYON_NUM_THREADS", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

/// Wait for a study and require success.
fn finish(child: Child, what: &str) -> Output {
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{what}: {}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The rows of `runs.csv` keyed by (run, replicate) (the file holds no wall-clock column: its
/// wall times are in `runs.timings.csv`, one per row, in the same order); panics when a pair
/// appears twice.
fn rows(out: &Path) -> BTreeMap<(u32, u32), Vec<String>> {
    let text = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        head,
        [
            "run",
            "replicate",
            "seed",
            "spheres",
            "angle_deg",
            "steps",
            "time_step_s"
        ]
    );
    let mut rows = BTreeMap::new();
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.len(), head.len(), "{line}");
        let key = (cells[0].parse().unwrap(), cells[1].parse().unwrap());
        let kept = cells.iter().map(|c| c.to_string()).collect();
        assert!(rows.insert(key, kept).is_none(), "run {key:?} twice");
    }
    let timings = std::fs::read_to_string(out.join("runs.timings.csv")).unwrap();
    let keys: Vec<(u32, u32)> = timings
        .lines()
        .skip(1)
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            (c[0].parse().unwrap(), c[1].parse().unwrap())
        })
        .collect();
    assert_eq!(keys, rows.keys().copied().collect::<Vec<_>>(), "timings");
    rows
}

/// `sphere_study.csv` per sphere count: (spheres, angle, replicates); every count must have
/// all its replicates.
fn summary(out: &Path) -> Vec<(String, String, String)> {
    let text = std::fs::read_to_string(out.join("sphere_study.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (s, a, r) = (col("spheres"), col("angle_deg"), col("replicates"));
    let rows: Vec<(String, String, String)> = lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            (c[s].into(), c[a].into(), c[r].into())
        })
        .collect();
    let counts: Vec<&str> = COUNTS.split(',').collect();
    assert_eq!(
        rows.iter().map(|r| r.0.as_str()).collect::<Vec<_>>(),
        counts
    );
    assert!(
        rows.iter().all(|r| r.2 == REPLICATES.to_string()),
        "{rows:?}"
    );
    rows
}

/// Every (run, replicate) of the study.
fn all_pairs() -> Vec<(u32, u32)> {
    let runs = COUNTS.split(',').count() as u32;
    (0..runs)
        .flat_map(|r| (0..REPLICATES as u32).map(move |k| (r, k)))
        .collect()
}

/// Saved runs in `runs.csv` so far (complete lines after the header).
fn saved(out: &Path) -> usize {
    std::fs::read_to_string(out.join("runs.csv"))
        .map(|t| {
            t.split_inclusive('\n')
                .filter(|l| l.ends_with('\n'))
                .count()
        })
        .unwrap_or(0)
        .saturating_sub(1)
}

/// Killed with SIGKILL after its first saved run, then started again: every run once, the
/// same rows as the uninterrupted study; the summary has every count.
#[test]
fn killed_study_resumes_to_the_uninterrupted_result() {
    let base = folder("kill");
    let config = config_file(&base);
    let (whole, killed) = (base.join("whole"), base.join("killed"));
    let reference = study(&config, &whole).spawn().unwrap();
    let mut victim = study(&config, &killed).spawn().unwrap();
    while saved(&killed) < 1 {
        if let Some(status) = victim.try_wait().unwrap() {
            panic!("the study ended ({status}) before it could be killed");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    victim.kill().unwrap(); // SIGKILL
    victim.wait().unwrap();
    let before = saved(&killed);
    assert!(
        before < all_pairs().len(),
        "the study finished before the kill; make it longer"
    );
    let resumed = finish(study(&config, &killed).spawn().unwrap(), "resumed study");
    finish(reference, "uninterrupted study");
    let (got, want) = (rows(&killed), rows(&whole));
    assert_eq!(got.keys().copied().collect::<Vec<_>>(), all_pairs());
    assert_eq!(got, want, "{before} runs were saved before the kill");
    for f in ["runs.csv", "sphere_study.csv"] {
        let read = |d: &Path| std::fs::read(d.join(f)).unwrap();
        assert!(read(&killed) == read(&whole), "{f}: not the same bytes");
    }
    assert_eq!(summary(&killed), summary(&whole));
    assert!(String::from_utf8_lossy(&resumed.stdout).contains("wrote 2 rows"));
    let _ = std::fs::remove_dir_all(&base);
}

/// Two studies started together on one folder share its runs: both succeed, no run is done
/// twice, and the rows are those of a study alone.
#[test]
fn two_studies_on_one_folder_share_the_runs() {
    let base = folder("two");
    let config = config_file(&base);
    let (alone, shared) = (base.join("alone"), base.join("shared"));
    let reference = study(&config, &alone).spawn().unwrap();
    let a = study(&config, &shared).spawn().unwrap();
    let b = study(&config, &shared).spawn().unwrap();
    let (a, b) = (finish(a, "first study"), finish(b, "second study"));
    finish(reference, "study alone");
    let got = rows(&shared);
    assert_eq!(got.keys().copied().collect::<Vec<_>>(), all_pairs());
    assert_eq!(got, rows(&alone));
    assert_eq!(summary(&shared), summary(&alone));
    // both print the whole table: a header, a rule and a row per count with both replicates
    for out in [&a, &b] {
        let table = String::from_utf8_lossy(&out.stdout);
        assert_eq!(table.lines().filter(|l| l.starts_with('|')).count(), 2 + 2);
    }
    let _ = std::fs::remove_dir_all(&base);
}

/// The stage files of a calibration, in the order the chain runs them.
const STAGES: [&str; 4] = [
    "plackett_burman",
    "steepest_ascent",
    "box_behnken",
    "verification",
];

/// Runs of the demo chain: 12 x 3 screening, 4 x 3 ascent, 17 x 3 Box-Behnken, 6 verification.
const CALIBRATION_RUNS: usize = 36 + 12 + 51 + 6;

/// `clumpdem calibrate --demo` into `out`: the whole chain (screening, steepest ascent,
/// Box-Behnken, optimum, verification) with the analytic stand-in for the simulation, its runs
/// saved through the same per-stage campaign files as a simulated calibration.
fn calibrate_demo(out: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_clumpdem"));
    c.args(["calibrate", "--demo", "--quiet", "--threads", "1", "--out"])
        .arg(out)
        .env("RAYON_NUM_THREADS", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

/// The rows of one stage file keyed by (run, replicate), in file order (plan order: by run,
/// then replicate); panics when a pair appears twice. An absent file has no rows.
fn stage_rows(out: &Path, stage: &str) -> BTreeMap<(u32, u32), Vec<String>> {
    let Ok(text) = std::fs::read_to_string(out.join(format!("{stage}.csv"))) else {
        return BTreeMap::new();
    };
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(head[..3], ["run", "replicate", "seed"], "{stage}");
    assert!(!head.contains(&"wall_time_s"), "{stage}: {head:?}");
    let mut rows = BTreeMap::new();
    let mut last = None;
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.len(), head.len(), "{stage}: {line}");
        let key: (u32, u32) = (cells[0].parse().unwrap(), cells[1].parse().unwrap());
        assert!(last < Some(key), "{stage}: {key:?} out of plan order");
        last = Some(key);
        let kept = cells.iter().map(|c| c.to_string()).collect();
        assert!(
            rows.insert(key, kept).is_none(),
            "{stage}: run {key:?} twice"
        );
    }
    rows
}

/// Saved runs of all stages so far (complete lines after each header).
fn calibration_saved(out: &Path) -> usize {
    STAGES
        .iter()
        .map(|s| {
            std::fs::read_to_string(out.join(format!("{s}.csv")))
                .map(|t| {
                    t.split_inclusive('\n')
                        .filter(|l| l.ends_with('\n'))
                        .count()
                })
                .unwrap_or(0)
                .saturating_sub(1)
        })
        .sum()
}

/// calibration.json without its two timing fields (`run_time_s`, `wall_time_s`).
fn calibration_json(out: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out.join("calibration.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let o = v.as_object_mut().unwrap();
    for k in ["run_time_s", "wall_time_s"] {
        assert!(o.remove(k).is_some(), "{k}");
    }
    v
}

/// The calibration chain killed with SIGKILL in its screening stage (after 5 of its runs are
/// saved; the runs take milliseconds each, so the poll catches it there) and started again
/// with the same command: every stage file holds every run exactly once and the rows of an
/// uninterrupted calibration in another folder, and calibration.json (optimum, intervals,
/// verification) is the same but for its timings. The chain runs on `--demo`, the analytic
/// stand-in: a simulated calibration on its smallest size (`--quick`) takes many minutes, and
/// the demo writes its runs through the same campaign files and resume logic.
#[test]
fn killed_calibration_resumes_to_the_uninterrupted_result() {
    let base = folder("calibrate");
    let (whole, killed) = (base.join("whole"), base.join("killed"));
    let reference = calibrate_demo(&whole).spawn().unwrap();
    let mut victim = calibrate_demo(&killed).spawn().unwrap();
    while calibration_saved(&killed) < 5 {
        if let Some(status) = victim.try_wait().unwrap() {
            panic!("the calibration ended ({status}) before it could be killed");
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    victim.kill().unwrap(); // SIGKILL
    victim.wait().unwrap();
    let before = calibration_saved(&killed);
    assert!(
        before < CALIBRATION_RUNS && !killed.join("calibration.json").exists(),
        "the calibration finished its runs before the kill ({before} saved)"
    );
    finish(
        calibrate_demo(&killed).spawn().unwrap(),
        "resumed calibration",
    );
    finish(reference, "uninterrupted calibration");
    let mut total = 0;
    for stage in STAGES {
        let (got, want) = (stage_rows(&killed, stage), stage_rows(&whole, stage));
        assert!(!want.is_empty(), "{stage}");
        assert_eq!(
            got, want,
            "{stage}: {before} runs were saved before the kill"
        );
        total += got.len();
        let read = |d: &Path| std::fs::read(d.join(format!("{stage}.csv"))).unwrap();
        assert!(read(&killed) == read(&whole), "{stage}: not the same bytes");
    }
    assert_eq!(total, CALIBRATION_RUNS);
    assert_eq!(calibration_json(&killed), calibration_json(&whole));
    assert_eq!(calibration_json(&whole)["runs"], CALIBRATION_RUNS);
    let _ = std::fs::remove_dir_all(&base);
}
