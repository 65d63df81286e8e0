//! Helpers of the campaign tests: the binary, fresh folders, a command run locally and planned
//! as a campaign, the data files compared as raw bytes and the reports without their timings.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// The clumpdem binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_clumpdem");

/// The smoke preset (100 seeds of the 5-sphere chain, a few seconds a pile).
pub const SMOKE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/presets/smoke_repose.toml"
);

/// A fresh folder for one test.
pub fn fresh(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("clumpdem-{name}-{}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Run the binary; panic with its output when it fails; return its stdout.
pub fn clumpdem(args: &[&str]) -> String {
    let out = Command::new(BIN).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "clumpdem {args:?} failed: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// A shell command's stdout; panics when it fails.
pub fn sh(script: &str) -> String {
    let out = Command::new("sh").arg("-c").arg(script).output().unwrap();
    assert!(
        out.status.success(),
        "sh -c {script:?} failed: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The stage files of a calibration, in the order the chain runs them.
pub const STAGES: [&str; 4] = [
    "plackett_burman",
    "steepest_ascent",
    "box_behnken",
    "verification",
];

/// The data CSVs of a calibration: one per stage.
pub fn stage_files() -> Vec<String> {
    STAGES.iter().map(|s| format!("{s}.csv")).collect()
}

/// The report and figures of the demo calibration (no timing in them).
pub const DEMO_REPORT: [&str; 7] = [
    "report.md",
    "pareto.svg",
    "path.svg",
    "verification.svg",
    "contour_E_G.svg",
    "contour_E_H.svg",
    "contour_G_H.svg",
];

/// The data CSVs of a sphere-count study.
pub const STUDY_FILES: [&str; 2] = ["runs.csv", "sphere_study.csv"];

/// `root/local` and `root/dist`: the command `cmd` with `args` run locally into the first, and
/// planned as a campaign (`campaign plan cmd args`) into the second; returns them and the
/// planning output.
pub fn local_and_planned(root: &Path, cmd: &str, args: &[&str]) -> (PathBuf, PathBuf, String) {
    let (local, dist) = (root.join("local"), root.join("dist"));
    let out = |d: &Path| ["--out".to_string(), d.display().to_string()];
    let run = |pre: &[&str], d: &Path| {
        let o = out(d);
        let all: Vec<&str> = pre
            .iter()
            .copied()
            .chain(args.iter().copied())
            .chain(o.iter().map(String::as_str))
            .collect();
        clumpdem(&all)
    };
    run(&[cmd], &local);
    let planned = run(&["campaign", "plan", cmd], &dist);
    (local, dist, planned)
}

/// Panic unless every file of `files` is in both folders with the same bytes.
pub fn assert_same_bytes(a: &Path, b: &Path, files: &[impl AsRef<str>]) {
    for f in files {
        let f = f.as_ref();
        let read = |d: &Path| {
            std::fs::read(d.join(f)).unwrap_or_else(|e| panic!("{}/{f}: {e}", d.display()))
        };
        let (x, y) = (read(a), read(b));
        assert!(
            x == y,
            "{f} differs:\n{}:\n{}\n{}:\n{}",
            a.display(),
            String::from_utf8_lossy(&x),
            b.display(),
            String::from_utf8_lossy(&y)
        );
    }
}

/// A JSON file without the top-level fields `drop` (its timings and counters).
pub fn json_without(path: &Path, drop: &[&str]) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let o = v.as_object_mut().unwrap();
    for k in drop {
        o.remove(*k);
    }
    v
}

/// A Markdown file with the cells of the table column headed `column` removed.
pub fn markdown_without(path: &Path, column: &str) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut at = None;
    let mut out = vec![];
    for line in text.lines() {
        let cells: Vec<&str> = line.split('|').collect();
        if let Some(i) = cells.iter().position(|c| c.trim() == column) {
            at = Some(i);
        }
        match at.filter(|i| line.starts_with('|') && *i < cells.len()) {
            Some(i) => {
                let kept: Vec<&str> = (0..cells.len())
                    .filter(|k| *k != i)
                    .map(|k| cells[k])
                    .collect();
                out.push(kept.join("|"));
            }
            None => out.push(line.to_string()),
        }
    }
    out.join("\n")
}

/// Run every run left of the campaign in `dir` through `list | xargs -P 2`, then `next`, until
/// nothing new is planned; returns how many rounds it took.
pub fn run_all_with_xargs(dir: &Path) -> usize {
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

/// The number in `total: done N, ...` of `campaign status`, per state.
pub fn totals(status: &str) -> [usize; 4] {
    let line = status
        .lines()
        .find(|l| l.starts_with("total:"))
        .unwrap_or_else(|| panic!("no total in {status}"));
    let n: Vec<usize> = line
        .split(|c: char| !c.is_ascii_digit())
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect();
    [n[0], n[1], n[2], n[3]]
}
