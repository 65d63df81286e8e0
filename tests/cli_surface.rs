//! The command line as a user meets it: partial configs, `--set`, range messages, negative
//! flags, missing files, exit codes, a closed pipe, and the provenance a run records. Fast:
//! everything but one tiny pile stops at `--print-config` or before simulating.

use std::path::PathBuf;
use std::process::{Command, Stdio};

use clumpdem::experiments::repose::ReposeConfig;

/// The outcome of a `clumpdem` run: exit code, stdout, stderr.
struct Run {
    code: i32,
    out: String,
    err: String,
}

fn clumpdem(args: &[&str]) -> Run {
    let o = Command::new(env!("CARGO_BIN_EXE_clumpdem"))
        .args(args)
        .output()
        .unwrap();
    Run {
        code: o.status.code().unwrap_or(-1),
        out: String::from_utf8_lossy(&o.stdout).into_owned(),
        err: String::from_utf8_lossy(&o.stderr).into_owned(),
    }
}

/// A fresh scratch folder for `name`.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("clumpdem-cli-{name}-{}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The effective repose config of `args` (`repose ... --print-config`), which must succeed.
fn effective(args: &[&str]) -> ReposeConfig {
    let mut all = vec!["repose"];
    all.extend(args);
    all.push("--print-config");
    let r = clumpdem(&all);
    assert_eq!(r.code, 0, "{args:?}: {}", r.err);
    toml::from_str(&r.out).unwrap_or_else(|e| panic!("{e}: {}", r.out))
}

/// A refused command: exit code `code`, nothing on stdout, and every `expect` on stderr.
fn refused(args: &[&str], code: i32, expect: &[&str]) -> String {
    let r = clumpdem(args);
    assert_eq!(r.code, code, "{args:?}: {}", r.err);
    assert!(r.out.is_empty(), "{args:?}: {}", r.out);
    for e in expect {
        assert!(r.err.contains(e), "{args:?}: expected {e:?} in {}", r.err);
    }
    assert!(!r.err.contains("panicked"), "{}", r.err);
    r.err
}

#[test]
fn partial_config_files_merge_over_the_defaults() {
    let d = scratch("partial");
    let cases = [
        ("cyl.toml", "[cylinder]\nlift_speed = 0.05\n"),
        ("steel.toml", "[seed_steel]\nrolling_friction = 0.2\n"),
        ("step.toml", "[time_step]\nfraction = 0.2\n"),
        ("chain.toml", "[clump]\nkind = \"chain\"\nspheres = 5\n"),
    ];
    let mut want = ReposeConfig::default();
    for (name, text) in cases {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        let c = effective(&["--config", p.to_str().unwrap()]);
        match name {
            "cyl.toml" => want.cylinder.lift_speed = 0.05,
            "steel.toml" => want.seed_steel.rolling_friction = 0.2,
            "step.toml" => want.time_step.fraction = 0.2,
            _ => want.clump = clumpdem::experiments::repose::ClumpSource::Chain { spheres: 5 },
        }
        assert_eq!(c, want, "{name}");
        want = ReposeConfig::default();
    }
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn set_changes_fields_and_flags_come_last() {
    let d = scratch("set");
    let p = d.join("cyl.toml");
    std::fs::write(&p, "[cylinder]\nlift_speed = 0.05\nheight = 0.2\n").unwrap();
    let c = effective(&[
        "--config",
        p.to_str().unwrap(),
        "--set",
        "cylinder.lift_speed=0.07",
        "--set",
        "seed_steel.rolling_friction=0.2",
        "--set",
        "factory_velocity=[0, 0, -2]",
        "--set",
        "seeds=300",
        "--seeds",
        "200",
        "--seed-steel-rolling-friction",
        "0.25",
    ]);
    assert_eq!(c.cylinder.lift_speed, 0.07);
    assert_eq!(c.cylinder.height, 0.2);
    assert_eq!(c.seed_steel.rolling_friction, 0.25);
    assert_eq!(c.factory_velocity, [0.0, 0.0, -2.0]);
    assert_eq!(c.seeds, 200);
    // the same through calibrate's and impact's loaders (refused before any run)
    refused(
        &[
            "calibrate",
            "--demo",
            "--out",
            d.to_str().unwrap(),
            "--set",
            "cylinder.lift_speed=0",
        ],
        1,
        &["cylinder.lift_speed", "(0, inf)"],
    );
    let r = clumpdem(&[
        "impact",
        "--set",
        "speed=0.5",
        "--poisson",
        "-0.2",
        "--print-config",
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    let t: toml::Table = toml::from_str(&r.out).unwrap();
    assert_eq!(t["speed"].as_float(), Some(0.5));
    assert_eq!(t["poisson"].as_float(), Some(-0.2));
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn bad_values_and_unknown_keys_are_named() {
    let d = scratch("bad");
    refused(
        &[
            "repose",
            "--set",
            "cylinder.lift_speed=-1",
            "--print-config",
        ],
        1,
        &["cylinder.lift_speed", "(0, inf)"],
    );
    let p = d.join("bad.toml");
    std::fs::write(&p, "[cylinder]\nlift_speed = -1.0\n").unwrap();
    refused(
        &["repose", "--config", p.to_str().unwrap(), "--print-config"],
        1,
        &["cylinder.lift_speed", "(0, inf)"],
    );
    std::fs::write(&p, "[cylinder]\nlift_sped = 0.05\n").unwrap();
    refused(
        &["repose", "--config", p.to_str().unwrap(), "--print-config"],
        1,
        &[
            "repose config",
            "unknown field `lift_sped`",
            "cylinder.lift_sped",
        ],
    );
    refused(
        &["repose", "--set", "cylinder.bogus=1", "--print-config"],
        1,
        &["unknown field `bogus`", "cylinder.bogus"],
    );
    refused(
        &["repose", "--set", "lift_speed", "--print-config"],
        1,
        &["--set `lift_speed`", "path=value"],
    );
    refused(
        &[
            "diagnose",
            "--measured",
            "x.csv",
            "--out",
            "o",
            "--set",
            "bic_margn=1",
        ],
        1,
        &["diagnose config", "`bic_margn`"],
    );
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn negative_numbers_reach_the_range_check() {
    let r = refused(
        &["repose", "--static-friction", "-1", "--print-config"],
        1,
        &["seed_seed.static_friction", "-1", "[0, inf)"],
    );
    assert!(!r.contains("unexpected argument"), "{r}");
    refused(
        &["impact", "--friction", "-0.2"],
        1,
        &["friction", "-0.2", "[0, inf)"],
    );
    refused(
        &[
            "repose",
            "--seed-steel-rolling-friction",
            "-0.1",
            "--print-config",
        ],
        1,
        &["seed_steel.rolling_friction", "[0, inf)"],
    );
    // counts are checked as the command line is read (a usage error)
    refused(
        &["repose", "--seeds", "-1"],
        2,
        &["--seeds", "allowed [1, inf)"],
    );
    refused(
        &["repose", "--replicates", "0"],
        2,
        &["--replicates", "allowed [1, inf)"],
    );
    // a negative value where one is allowed
    let r = clumpdem(&[
        "doe",
        "design",
        "--design",
        "ccd",
        "--factors",
        "A,B",
        "--alpha",
        "-1.5",
    ]);
    assert!(!r.err.contains("unexpected argument"), "{}", r.err);
}

#[test]
fn missing_files_name_their_role_and_path() {
    let e = refused(
        &["repose", "--config", "/nonexistent/foo.toml"],
        1,
        &["repose config /nonexistent/foo.toml: not found"],
    );
    assert_eq!(e.matches("not found").count(), 1, "{e}");
    assert!(!e.contains("os error"), "{e}");
    refused(
        &["repose", "--clump", "/nonexistent/x.csv", "--seeds", "1"],
        1,
        &["clump file /nonexistent/x.csv: not found"],
    );
    refused(
        &[
            "diagnose",
            "--measured",
            "/nonexistent/m.csv",
            "--out",
            "/nonexistent/o",
        ],
        1,
        &["measured data /nonexistent/m.csv: not found"],
    );
    refused(
        &[
            "doe",
            "fit",
            "--design",
            "bbd",
            "--data",
            "/nonexistent/d.csv",
        ],
        1,
        &["data file /nonexistent/d.csv: not found"],
    );
}

#[test]
fn exit_codes_tell_usage_from_input() {
    refused(&["repose", "--bogus"], 2, &["--bogus"]);
    refused(
        &["doe", "fit", "--design", "xyz", "--data", "d.csv"],
        2,
        &["pb", "bbd", "ccd"],
    );
    refused(
        &["synth", "--effect", "gravity", "--out", "x.csv"],
        2,
        &["cohesion", "random"],
    );
    refused(
        &["repose", "--set", "seeds=0", "--print-config"],
        1,
        &["seeds", "[1, 1000000]"],
    );
    assert_eq!(clumpdem(&["repose", "--help"]).code, 0);
    let help = clumpdem(&["repose", "--help"]).out;
    for s in [
        "--set",
        "--seed-steel-rolling-friction",
        "[default: 0.43]",
        "[default: 450]",
    ] {
        assert!(help.contains(s), "{s} in {help}");
    }
    let help = clumpdem(&["doe", "fit", "--help"]).out;
    assert!(help.contains("bbd") && help.contains("ccd"), "{help}");
}

/// `clumpdem ... | head -1`: the reader goes away, the program ends quietly.
#[test]
fn a_closed_pipe_ends_quietly() {
    let d = scratch("pipe");
    for args in [
        vec!["config", "repose"],
        vec![
            "calibrate",
            "--demo",
            "--json",
            "--quiet",
            "--out",
            d.to_str().unwrap(),
        ],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_clumpdem"))
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take()); // close the reading end before the program writes
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.is_empty(), "{args:?}: {err}");
        assert_eq!(o.status.code(), Some(0), "{args:?}");
    }
    std::fs::remove_dir_all(&d).ok();
}

/// `clumpdem config X` prints the whole default config, and it reads back to itself.
#[test]
fn config_prints_complete_defaults() {
    let d = scratch("config");
    for which in ["repose", "calibrate", "diagnose", "seeder", "impact"] {
        let r = clumpdem(&["config", which]);
        assert_eq!(r.code, 0, "{which}: {}", r.err);
        let t: toml::Table = toml::from_str(&r.out).unwrap_or_else(|e| panic!("{which}: {e}"));
        assert!(!t.is_empty(), "{which}");
    }
    let r = clumpdem(&["config", "repose"]);
    let p = d.join("all.toml");
    std::fs::write(&p, &r.out).unwrap();
    assert_eq!(
        effective(&["--config", p.to_str().unwrap()]),
        ReposeConfig::default()
    );
    let quick: toml::Table =
        toml::from_str(&clumpdem(&["config", "calibrate", "--quick"]).out).unwrap();
    assert_eq!(quick["seeds"].as_integer(), Some(100));
    std::fs::remove_dir_all(&d).ok();
}

/// A run records its complete config, version, commit, seed and threads; its config.toml runs
/// it again to the same result. (A pile of 40 three-sphere seeds: about a second.)
#[test]
fn result_json_records_what_reproduces_it() {
    let d = scratch("prov");
    let quick = d.join("quick.toml");
    std::fs::write(&quick, clumpdem(&["config", "calibrate", "--quick"]).out).unwrap();
    let first = d.join("first");
    let r = clumpdem(&[
        "repose",
        "--config",
        quick.to_str().unwrap(),
        "--seeds",
        "40",
        "--seed",
        "3",
        "--set",
        "clump.spheres=3",
        "--set",
        "measure.min_fit_points=3",
        "--threads",
        "1",
        "--json",
        "--out",
        first.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    let rec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(first.join("rep-0/result.json")).unwrap())
            .unwrap();
    let prov = &rec["provenance"];
    assert_eq!(prov["version"], env!("CARGO_PKG_VERSION"));
    assert!(prov["commit"].as_str().is_some_and(|c| !c.is_empty()));
    assert_eq!(prov["seed"], 3);
    assert!(prov["threads"].as_u64().is_some_and(|t| t >= 1));
    // the recorded config, read back from result.json and from config.toml, is the one run
    let recorded: ReposeConfig = serde_json::from_value(prov["config"].clone()).unwrap();
    let toml_path = first.join("rep-0/config.toml");
    let again = effective(&["--config", toml_path.to_str().unwrap()]);
    assert_eq!(recorded, again);
    assert_eq!((recorded.seeds, recorded.seed), (40, 3));
    assert_eq!(
        recorded.clump,
        clumpdem::experiments::repose::ClumpSource::Chain { spheres: 3 }
    );
    let second = d.join("second");
    let r2 = clumpdem(&[
        "repose",
        "--json",
        "--config",
        toml_path.to_str().unwrap(),
        "--out",
        second.to_str().unwrap(),
    ]);
    assert_eq!(r2.code, 0, "{}", r2.err);
    let a: serde_json::Value = serde_json::from_str(&r.out).unwrap();
    let b: serde_json::Value = serde_json::from_str(&r2.out).unwrap();
    for k in [
        "angle_deg",
        "steps",
        "seeds",
        "sim_time_s",
        "surface_angle_deg",
    ] {
        assert_eq!(a[k], b[k], "{k}");
    }
    std::fs::remove_dir_all(&d).ok();
}
