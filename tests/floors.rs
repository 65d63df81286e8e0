//! The floor map of `src/lib.rs` is true: every library module uses (`crate::...`) only the
//! modules of the floors below its own, outside its test module. Read from the source files with
//! std only; the floors are the numbered list of lib.rs's module documentation.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Items of the crate root that every floor may name (`crate::Vec3`, `crate::Error`, ...).
const ROOT_ITEMS: [&str; 3] = ["Vec3", "Error", "Result"];

/// The floors stated in lib.rs: module name -> floor number (1 = bottom).
fn stated_floors(lib: &str) -> BTreeMap<String, usize> {
    let mut floors = BTreeMap::new();
    for line in lib.lines().filter_map(|l| l.strip_prefix("//! ")) {
        let Some((number, rest)) = line.split_once(". ") else {
            continue;
        };
        let Ok(floor) = number.trim().parse::<usize>() else {
            continue;
        };
        let names = rest.split(':').next().unwrap_or("");
        for name in names.split(',').map(|n| n.trim().trim_matches('`')) {
            floors.insert(name.to_string(), floor);
        }
    }
    floors
}

/// The modules lib.rs declares (`pub mod name;`).
fn declared_modules(lib: &str) -> Vec<String> {
    lib.lines()
        .filter_map(|l| l.trim().strip_prefix("pub mod "))
        .map(|m| m.trim_end_matches(';').to_string())
        .collect()
}

/// The code of a source file without its test module (test modules close their files) and
/// without comments.
fn code_of(text: &str) -> String {
    let end = text.find("#[cfg(test)]").unwrap_or(text.len());
    text[..end]
        .lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .map(|l| l.split(" // ").next().unwrap_or(l))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The leading identifier of `s`.
fn ident(s: &str) -> &str {
    let end = s
        .find(|c: char| !(c.is_alphanumeric() || c == '_'))
        .unwrap_or(s.len());
    &s[..end]
}

/// The first path segments after `crate::` in `code`, including each member of a
/// `crate::{a::x, b}` group.
fn crate_uses(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    for (at, _) in code.match_indices("crate::") {
        let rest = &code[at + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            let mut depth = 0;
            let mut start = 0;
            for (k, c) in group.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => {
                        out.push(ident(group[start..k].trim()).to_string());
                        break;
                    }
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        out.push(ident(group[start..k].trim()).to_string());
                        start = k + 1;
                    }
                    _ => {}
                }
            }
        } else {
            out.push(ident(rest).to_string());
        }
    }
    out.retain(|m| !m.is_empty());
    out
}

/// Every `.rs` file under `dir`.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The uses that point up or sideways: (file, module used, its floor, the file's floor).
fn violations(
    src: &Path,
    floors: &BTreeMap<String, usize>,
) -> Vec<(String, String, Option<usize>, usize)> {
    let mut bad = Vec::new();
    for module in floors.keys() {
        let mut files = Vec::new();
        let dir = src.join(module);
        if dir.is_dir() {
            rust_files(&dir, &mut files);
        }
        let file = src.join(format!("{module}.rs"));
        if file.is_file() {
            files.push(file);
        }
        for f in files {
            let code = code_of(&std::fs::read_to_string(&f).unwrap());
            for used in crate_uses(&code) {
                if &used == module || ROOT_ITEMS.contains(&used.as_str()) {
                    continue;
                }
                let below = floors.get(&used).is_some_and(|u| *u < floors[module]);
                if !below {
                    let name = f.strip_prefix(src).unwrap().display().to_string();
                    bad.push((
                        name,
                        used.clone(),
                        floors.get(&used).copied(),
                        floors[module],
                    ));
                }
            }
        }
    }
    bad
}

fn src_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// Every module lib.rs declares sits on a stated floor, and no stated name is unknown.
#[test]
fn every_module_has_a_floor() {
    let lib = std::fs::read_to_string(src_dir().join("lib.rs")).unwrap();
    let floors = stated_floors(&lib);
    let mut declared = declared_modules(&lib);
    declared.sort();
    let stated: Vec<String> = floors.keys().cloned().collect();
    assert_eq!(
        declared, stated,
        "lib.rs: declared modules vs the floor list"
    );
}

/// No library module uses a module of its own floor or of a floor above.
#[test]
fn modules_use_only_lower_floors() {
    let lib = std::fs::read_to_string(src_dir().join("lib.rs")).unwrap();
    let bad = violations(&src_dir(), &stated_floors(&lib));
    assert!(
        bad.is_empty(),
        "uses against the floors (file, module used, its floor, the file's floor): {bad:#?}"
    );
}

/// The scanner sees plain paths, groups and nested groups, and skips comments and tests.
#[test]
fn scanner_finds_uses_in_paths_and_groups() {
    let code = code_of(
        "use crate::world::World;\nuse crate::{sim::step, error::{Error, Result}, Vec3};\n\
         // crate::study in a comment\nlet x = crate::api::Simulation::new(); // crate::cli\n\
         #[cfg(test)]\nmod tests { use crate::study; }\n",
    );
    assert_eq!(
        crate_uses(&code),
        ["world", "sim", "error", "Vec3", "api"].map(String::from)
    );
}

/// A planted upward use is reported with its floors.
#[test]
fn an_upward_use_is_reported() {
    let dir = std::env::temp_dir().join(format!("clumpdem-floors-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("low")).unwrap();
    std::fs::write(dir.join("low/mod.rs"), "use crate::high::X;\n").unwrap();
    std::fs::write(dir.join("high.rs"), "use crate::low::Y;\n").unwrap();
    let floors = stated_floors("//! 1. `low`: below\n//! 2. `high`: above\n");
    let bad = violations(&dir, &floors);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(
        bad,
        [("low/mod.rs".to_string(), "high".to_string(), Some(2), 1)]
    );
}

/// Calls that drive the engine below its front door (`api::Simulation`).
const BACK_DOORS: [&str; 3] = ["sim::step(", "sim::compute_forces(", "World::new("];

/// The back-door calls in the files under `dirs` (relative to the crate root), outside test
/// modules and comments: (file, call).
fn back_doors(root: &Path, dirs: &[&str]) -> Vec<(String, String)> {
    let mut bad = Vec::new();
    for d in dirs {
        let mut files = Vec::new();
        rust_files(&root.join(d), &mut files);
        for f in files {
            let code = code_of(&std::fs::read_to_string(&f).unwrap());
            for call in BACK_DOORS.iter().filter(|c| code.contains(*c)) {
                let name = f.strip_prefix(root).unwrap().display().to_string();
                bad.push((name, call.to_string()));
            }
        }
    }
    bad
}

/// Every experiment, study, command, bench, example and the Python package drive the engine
/// through `api::Simulation`: none builds a `World` or calls the step directly.
#[test]
fn harnesses_use_the_one_front_door() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dirs = [
        "src/experiments",
        "src/study",
        "src/cli",
        "benches",
        "examples",
        "python/src",
    ];
    let bad = back_doors(root, &dirs);
    assert!(
        bad.is_empty(),
        "calls below api::Simulation (file, call): {bad:#?}"
    );
}

/// A planted back-door call is reported.
#[test]
fn a_back_door_call_is_reported() {
    let dir = std::env::temp_dir().join(format!("clumpdem-doors-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("harness")).unwrap();
    std::fs::write(
        dir.join("harness/run.rs"),
        "// sim::step( in a comment\nfn f(w: &mut World) { crate::sim::step(w, &mut []); }\n",
    )
    .unwrap();
    let bad = back_doors(&dir, &["harness"]);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(
        bad,
        [("harness/run.rs".to_string(), "sim::step(".to_string())]
    );
}
