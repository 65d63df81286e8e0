//! Campaigns run one run per process through `clumpdem campaign list | xargs -P 2`, merged:
//! the calibration chain (the `--demo` analytic response: 105 runs over five stages planned one
//! after another by `campaign next`) and a sphere-count study on the smoke piles (two runs, one
//! of them killed mid-run first) give the local command's data files byte for byte, and its
//! report but for the timings.

#[path = "common/campaign.rs"]
mod helpers;
use helpers::{
    assert_same_bytes, clumpdem, fresh, json_without, local_and_planned, markdown_without,
    run_all_with_xargs, stage_files, totals, BIN, DEMO_REPORT, SMOKE, STUDY_FILES,
};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn a_calibration_chain_through_xargs_gives_the_local_result() {
    let root = fresh("campaign-xargs-chain");
    let (local, dist, planned) = local_and_planned(&root, "calibrate", &["--demo", "--quiet"]);
    assert!(
        planned.contains("planned stage plackett_burman: runs 0-35"),
        "{planned}"
    );
    // screening, two pairs of path points, the design, the verification
    assert_eq!(run_all_with_xargs(&dist), 5);
    let status = clumpdem(&["campaign", "status", dist.to_str().unwrap()]);
    assert_eq!(totals(&status), [105, 0, 0, 0], "{status}");
    // the stage files byte for byte; the demo's report and figures hold no timing
    assert_same_bytes(&dist, &local, &stage_files());
    assert_same_bytes(&dist, &local, &DEMO_REPORT);
    let json = |d: &Path| json_without(&d.join("calibration.json"), &["run_time_s", "wall_time_s"]);
    assert_eq!(json(&dist), json(&local));
    // planning again adds nothing; another plan in the same folder is refused
    let again = clumpdem(&["campaign", "next", dist.to_str().unwrap()]);
    assert!(!again.contains("planned stage"), "{again}");
    let out = Command::new(BIN)
        .args(["campaign", "plan", "calibrate", "--demo", "--seed", "2"])
        .args(["--out", dist.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("other arguments"),
        "{err}"
    );
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn a_sphere_study_through_xargs_survives_a_killed_run() {
    let root = fresh("campaign-xargs-study");
    let study = ["--config", SMOKE, "--counts", "3,5", "--threads", "1"];
    let (local, dist, _) = local_and_planned(&root, "sphere-study", &study);
    let d = dist.to_str().unwrap();
    // run 0 killed mid-run: shown running while it runs, missing after, no result left
    let mut child = Command::new(BIN)
        .args(["campaign", "run-one", d, "0"])
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while totals(&clumpdem(&["campaign", "status", d]))[1] == 0 {
        assert!(t0.elapsed() < Duration::from_secs(30), "never running");
        std::thread::sleep(Duration::from_millis(50));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(totals(&clumpdem(&["campaign", "status", d])), [0, 0, 0, 2]);
    let list = clumpdem(&["campaign", "list", d]);
    assert_eq!(list.lines().count(), 2, "{list}");
    assert_eq!(run_all_with_xargs(&dist), 1);
    assert_eq!(totals(&clumpdem(&["campaign", "status", d])), [2, 0, 0, 0]);
    assert_eq!(clumpdem(&["campaign", "list", d]), "");
    assert_same_bytes(&dist, &local, &STUDY_FILES);
    let md = |d: &Path| markdown_without(&d.join("sphere_study.md"), "wall time per run (s)");
    assert_eq!(md(&dist), md(&local));
    // a run index outside the plan is refused with the planned range
    let out = Command::new(BIN)
        .args(["campaign", "run-one", d, "7"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("[0, 1]"), "{err}");
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn a_calibration_pile_run_alone_equals_the_local_campaigns() {
    let root = fresh("campaign-one-pile");
    let (local, dist) = (root.join("local"), root.join("dist"));
    let d = dist.to_str().unwrap();
    let chain = ["--config", SMOKE, "--threads", "1", "--quiet"];
    clumpdem(
        &[
            &["campaign", "plan", "calibrate"][..],
            &chain,
            &["--out", d],
        ]
        .concat(),
    );
    let ran = clumpdem(&["campaign", "run-one", d, "0"]);
    assert!(ran.contains("plackett_burman-run1-rep0"), "{ran}");
    clumpdem(&["campaign", "merge", d]);
    // the local chain's first pile (run 1, replicate 0), then stopped
    let mut child = Command::new(BIN)
        .args(["calibrate", "--out", local.to_str().unwrap()])
        .args(chain)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let csv = local.join("plackett_burman.csv");
    let t0 = Instant::now();
    while std::fs::read_to_string(&csv).map_or(0, |t| t.lines().count()) < 2 {
        assert!(t0.elapsed() < Duration::from_secs(120), "no local pile");
        std::thread::sleep(Duration::from_millis(50));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let first = |p: &Path| {
        let rows = std::fs::read_to_string(p).unwrap();
        let mut l = rows.lines();
        let head = l.next().unwrap().to_string();
        let row = l.find(|r| r.starts_with("1,0,")).unwrap().to_string();
        (head, row)
    };
    assert_eq!(first(&dist.join("plackett_burman.csv")), first(&csv));
    std::fs::remove_dir_all(&root).ok();
}
