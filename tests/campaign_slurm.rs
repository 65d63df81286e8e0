//! Campaigns on a real Slurm cluster (`.ci/slurm start` makes one on this machine; without
//! `sbatch` and a node that answers, the tests say so and pass without running):
//! - a sphere-count study on the smoke piles (4 runs) through `campaign slurm --submit`: one
//!   array task is cancelled mid-run with `scancel`; Slurm shows the other tasks completed; the
//!   same command submits only the missing run; the merged data files equal the local study's
//!   byte for byte, each run once;
//! - the calibration chain (the `--demo` response) submitted once: each stage's dependent job
//!   merges, plans the next stage and submits it, and the result is the local one.

#[path = "common/campaign.rs"]
mod helpers;
use helpers::{
    assert_same_bytes, clumpdem, fresh, json_without, local_and_planned, markdown_without,
    stage_files, totals, DEMO_REPORT, SMOKE, STUDY_FILES,
};
use std::path::Path;
use std::process::Command;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The cluster has 2 CPUs: one test at a time.
static CLUSTER: Mutex<()> = Mutex::new(());

/// Whether a Slurm cluster answers here; prints why not.
fn cluster_up() -> bool {
    let ok = Command::new("sinfo")
        .args(["-h", "-o", "%t"])
        .output()
        .map(|o| {
            o.status.success()
                && String::from_utf8_lossy(&o.stdout)
                    .lines()
                    .any(|l| ["idle", "mix", "alloc"].contains(&l.trim()))
        })
        .unwrap_or(false);
    if !ok {
        eprintln!(
            "skipped: no Slurm cluster here (sbatch/sinfo absent or no node up); \
             `sudo .ci/slurm start` makes one"
        );
    }
    ok
}

/// A Slurm command's stdout.
fn slurm(cmd: &str, args: &[&str]) -> String {
    let o = Command::new(cmd).args(args).output().unwrap();
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The job ids in `submitted array job A (...) and merge/next job B`.
fn job_ids(out: &str) -> (String, String) {
    let after = |key: &str| {
        out.split(key)
            .nth(1)
            .and_then(|s| s.split_whitespace().next())
            .unwrap_or_else(|| panic!("no `{key}` in {out}"))
            .to_string()
    };
    (after("array job "), after("next job "))
}

/// Wait until no job of the campaign (its arrays and their merge/next jobs) is queued or
/// running.
fn wait_for_queue(name: &str, limit: Duration) {
    let t0 = Instant::now();
    let names = format!("{name},{name}-next");
    while !slurm("squeue", &["-h", "-n", &names, "-o", "%i"])
        .trim()
        .is_empty()
    {
        assert!(
            t0.elapsed() < limit,
            "jobs {name} still queued after {limit:?}"
        );
        std::thread::sleep(Duration::from_millis(300));
    }
}

/// `JobState` of each task of array job `id`, by task id (`scontrol show job`).
fn task_states(id: &str) -> Vec<(String, String)> {
    let text = slurm("scontrol", &["show", "job", id]);
    let mut out = vec![];
    let mut task = String::new();
    for word in text.split_whitespace() {
        if let Some(t) = word.strip_prefix("ArrayTaskId=") {
            task = t.to_string();
        }
        if let Some(s) = word.strip_prefix("JobState=") {
            out.push((task.clone(), s.to_string()));
        }
    }
    out.sort();
    out
}

/// Submit the runs left of the campaign in `dir`, two at a time, one CPU each.
fn submit(dir: &Path) -> (String, String) {
    let d = dir.to_str().unwrap();
    let out = clumpdem(&[
        "campaign",
        "slurm",
        d,
        "--submit",
        "--cpus-per-task",
        "1",
        "--max-parallel",
        "2",
        "--time",
        "00:10:00",
    ]);
    job_ids(&out)
}

#[test]
fn a_study_on_slurm_survives_a_cancelled_task_and_equals_the_local_run() {
    let _one = CLUSTER.lock().unwrap_or_else(|e| e.into_inner());
    if !cluster_up() {
        return;
    }
    let root = fresh("slurm-study");
    let study = ["--config", SMOKE, "--counts", "3,5", "--replicates", "2"];
    let (local, dist, _) = local_and_planned(&root, "sphere-study", &study);
    let d = dist.to_str().unwrap();
    let (array, _next) = submit(&dist);
    // cancel the first task seen running, early in its run (a run takes seconds)
    let t0 = Instant::now();
    let killed = loop {
        let running = slurm("squeue", &["-h", "-j", &array, "-t", "R", "-o", "%i"]);
        if let Some(task) = running.lines().next() {
            let task = task.trim().to_string();
            assert!(Command::new("scancel")
                .arg(&task)
                .status()
                .unwrap()
                .success());
            break task;
        }
        assert!(t0.elapsed() < Duration::from_secs(120), "no task ran");
        std::thread::sleep(Duration::from_millis(100));
    };
    let name = "clumpdem-dist"; // the job name: `clumpdem-<folder name>`
    wait_for_queue(name, Duration::from_secs(300));
    let killed_index = killed.rsplit('_').next().unwrap().to_string();
    let states = task_states(&array);
    assert_eq!(states.len(), 4, "{states:?}");
    for (task, state) in &states {
        let want = if *task == killed_index {
            "CANCELLED"
        } else {
            "COMPLETED"
        };
        assert_eq!(state, want, "task {task}: {states:?}");
    }
    let status = clumpdem(&["campaign", "status", d]);
    assert_eq!(totals(&status), [3, 0, 0, 1], "{status}");
    // the same command again submits the missing run only
    let (again, _) = submit(&dist);
    wait_for_queue(name, Duration::from_secs(300));
    assert_eq!(
        task_states(&again),
        vec![(killed_index.clone(), "COMPLETED".to_string())]
    );
    assert_eq!(totals(&clumpdem(&["campaign", "status", d])), [4, 0, 0, 0]);
    // the dependent job merged: every run once, the local values bit for bit
    let merged = std::fs::read_to_string(dist.join("runs.csv")).unwrap();
    assert_eq!(merged.lines().count(), 5, "{merged}");
    assert_same_bytes(&dist, &local, &STUDY_FILES);
    let md = |d: &Path| markdown_without(&d.join("sphere_study.md"), "wall time per run (s)");
    assert_eq!(md(&dist), md(&local));
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn a_calibration_chain_on_slurm_submits_its_stages_itself() {
    let _one = CLUSTER.lock().unwrap_or_else(|e| e.into_inner());
    if !cluster_up() {
        return;
    }
    let root = fresh("slurm-chain");
    let chain = ["--demo", "--quiet", "--bootstrap-draws", "200"];
    let (local, dist, _) = local_and_planned(&root, "calibrate", &chain);
    let d = dist.to_str().unwrap();
    submit(&dist);
    // five arrays, each followed by its merge/next job, which submits the next
    let t0 = Instant::now();
    while !dist.join("calibration.json").exists() {
        assert!(
            t0.elapsed() < Duration::from_secs(900),
            "the chain did not finish: {}",
            clumpdem(&["campaign", "status", d])
        );
        std::thread::sleep(Duration::from_secs(1));
    }
    wait_for_queue("clumpdem-dist", Duration::from_secs(60));
    assert_eq!(
        totals(&clumpdem(&["campaign", "status", d])),
        [105, 0, 0, 0]
    );
    assert_same_bytes(&dist, &local, &stage_files());
    assert_same_bytes(&dist, &local, &DEMO_REPORT);
    let json = |d: &Path| json_without(&d.join("calibration.json"), &["run_time_s", "wall_time_s"]);
    assert_eq!(json(&dist), json(&local));
    std::fs::remove_dir_all(&root).ok();
}
