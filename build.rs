//! Records the git commit of the build (`CLUMPDEM_GIT_COMMIT`, read by `clumpdem::config`):
//! `git rev-parse HEAD` when the crate is built from its own checkout, with `-dirty` when
//! tracked files differ from it; `unknown` otherwise (no git, or a packaged crate).

use std::path::Path;
use std::process::Command;

/// The trimmed standard output of `git args`, if git ran and succeeded.
fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    let text = String::from_utf8_lossy(&out.stdout).trim().to_string();
    (out.status.success() && !text.is_empty()).then_some(text)
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-changed=Cargo.toml");
    let manifest = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_default();
    let same = |top: &str| {
        let canon = |p: &str| Path::new(p).canonicalize().ok();
        canon(top).is_some() && canon(top) == canon(&manifest)
    };
    let commit = match git(&["rev-parse", "--show-toplevel"]) {
        Some(top) if same(&top) => git(&["rev-parse", "HEAD"]),
        _ => None,
    };
    let commit = match commit {
        Some(c) => {
            // the commit moves with HEAD, its branch and the index
            for p in ["HEAD", "index", "packed-refs"] {
                if let Some(f) = git(&["rev-parse", "--git-path", p]) {
                    println!("cargo:rerun-if-changed={f}");
                }
            }
            if let Some(r) = git(&["symbolic-ref", "-q", "HEAD"]) {
                if let Some(f) = git(&["rev-parse", "--git-path", &r]) {
                    println!("cargo:rerun-if-changed={f}");
                }
            }
            let dirty = git(&["status", "--porcelain", "--untracked-files=no"]).is_some();
            if dirty {
                format!("{c}-dirty")
            } else {
                c
            }
        }
        None => "unknown".to_string(),
    };
    println!("cargo:rustc-env=CLUMPDEM_GIT_COMMIT={commit}");
}
