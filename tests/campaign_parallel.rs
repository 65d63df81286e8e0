//! Campaigns run one run per process through `clumpdem campaign list | xargs -P 2`, merged:
//! the calibration chain (the `--demo` analytic response: 105 runs over five stages planned one
//! after another by `campaign next`) and a sphere-count study on the smoke piles (two runs, one
//! of them killed mid-run first) give the local command's rows, bit for bit, and its report.

#[path = "common/campaign.rs"]
mod helpers;
use helpers::{clumpdem, fresh, rows_without, sh, totals, BIN, SMOKE};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Run every run left through `list | xargs -P 2`, then `next`, until nothing new is planned;
/// returns how many rounds it took.
fn run_all_with_xargs(dir: &Path) -> usize {
    for round in 1..=20 {
        sh(&format!(
            "{BIN} campaign list {} | xargs -P 2 -I CMD sh -c 'CMD > /dev/null'",
            dir.display()
        ));
        let out = clumpdem(&["campaign", "next", dir.to_str().unwrap()]);
        if !out.contains("planned stage") {
            return round;
        }
    }
    panic!("the campaign did not finish in 20 rounds");
}

/// The stage files of a calibration.
const STAGES: [&str; 4] = [
    "plackett_burman",
    "steepest_ascent",
    "box_behnken",
    "verification",
];

#[test]
fn a_calibration_chain_through_xargs_gives_the_local_result() {
    let root = fresh("campaign-xargs-chain");
    let (local, dist) = (root.join("local"), root.join("dist"));
    clumpdem(&[
        "calibrate",
        "--demo",
        "--quiet",
        "--out",
        local.to_str().unwrap(),
    ]);
    let planned = clumpdem(&[
        "campaign",
        "plan",
        "calibrate",
        "--demo",
        "--quiet",
        "--out",
        dist.to_str().unwrap(),
    ]);
    assert!(
        planned.contains("planned stage plackett_burman: runs 0-35"),
        "{planned}"
    );
    // screening, two pairs of path points, the design, the verification
    assert_eq!(run_all_with_xargs(&dist), 5);
    let status = clumpdem(&["campaign", "status", dist.to_str().unwrap()]);
    assert_eq!(totals(&status), [105, 0, 0, 0], "{status}");
    for s in STAGES {
        let f = format!("{s}.csv");
        assert_eq!(
            rows_without(&dist.join(&f), &["wall_time_s"]),
            rows_without(&local.join(&f), &["wall_time_s"]),
            "{f}"
        );
    }
    let json = |d: &Path| {
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("calibration.json")).unwrap())
                .unwrap();
        for k in ["run_time_s", "wall_time_s"] {
            v.as_object_mut().unwrap().remove(k);
        }
        v
    };
    assert_eq!(json(&dist), json(&local));
    // the demo's report holds no timing: the same file
    assert_eq!(
        std::fs::read_to_string(dist.join("report.md")).unwrap(),
        std::fs::read_to_string(local.join("report.md")).unwrap()
    );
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
    let (local, dist) = (root.join("local"), root.join("dist"));
    let study = ["--config", SMOKE, "--counts", "3,5", "--threads", "1"];
    clumpdem(
        &[
            &["sphere-study"][..],
            &study,
            &["--out", local.to_str().unwrap()],
        ]
        .concat(),
    );
    let d = dist.to_str().unwrap();
    clumpdem(
        &[
            &["campaign", "plan", "sphere-study"][..],
            &study,
            &["--out", d],
        ]
        .concat(),
    );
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
    let timing = ["wall_time_s", "run_wall_s"];
    assert_eq!(
        rows_without(&dist.join("runs.csv"), &timing),
        rows_without(&local.join("runs.csv"), &timing)
    );
    assert_eq!(
        rows_without(&dist.join("sphere_study.csv"), &["wall_time_s"]),
        rows_without(&local.join("sphere_study.csv"), &["wall_time_s"])
    );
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
        let rows = rows_without(p, &["wall_time_s"]);
        let mut l = rows.lines();
        let head = l.next().unwrap().to_string();
        let row = l.find(|r| r.starts_with("1,0,")).unwrap().to_string();
        (head, row)
    };
    assert_eq!(first(&dist.join("plackett_burman.csv")), first(&csv));
    std::fs::remove_dir_all(&root).ok();
}
