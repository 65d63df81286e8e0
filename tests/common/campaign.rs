//! Helpers of the campaign tests: the binary, fresh folders, and CSV rows compared without
//! their timing columns.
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

/// The text of a CSV with the columns named in `drop` removed and the rows sorted (the header
/// first): what two campaigns must agree on byte for byte whatever order and machine ran them.
pub fn rows_without(path: &Path, drop: &[&str]) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let keep: Vec<usize> = (0..head.len())
        .filter(|i| !drop.contains(&head[*i]))
        .collect();
    let pick = |l: &str| {
        let c: Vec<&str> = l.split(',').collect();
        keep.iter().map(|i| c[*i]).collect::<Vec<_>>().join(",")
    };
    let mut rows: Vec<String> = lines.map(pick).collect();
    rows.sort();
    std::iter::once(pick(&head.join(",")))
        .chain(rows)
        .collect::<Vec<_>>()
        .join("\n")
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
